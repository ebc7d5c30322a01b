"""Reports of unchanged specs, kept in a folder and never trusted blindly.

An entry is named by the sha256 of everything that decides a spec's result (the
spec's path and bytes, the lpvtool version, the cache format and the options that
change results), stores that key and the sha256 of its own content again, and is
re-checked on every lookup: an entry whose name, key, spec hash or content hash
does not match is a miss, and the spec runs again.

A content hash only catches accidents: whoever edits an entry can recompute it. So
every entry is also signed, with HMAC-SHA256 under a secret that does not live in the
cache folder. The caller gives it: the CLI reads ``LPVTOOL_CACHE_KEY`` when set (a CI
secret, so that a cache restored on another machine stays usable), else a random key
created once, with mode 0600, in ``$XDG_CONFIG_HOME/lpvtool/cache.key``
(:func:`lpvtool.cli.cache_key.cache_secret`; this layer never reads the environment).
An entry written or edited by anyone who cannot read that secret is a miss. A cache entry can only
ever save work; it never turns a failure into a certificate (see
:meth:`SpecCache.lookup`).
"""

from __future__ import annotations

import functools
import hmac
import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from lpvtool import __version__
from lpvtool.batch.types import BatchOptions, SpecJob, SpecResult

__all__ = ["CACHE_VERSION", "SpecCache"]

#: Bumped whenever the layout of a cache entry changes; older entries are misses.
#: 3: entries are signed (HMAC-SHA256), and the outcome ``not_certified`` became
#: ``conditions_infeasible``.
CACHE_VERSION = 3

_HIT_NOTE = "cached: unchanged since an earlier run (same content, lpvtool version and options)"


def _digest(value: Any) -> str:
    import hashlib

    text = json.dumps(value, sort_keys=True, allow_nan=False, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@functools.cache
def code_digest() -> str:
    """The sha256 of lpvtool's own source files: a report is reused only by the same code.

    The version alone would let an edited working tree (same ``__version__``) reuse
    the reports of the code before the edit.
    """
    import hashlib

    package = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode("utf-8") + b"\0")
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _trustworthy(result: SpecResult) -> bool:
    """A cached result may claim only what its own report says, and nothing it cannot show.

    The outcome must be the report's verdict (a report must be there for a verdict),
    and a report's verdict is ``certified`` only if every test it counts is certified.
    """
    report = result.report
    if result.outcome == "error":
        return result.error is not None and result.error.kind == "bad_input" and report is None
    if report is None or result.error is not None or report.get("verdict") != result.outcome:
        return False
    if result.outcome == "certified":
        tests = report.get("tests")
        if not isinstance(tests, list):
            return False
        counted = [t for t in tests if isinstance(t, dict) and t.get("role") == "closed_loop"]
        if not counted or any(t.get("status") != "certified" for t in counted):
            return False
    return True


@dataclass(frozen=True)
class SpecCache:
    """Reports kept in a folder, one JSON file per key.

    The key is the sha256 of the spec's path, the sha256 of its bytes, the
    lpvtool version and the sha256 of its source files (:func:`code_digest`),
    :data:`CACHE_VERSION` and :meth:`BatchOptions.result_fields`.
    Only complete results are stored: a verdict, or a ``bad_input`` error;
    timeouts, dead workers and internal errors are run again. Entries are written
    atomically and signed with the HMAC key ``secret``, which must not be readable from
    the cache folder; an unreadable, altered, unsigned or inconsistent entry is a miss.
    """

    directory: Path
    secret: bytes = field(repr=False)

    def __post_init__(self) -> None:
        if not self.secret:
            raise ValueError("the cache needs a non-empty signing secret")

    def _signature(self, key: dict[str, Any], body: dict[str, Any]) -> str:
        message = json.dumps(
            {"key": key, "result": body}, sort_keys=True, allow_nan=False, separators=(",", ":")
        )
        return hmac.new(self.secret, message.encode("utf-8"), "sha256").hexdigest()

    def fields(self, job: SpecJob, options: BatchOptions) -> dict[str, Any]:
        """Everything that decides the result of ``job`` under ``options``."""
        return {
            "cache_version": CACHE_VERSION,
            "lpvtool": __version__,
            "code": code_digest(),
            "spec": job.path,
            "sha256": job.sha256,
            "options": options.result_fields(),
        }

    def key(self, job: SpecJob, options: BatchOptions) -> str:
        """The entry's name (hex sha256 of :meth:`fields`)."""
        return _digest(self.fields(job, options))

    def _file(self, job: SpecJob, options: BatchOptions) -> Path:
        return self.directory / f"{self.key(job, options)}.json"

    def lookup(self, job: SpecJob, options: BatchOptions) -> SpecResult | None:
        """The cached result, marked ``cached``, or None on a miss.

        A hit needs: the entry's stored key fields equal to this job's, its stored
        content hash equal to the hash of its result, a valid signature under this
        cache's secret, the result's spec and spec hash equal to the job's, and a
        result that claims no more than its report shows (an edited ``outcome`` is a
        miss, never a certificate).
        """
        if job.sha256 is None:
            return None
        try:
            entry = json.loads(self._file(job, options).read_text(encoding="utf-8"))
            if entry.get("key") != self.fields(job, options):
                return None
            if entry.get("content_sha256") != _digest(entry["result"]):
                return None
            signature = entry.get("hmac_sha256")
            expected = self._signature(entry["key"], entry["result"])
            if not isinstance(signature, str) or not hmac.compare_digest(signature, expected):
                return None
            result = SpecResult.from_dict(entry["result"])
        except (OSError, ValueError, KeyError, TypeError, AttributeError):
            return None
        if result.spec != job.path or result.sha256 != job.sha256 or not _trustworthy(result):
            return None
        return replace(result, cached=True, seconds=0.0, notes=(*result.notes, _HIT_NOTE))

    @staticmethod
    def cacheable(result: SpecResult) -> bool:
        """Whether ``result`` is complete enough to be reused."""
        if result.cached:
            return False
        if result.error is None:
            return result.report is not None and _trustworthy(result)
        return result.error.kind == "bad_input" and result.report is None

    def store(self, job: SpecJob, options: BatchOptions, result: SpecResult) -> bool:
        """Write the entry atomically if the result is cacheable; True if written."""
        from lpvtool.report.files import write_json_atomic

        if not self.cacheable(result) or job.sha256 is None:
            return False
        self.directory.mkdir(parents=True, exist_ok=True)
        body = result.as_dict()
        key = self.fields(job, options)
        entry = {
            "key": key,
            "content_sha256": _digest(body),
            "hmac_sha256": self._signature(key, body),
            "result": body,
        }
        write_json_atomic(self._file(job, options), entry)
        return True
