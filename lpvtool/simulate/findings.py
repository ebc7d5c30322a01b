"""What a run found, whichever way it was integrated: poles, box exits, goal, notes.

Shared by the ODE runs (:mod:`lpvtool.simulate.run`) and the held-input runs
(:mod:`lpvtool.simulate.sampled`): where the plant is singular along θ(t), where θ(t)
leaves the box, whether x reaches its target and u stays in its bounds, and what the
scheduling estimate of eq. (28) did.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from lpvtool.plant.polytope import BOX_TOLERANCE
from lpvtool.simulate.checks import (
    GoalCheck,
    GoalContext,
    InputRange,
    goal_check,
    input_range_check,
)
from lpvtool.simulate.dynamics import NEAREST_HYSTERESIS, Dynamics
from lpvtool.simulate.events import (
    Denominator,
    box_crossings,
    describe_intervals,
    fmt_theta,
    intervals_outside,
    singular_time,
    true_intervals,
)
from lpvtool.spec.scenarios import Scenario, Scheduling

__all__ = [
    "SCAN_POINTS",
    "box_report",
    "estimate_notes",
    "run_checks",
    "singular_stop",
    "ud_warning",
]

#: Points of the θ(t) scans for box crossings and poles of the plant.
SCAN_POINTS = 20001


def singular_stop(
    dyn: Dynamics,
    scenario: Scenario,
    dens: Sequence[Denominator],
    grid: np.ndarray,
    theta_grid: np.ndarray,
) -> tuple[float, str | None]:
    """Where the symbolic plant is singular along θ(t) (from a scan): stop just before."""
    T = scenario.t_final
    if not dens:
        return T, None
    hit = singular_time(dyn.plant, scenario, dens, grid, theta_grid)
    if hit is None:
        return T, None
    t_sing, den = hit
    theta_s = scenario.signals.at(t_sing)
    t_end = max(0.0, t_sing - 1e-9 * T) if t_sing > 0 else 0.0
    names = dyn.plant.parameter_names
    return t_end, (
        f"plant: true is singular at t = {t_sing:.9g} "
        f"({fmt_theta(names, theta_s, dyn.width)}): the denominator {den.expr} of "
        f"{'; '.join(den.entries)} is 0 there, so that entry is not finite. The "
        f"integration stopped just before, at t = {t_end:.12g}; the trajectory is partial. "
        "Try plant: polytopic, or signals that keep θ inside the box."
    )


def box_report(
    dyn: Dynamics,
    scenario: Scenario,
    found: tuple[Sequence[float], Sequence[float]],
    grid: np.ndarray,
    theta_grid: np.ndarray,
    t_end: float,
    notes: list[str],
    warnings: list[str],
) -> tuple[tuple[tuple[float, float], ...], tuple[float, ...]]:
    """Where θ(t) left the box: the integrator's events, checked against a θ(t) scan.

    ``found`` is (θ's jump times, the crossings the integrator's events found).
    """
    sig = scenario.signals
    T = scenario.t_final
    switches, crossings = found
    cuts = sorted({*crossings, *switches})
    scan = [c for c in box_crossings(sig, dyn.lower, dyn.upper, grid, theta_grid) if c <= t_end]

    def near(c: float, times: Sequence[float]) -> bool:
        return any(abs(c - e) <= 1e-9 * T for e in times)

    jumps = [c for c in scan if near(c, switches)]
    missed = [c for c in scan if not near(c, crossings) and not near(c, switches)]
    if missed:
        notes.append(
            f"{len(missed)} box crossing(s) between integrator steps were found by scanning "
            f"θ(t) on a {SCAN_POINTS}-point grid"
        )
    crossing_times = tuple(sorted({*crossings, *missed, *jumps}))
    intervals = intervals_outside(sig, dyn.lower, dyn.upper, [*cuts, *missed], t_end)
    if intervals:
        tol = BOX_TOLERANCE * dyn.width
        names = dyn.plant.parameter_names
        which = sorted(
            {
                f"{nm} {'<' if lo_hit else '>'} {bound:g}"
                for j, nm in enumerate(names)
                for lo_hit, bound in ((True, dyn.lower[j]), (False, dyn.upper[j]))
                if np.any(
                    (theta_grid[grid <= t_end, j] < bound - tol[j])
                    if lo_hit
                    else (theta_grid[grid <= t_end, j] > bound + tol[j])
                )
            }
        )
        total = sum(b - a for a, b in intervals)
        there = (
            "the symbolic plant is evaluated at θ as given, α of eq. (8) (measured "
            "scheduling) at θ clipped to the box"
            if scenario.plant == "true"
            else "the polytopic plant and α of eq. (8) (measured scheduling) use θ clipped "
            "to the box"
        )
        warnings.append(
            f"θ(t) leaves the parameter box ({', '.join(which)}) on "
            f"{describe_intervals(intervals)}, {total:.6g} s in all ({100 * total / T:.3g} % "
            f"of t_final): the LMI certificate does not cover these intervals. There, {there}."
        )
    return intervals, crossing_times


def estimate_notes(
    scenario: Scenario,
    mode: Scheduling,
    t: np.ndarray,
    raw: np.ndarray,
    alpha: np.ndarray,
) -> list[str]:
    """What eq. (28) gave, and how the estimated or nearest α was formed from it."""
    sums = raw.sum(axis=1)
    notes = [
        f"eq. (28) as written gave Σα_i in [{sums.min():.3g}, {sums.max():.3g}] and "
        f"α_i in [{raw.min():.3g}, {raw.max():.3g}]"
    ]
    if mode == "estimated":
        if scenario.alpha == "raw":
            notes.append("alpha: raw: the controller used eq. (28) as written")
        else:
            fallback = np.all(raw <= 0, axis=1)
            text = "alpha: normalised: α_i = max(0, 1 − ‖x_i − x‖) / Σ_j max(0, 1 − ‖x_j − x‖)"
            if fallback.any():
                spans = true_intervals(t, fallback)
                text += (
                    f"; every α_i clipped to 0 on {describe_intervals(spans)}, where the "
                    "nearest vertex (eq. 29) was used"
                )
            notes.append(text)
    else:
        changes = int(np.count_nonzero(np.any(np.diff(alpha, axis=0) != 0, axis=1)))
        used = sorted({int(np.argmax(a)) + 1 for a in alpha})
        notes.append(
            f"nearest (eq. 29) used vertices {used} with {changes} switch(es); ties "
            f"(at t = 0 every vertex loop starts at x0) go to vertex "
            f"{scenario.initial_vertex + 1} (initial_vertex); a held vertex gives way only "
            f"to one nearer by {NEAREST_HYSTERESIS:.0%} of its distance (hysteresis, so that "
            "each switch is an event of the integration, not a chatter inside its steps)"
        )
    return notes


def ud_warning(dyn: Dynamics, scenario: Scenario, t: np.ndarray, residual: np.ndarray) -> str:
    """Where 0 = A x_d + B u_d (tracking2) has no exact solution, and what that means."""
    spans = true_intervals(t, residual > scenario.steady_state_tol)
    model_kind = "A(θ), B(θ)" if dyn.sys.u_d == "model" else "Σα_i A_i, Σα_i B_i"
    return (
        f"no exact u_d: 0 = A x_d + B u_d (with {model_kind}) has no solution on "
        f"{describe_intervals(spans)} (relative residual up to {residual.max():.3g} > "
        f"{scenario.steady_state_tol:g}): x_d = {dyn.x_d.tolist()} is not an "
        "admissible steady state there, so the least-squares u_d is used and x "
        "cannot settle at x_d."
    )


def run_checks(
    dyn: Dynamics,
    scenario: Scenario,
    t: np.ndarray,
    x: np.ndarray,
    out: Mapping[str, Any],
    stopped: bool,
    intervals: Sequence[tuple[float, float]],
    ud_inexact: bool,
) -> tuple[tuple[GoalCheck, str | None], tuple[InputRange | None, str | None]]:
    """The run's goal and input-range checks, each with its warning (or None)."""
    context = GoalContext(
        mode=dyn.mode,
        vertex_labels=tuple(dyn.model.polytope.labels),
        B_vertices=dyn.Bv,
        saturation=scenario.saturation,
        ud_inexact=ud_inexact,
        outside_box=float(sum(b - a for a, b in intervals)),
        units=dict(scenario.units),
    )
    goal = goal_check(
        t,
        x,
        out["u"],
        out["alpha"],
        x0=scenario.x0,
        x_d=scenario.x_d if scenario.controller != "regulation" else None,
        states=tuple(dyn.plant.states),
        stopped=stopped,
        context=context,
    )
    input_range: tuple[InputRange | None, str | None] = (None, None)
    if scenario.input_bounds is not None:
        input_range = input_range_check(
            t,
            out["u"],
            scenario.input_bounds,
            inputs=tuple(dyn.plant.inputs),
            saturated=scenario.saturation is not None,
        )
    return goal, input_range
