"""Regression baselines: a stored ``check`` report, and what a new run changed against it.

A baseline file is the JSON report of ``lpvtool check SPEC --json`` wrapped with what
it was recorded from (:func:`baseline_document`): the spec's sha256 and lpvtool's
version. :func:`compare` holds a new report against it, test by test:

- **regressions** (the run fails): a test certified in the baseline that is not
  certified now, or that is gone; a smallest certified γ (``gamma_min``) that grew by
  more than the tolerance, or that is gone; a margin of a test certified in both runs
  that shrank by more than the tolerance; a verdict that changed;
- **improvements** (reported, and the run passes): a test certified now that was not,
  a smaller γ_min, a larger margin, a new test.

A baseline recorded from another spec (its sha256) or another lpvtool version is
*stale*: :func:`staleness` says how, and the caller refuses it unless told to allow it.
Nothing here reads or writes files.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = [
    "BASELINE_VERSION",
    "DEFAULT_TOLERANCE",
    "BaselineComparison",
    "Change",
    "baseline_document",
    "baseline_report",
    "compare",
    "spec_sha256",
    "staleness",
]

#: Bumped whenever the meaning of a key of the baseline document changes.
BASELINE_VERSION = 1
#: Relative change of γ_min or of a margin that counts (1 %).
DEFAULT_TOLERANCE = 0.01


def spec_sha256(data: bytes) -> str:
    """The sha256 of a spec file's bytes, as hex."""
    return hashlib.sha256(data).hexdigest()


def baseline_document(report: Mapping[str, Any], *, spec_sha: str, version: str) -> dict[str, Any]:
    """The baseline file's content for ``report``: the report and what it was made from."""
    return {
        "baseline_version": BASELINE_VERSION,
        "lpvtool_version": version,
        "spec_sha256": spec_sha,
        "report": dict(report),
    }


def baseline_report(document: Mapping[str, Any]) -> dict[str, Any]:
    """The check report inside a baseline document (a bare report is accepted as is).

    Raises
    ------
    ValueError
        If ``document`` holds neither a baseline nor a check report.
    """
    report = document.get("report") if "baseline_version" in document else document
    if not isinstance(report, Mapping) or not isinstance(report.get("tests"), list):
        raise ValueError("not a baseline: expected the JSON report of `lpvtool check --json`")
    return dict(report)


def staleness(document: Mapping[str, Any], *, spec_sha: str, version: str) -> list[str]:
    """How the baseline differs from the run in what it was recorded from (empty: fresh).

    A bare report (no baseline header) carries its lpvtool version but no spec hash, so
    only the version is compared.
    """
    reasons = []
    if "baseline_version" in document:
        recorded_sha = document.get("spec_sha256")
        recorded_version = document.get("lpvtool_version")
    else:
        recorded_sha = None
        recorded_version = document.get("version")
    if recorded_sha is not None and recorded_sha != spec_sha:
        reasons.append(
            f"it was recorded from another spec (sha256 {str(recorded_sha)[:12]}…, "
            f"this spec is {spec_sha[:12]}…)"
        )
    if recorded_version is not None and recorded_version != version:
        reasons.append(f"it was recorded by lpvtool {recorded_version} (this is {version})")
    return reasons


@dataclass(frozen=True)
class Change:
    """One difference between the baseline and the run.

    Parameters
    ----------
    test
        The test's name, or ``verdict`` for the verdict line.
    what
        ``status``, ``gamma_min``, ``margin``, ``verdict`` or ``presence``.
    old, new
        The baseline's value and the run's (None where there is none).
    message
        One sentence, e.g. ``l2_gain: γ_min grew from 22.4 to 24.1 (+7.6 %, tolerance 1 %)``.
    """

    test: str
    what: str
    old: Any
    new: Any
    message: str

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "test": self.test,
            "what": self.what,
            "old": self.old,
            "new": self.new,
            "message": self.message,
        }


@dataclass(frozen=True)
class BaselineComparison:
    """What a run changed against its baseline.

    Parameters
    ----------
    regressions
        The changes that fail the run.
    improvements
        The changes that are better, reported only.
    tolerance
        The relative tolerance used for γ_min and the margins.
    """

    regressions: tuple[Change, ...]
    improvements: tuple[Change, ...]
    tolerance: float

    @property
    def passed(self) -> bool:
        """True when nothing regressed."""
        return not self.regressions

    def summary(self) -> str:
        """One line: ``baseline: 2 regressions, 1 improvement`` or ``baseline: unchanged``."""
        if not self.regressions and not self.improvements:
            return "baseline: unchanged within the tolerance"
        parts = []
        if self.regressions:
            parts.append(_count(len(self.regressions), "regression"))
        if self.improvements:
            parts.append(_count(len(self.improvements), "improvement"))
        return "baseline: " + ", ".join(parts)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "passed": self.passed,
            "tolerance": self.tolerance,
            "regressions": [c.as_dict() for c in self.regressions],
            "improvements": [c.as_dict() for c in self.improvements],
        }


def _count(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _number(x: Any) -> float | None:
    """A finite float of a report, or None."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return None
    return float(x) if math.isfinite(x) else None


def _percent(old: float, new: float) -> str:
    return f"{(new - old) / abs(old) * 100:+.1f} %" if old else "from 0"


def compare(
    baseline: Mapping[str, Any],
    report: Mapping[str, Any],
    *,
    tolerance: float = DEFAULT_TOLERANCE,
) -> BaselineComparison:
    """Hold a new check report against the baseline's (both as ``check --json`` gives them).

    Parameters
    ----------
    baseline, report
        The stored report and the new one.
    tolerance
        Relative change of γ_min or of a margin that counts (default 1 %).

    Returns
    -------
    BaselineComparison
        Regressions and improvements, in the baseline's test order, then new tests.
    """
    if not (tolerance >= 0 and math.isfinite(tolerance)):
        raise ValueError(f"the tolerance must be a finite number ≥ 0, not {tolerance!r}")
    worse: list[Change] = []
    better: list[Change] = []
    old_tests = {str(t.get("name")): t for t in baseline.get("tests", [])}
    new_tests = {str(t.get("name")): t for t in report.get("tests", [])}
    for name, old in old_tests.items():
        new = new_tests.get(name)
        if new is None:
            if old.get("status") == "certified":
                worse.append(
                    Change(name, "presence", "certified", None, f"{name}: certified, now gone")
                )
            continue
        _compare_test(name, old, new, tolerance, worse, better)
    for name in new_tests.keys() - old_tests.keys():
        status = new_tests[name].get("status")
        better.append(Change(name, "presence", None, status, f"{name}: new test ({status})"))
    old_verdict, new_verdict = baseline.get("verdict"), report.get("verdict")
    if old_verdict != new_verdict:
        worse.append(
            Change(
                "verdict",
                "verdict",
                old_verdict,
                new_verdict,
                f"the verdict changed from {old_verdict} to {new_verdict}",
            )
        )
    return BaselineComparison(tuple(worse), tuple(better), tolerance)


def _compare_test(
    name: str,
    old: Mapping[str, Any],
    new: Mapping[str, Any],
    tolerance: float,
    worse: list[Change],
    better: list[Change],
) -> None:
    """The status, γ_min and margin changes of one test."""
    s_old, s_new = old.get("status"), new.get("status")
    if s_old != s_new and "certified" in (s_old, s_new):
        into = worse if s_old == "certified" else better
        into.append(Change(name, "status", s_old, s_new, f"{name}: {s_old} → {s_new}"))
    g_old, g_new = _number(old.get("gamma_min")), _number(new.get("gamma_min"))
    if g_old is not None and g_new is None:
        worse.append(
            Change(name, "gamma_min", g_old, None, f"{name}: γ_min {g_old:.6g} is no longer proven")
        )
    elif g_old is not None and g_new is not None:
        text = f"{name}: γ_min from {g_old:.6g} to {g_new:.6g} ({_percent(g_old, g_new)}"
        if g_new > g_old * (1 + tolerance):
            worse.append(
                Change(name, "gamma_min", g_old, g_new, f"{text}, tolerance {tolerance:.3g})")
            )
        elif g_new < g_old * (1 - tolerance):
            better.append(Change(name, "gamma_min", g_old, g_new, text + ")"))
    if s_old == "certified" and s_new == "certified":
        m_old, m_new = _number(old.get("margin")), _number(new.get("margin"))
        if m_old is not None and m_new is not None and m_old > 0:
            text = f"{name}: margin from {m_old:.4g} to {m_new:.4g} ({_percent(m_old, m_new)}"
            if m_new < m_old * (1 - tolerance):
                worse.append(
                    Change(name, "margin", m_old, m_new, f"{text}, tolerance {tolerance:.3g})")
                )
            elif m_new > m_old * (1 + tolerance):
                better.append(Change(name, "margin", m_old, m_new, text + ")"))
