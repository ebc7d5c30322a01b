"""``simulate --against REPORT.json``: a run's measured ‖z‖₂/‖w‖₂ against the certified γ.

A scenario with a disturbance w(t) measures ‖z‖₂/‖w‖₂ (:mod:`lpvtool.simulate.disturbance`).
A check report of the same spec (its ``spec_sha256``) may certify an L2 gain: the
smallest γ of its ``l2_gain`` tests that are proofs over the box (``proof: true``; the
paper's vertex-only LMIs are not) and whose own verification certified it
(``gamma_min_result``, or the test at its γ), for arbitrary θ(t) in the box (Theorem 3.2,
eq. 23). Each run is
compared with it: a ratio above it on a run that meets the certificate's hypotheses is a
BUG (a warning, and ``simulate`` exits 3); a ratio below it is consistent (a note).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

from lpvtool.errors import UsageError
from lpvtool.pipeline.run import Prepared
from lpvtool.simulate.disturbance import compare_gain, unmet_hypotheses
from lpvtool.simulate.results import SimulationResult

__all__ = ["certified_l2", "compare_with_report"]


def certified_l2(report: Mapping[str, Any]) -> tuple[float, str] | None:
    """The smallest certified γ of the report's ``l2_gain`` tests, and the test's name."""
    best: tuple[float, str] | None = None
    for t in report.get("tests") or []:
        if not isinstance(t, Mapping) or not str(t.get("name", "")).startswith("l2_gain"):
            continue
        if t.get("proof") is not True:  # e.g. the paper's vertex-only LMIs: not a proof
            continue
        found = []
        result = t.get("gamma_min_result")
        if isinstance(result, Mapping) and result.get("status") == "certified":
            found.append(result.get("gamma"))
        if t.get("status") == "certified":
            found.append(t.get("gamma"))
        for g in found:
            if isinstance(g, int | float) and math.isfinite(g) and g > 0:
                name = f"{t['name']} ({t.get('theorem', 'Theorem 3.2')})"
                if best is None or g < best[0]:
                    best = (float(g), name)
    return best


def compare_with_report(
    prepared: Prepared,
    results: Sequence[SimulationResult],
    report: Mapping[str, Any],
    *,
    where: str,
    sha256: str | None = None,
) -> tuple[tuple[SimulationResult, ...], bool]:
    """Each run with a disturbance, compared with the report's certified γ; and any BUG.

    ``sha256`` is the spec file's (default: ``prepared.spec.sha256``, set by ``load_spec``).

    Raises
    ------
    UsageError
        The report belongs to another spec, or certifies no L2 gain.
    """
    sha, own = report.get("spec_sha256"), sha256 or prepared.spec.sha256
    if sha is None or own is None or sha != own:
        raise UsageError(
            f"{where} is the report of another spec: its spec_sha256 is {sha}, "
            f"{prepared.path} has {own}; run check on this spec again"
        )
    certified = certified_l2(report)
    if certified is None:
        raise UsageError(f"{where}: no l2_gain test of this report certifies a γ")
    gamma, what = certified
    bug = False
    out = []
    for result in results:
        runs = []
        for run in result.runs:
            if run.gain is None:
                runs.append(run)
                continue
            unmet = unmet_hypotheses(result.scenario, run, held=result.hold is not None)
            text, is_bug = compare_gain(run.gain, gamma, what=what, unmet=unmet)
            bug = bug or is_bug
            if is_bug:
                runs.append(replace(run, warnings=(*run.warnings, text)))
            else:
                runs.append(replace(run, notes=(*run.notes, text)))
        out.append(replace(result, runs=tuple(runs)))
    return tuple(out), bug
