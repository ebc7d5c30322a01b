"""Finding spec files under folders, and reading each one once."""

from __future__ import annotations

import fnmatch
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

from lpvtool.batch.types import SpecJob
from lpvtool.errors import LpvError, UsageError

__all__ = ["SPEC_SUFFIXES", "find_specs", "read_jobs", "sha256_hex"]

SPEC_SUFFIXES = (".yaml", ".yml")


def sha256_hex(data: bytes) -> str:
    """The hex sha256 of ``data`` (the identity of a spec's content)."""
    import hashlib

    return hashlib.sha256(data).hexdigest()


def _clean_pattern(pattern: str) -> str:
    p = pattern.replace("\\", "/")
    while p.startswith("./"):
        p = p[2:]
    return p.rstrip("/") or p


def _matches(rel: str, patterns: Sequence[str]) -> bool:
    """True if a pattern matches ``rel``, its last component or a leading folder of it."""
    parts = rel.split("/")
    candidates = [rel, parts[-1], *("/".join(parts[:i]) for i in range(1, len(parts)))]
    return any(fnmatch.fnmatchcase(c, p) for p in patterns for c in candidates)


def find_specs(paths: Sequence[str | Path], *, exclude: Sequence[str] = ()) -> tuple[str, ...]:
    """The spec files under ``paths``, sorted, without the excluded ones.

    Parameters
    ----------
    paths
        Folders (searched recursively for ``*.yaml`` and ``*.yml``) and files
        (taken whatever their suffix). Below a folder, hidden files and folders
        (names starting with ``.``) are skipped; symbolic links to folders are
        not followed.
    exclude
        Glob patterns (``fnmatch``: ``*`` also matches ``/``). A spec is left
        out when a pattern matches its path relative to the PATH it was found
        under, its file name, or one of its leading folders: ``drafts/*``,
        ``drafts`` and ``*_wip.yaml`` all work. For a PATH that is a file, the
        relative path is its name.

    Returns
    -------
    tuple of str
        Each spec's path as PATH joined with its relative path (what one would
        pass to ``lpvtool check``), sorted, each file once.

    Raises
    ------
    UsageError
        If a PATH does not exist.
    """
    patterns = [_clean_pattern(p) for p in exclude]
    found: dict[str, str] = {}  # resolved path → display path (first kept)
    for raw in paths:
        root = Path(raw)
        if root.is_file():
            if not _matches(root.name, patterns):
                found.setdefault(os.path.realpath(root), str(root))
            continue
        if not root.is_dir():
            raise UsageError(f"{raw}: no such file or folder; expected a spec file or a folder")
        for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
            base = Path(dirpath)
            rel_dir = base.relative_to(root).as_posix()
            prefix = "" if rel_dir == "." else rel_dir + "/"
            dirnames[:] = sorted(
                d for d in dirnames if not d.startswith(".") and not _matches(prefix + d, patterns)
            )
            for name in sorted(filenames):
                if name.startswith(".") or not name.endswith(SPEC_SUFFIXES):
                    continue
                if _matches(prefix + name, patterns) or not (base / name).is_file():
                    continue
                found.setdefault(os.path.realpath(base / name), str(base / name))
    return tuple(sorted(found.values()))


def read_jobs(paths: Iterable[str]) -> tuple[SpecJob, ...]:
    """Read each spec's bytes once, with the spec loader's reading, and hash them.

    Parameters
    ----------
    paths
        Spec paths, e.g. from :func:`find_specs`.

    Returns
    -------
    tuple of SpecJob
        In the same order; a file that cannot be read gets ``read_error`` with
        the message ``lpvtool check`` would give.
    """
    from lpvtool.spec import read_spec_bytes  # here: importing the batch must stay light

    jobs = []
    for path in paths:
        try:
            data = read_spec_bytes(path)
        except LpvError as exc:
            jobs.append(SpecJob(path, None, None, str(exc)))
        else:
            jobs.append(SpecJob(path, data, sha256_hex(data)))
    return tuple(jobs)
