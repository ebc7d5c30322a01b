"""The mode loop and the segment integration: one scenario → :class:`SimulationResult`.

Integration uses :func:`scipy.integrate.solve_ivp` (LSODA by default; Radau, BDF) with
the analytic Jacobian of the closed loop (:mod:`lpvtool.simulate.dynamics`). The time
axis is cut where θ(t) jumps (a ``step``), so that each segment is smooth; box exits
and poles of the plant are events (:mod:`lpvtool.simulate.events`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.integrate

from lpvtool.design import VertexGains
from lpvtool.design.augment import AugmentedOptions
from lpvtool.errors import SpecError, UsageError
from lpvtool.numerics.arrays import readonly as _readonly
from lpvtool.plant.model import LPVModel
from lpvtool.plant.polytope import BOX_TOLERANCE
from lpvtool.simulate.closed_loop import ClosedLoop, assemble, controller_notes
from lpvtool.simulate.disturbance import jump_times, measure_gain
from lpvtool.simulate.dynamics import (
    BudgetExhausted,
    Dynamics,
    Singular,
    StateOverflow,
    plant_functions,
)
from lpvtool.simulate.events import (
    Denominator,
    denominators,
    fmt_theta,
)
from lpvtool.simulate.findings import (
    SCAN_POINTS,
    box_report,
    estimate_notes,
    run_checks,
    singular_stop,
    ud_warning,
)
from lpvtool.simulate.memo import per_model
from lpvtool.simulate.metrics import trajectory_metrics
from lpvtool.simulate.rate_limits import rate_warnings
from lpvtool.simulate.results import SimulationResult, SolverStats, Trajectory
from lpvtool.simulate.sampled import (
    SampledData,
    held_mode,
    held_note,
    held_run,
)
from lpvtool.spec.scenarios import Scenario, Scheduling
from lpvtool.spec.types import DesignSpec

__all__ = [
    "DENSE_SAMPLES",
    "MAX_EVALUATIONS",
    "SCAN_POINTS",
    "CoveringSchedule",
    "RunBudget",
    "simulate",
]

#: Uniform output times added to the solver's steps when a scenario sets no ``samples``.
DENSE_SAMPLES = 1001


#: A box bound whose θ(t) scan stays farther than this fraction of the width from it
#: gets no integrator event: the 20001-point scan is finer than any step the integrator
#: takes, and an event only sees a sign change between two of its steps.
EVENT_MARGIN = 1e-2

#: A pole event runs only where some denominator's |d(θ(t))| on the scan comes below
#: this fraction of its largest value (else a root between two grid points is not there).
POLE_MARGIN = 1e-2

#: Right-hand-side evaluations one run may use before it stops (a count, not a time).
MAX_EVALUATIONS = 2_000_000


@dataclass(frozen=True)
class RunBudget:
    """What one run may spend before it stops, with a partial trajectory and a warning.

    Attributes
    ----------
    max_evaluations
        Right-hand-side evaluations of the integrator per run (≥ 1).
    should_stop
        Asked every 64 evaluations; True stops the run (the CLI's ``--timeout``).
    """

    max_evaluations: int = MAX_EVALUATIONS
    should_stop: Callable[[], bool] | None = None

    def __post_init__(self) -> None:
        """Refuse a budget below one evaluation."""
        if isinstance(self.max_evaluations, bool) or self.max_evaluations < 1:
            raise UsageError(
                f"the evaluation budget must be a positive integer, got {self.max_evaluations}",
                option="max_evaluations",
            )


@dataclass(frozen=True, eq=False)
class CoveringSchedule:
    """The plant in its own parameters θ when the controller is scheduled on ξ(θ).

    Attributes
    ----------
    plant
        The plant model over θ (what is simulated with ``plant: true``).
    schedule
        θ (M, q) → ξ (M, dim ξ), what the controller computes from measured θ.
    coordinates
        The names of ξ (declared scheduling variables, or ``--cover``'s).
    """

    plant: LPVModel
    schedule: Callable[[np.ndarray], np.ndarray]
    coordinates: tuple[str, ...]


def _segments(points: Sequence[float]) -> Iterator[tuple[float, float]]:
    for a, b in zip(points[:-1], points[1:], strict=True):
        if b > a:
            yield a, b


@dataclass
class _Integration:
    """What the segment loop gathers (mutable while it runs)."""

    t_end: float
    stopped: str | None
    switches: list[float]
    ts: list[np.ndarray] = field(default_factory=list)
    ys: list[np.ndarray] = field(default_factory=list)
    seg_of: list[np.ndarray] = field(default_factory=list)
    crossings: list[float] = field(default_factory=list)
    clamps: list[float] = field(default_factory=list)
    helds: list[int | None] = field(default_factory=list)
    nearest_switches: int = 0
    nfev: int = 0
    njev: int = 0
    nlu: int = 0
    status: int = 0
    message: str = ""
    n_segments: int = 0
    #: (j, lower?) of the box bounds that get an event; None: every bound.
    watch: tuple[tuple[int, bool], ...] | None = None
    #: Whether the θ(t) scan brings a denominator of the plant near 0 (its events run).
    near_pole: bool = True


@dataclass
class _Events:
    box: list[Callable[[float, np.ndarray], float]]
    singular: list[Callable[[float, np.ndarray], float]]
    scale: float


def _watched(dyn: Dynamics, theta_grid: np.ndarray) -> tuple[tuple[int, bool], ...]:
    """The box bounds that θ(t)'s scan crosses or comes within EVENT_MARGIN of."""
    tol = BOX_TOLERANCE * dyn.width
    near = EVENT_MARGIN * dyn.width
    out = []
    for j in range(dyn.lower.size):
        if np.min(theta_grid[:, j] - (dyn.lower[j] - tol[j])) < near[j]:
            out.append((j, True))
        if np.min((dyn.upper[j] + tol[j]) - theta_grid[:, j]) < near[j]:
            out.append((j, False))
    return tuple(out)


def _near_pole(dens: Sequence[Denominator], theta_grid: np.ndarray) -> bool:
    """Whether a denominator's |d(θ(t))| on the scan comes within POLE_MARGIN of 0."""
    for den in dens:
        with np.errstate(all="ignore"):
            values = np.abs(np.asarray(den.vector(*theta_grid.T), dtype=float))
        if not np.all(np.isfinite(values)) or values.min() < POLE_MARGIN * values.max():
            return True
    return False


def _events(
    dyn: Dynamics,
    scenario: Scenario,
    dens: Sequence[Denominator],
    watch: Sequence[tuple[int, bool]] | None = None,
) -> _Events:
    """Box-exit events per watched bound, the divergence event, the plant's poles (terminal)."""
    tol = BOX_TOLERANCE * dyn.width
    events: list[Callable[[float, np.ndarray], float]] = []
    every = [(j, lower) for j in range(dyn.lower.size) for lower in (True, False)]
    for j, lower in every if watch is None else watch:

        def below(t: float, s: np.ndarray, j: int = j) -> float:
            return float(dyn.theta(t)[j] - (dyn.lower[j] - tol[j]))

        def above(t: float, s: np.ndarray, j: int = j) -> float:
            return float((dyn.upper[j] + tol[j]) - dyn.theta(t)[j])

        events.append(below if lower else above)
    scale = 1e12 * max(1.0, float(np.max(np.abs(scenario.x0))), float(np.max(np.abs(dyn.x_d))))

    def diverged(t: float, s: np.ndarray) -> float:
        return scale - float(np.max(np.abs(s)))

    diverged.terminal = True  # type: ignore[attr-defined]
    events.append(diverged)
    # a denominator of A or B vanishing between the scan's grid points: terminal events
    singular_events: list[Callable[[float, np.ndarray], float]] = []
    for den in dens:
        d_fn = den.scalar

        def vanishes(t: float, s: np.ndarray, d_fn: Callable[..., Any] = d_fn) -> float:
            return float(d_fn(*dyn.theta(t)))

        vanishes.terminal = True  # type: ignore[attr-defined]
        singular_events.append(vanishes)
    return _Events(events, singular_events, scale)


def _solve_segment(
    dyn: Dynamics,
    scenario: Scenario,
    ev: _Events,
    dens: Sequence[Denominator],
    a: float,
    b: float,
    s0: np.ndarray,
    t_eval: np.ndarray | None,
    run: _Integration,
) -> tuple[Any, bool]:
    """Integrate [a, b]; on a pole of the plant, redo it up to just before. (sol, halted).

    With a ``nearest`` vertex held, the switch to another vertex is a terminal event
    (the last of ``sol.t_events``): the piece ends there and ``sol.status`` is 1.
    """
    settings = scenario.solver
    T = scenario.t_final
    names = dyn.plant.parameter_names

    def solve(stop: float, with_singular: bool) -> Any:
        # Overflow in a step is handled here (a non-finite state stops the run with
        # a message: dynamics.StateOverflow): numpy's warnings would only leak source paths.
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            if t_eval is None:
                sol = lean(stop, with_singular)
                if sol is not None:
                    return sol
            return integrate_to(stop, ev.box + (ev.singular if with_singular else []))

    def integrate_to(stop: float, events: list[Callable[[float, np.ndarray], float]]) -> Any:
        return scipy.integrate.solve_ivp(
            dyn.fun,
            (a, stop),
            s0,
            method=settings.method,
            jac=dyn.jac,
            rtol=settings.rtol,
            atol=settings.atol,
            max_step=settings.max_step,
            events=events + switch,
            t_eval=None if t_eval is None else t_eval[t_eval <= stop],
            dense_output=t_eval is None,
        )

    def lean(stop: float, with_singular: bool) -> Any:
        """The integration without the events that cannot fire, or None to redo it with all.

        Events do not move the steps; they are looked for between steps. The divergence
        event cannot fire if no step's state reaches its scale; a pole's event is left out
        where the θ(t) scan keeps every denominator away from 0 (:data:`POLE_MARGIN`). Their
        (empty) slots are put back, so that the caller reads ``t_events`` as before.
        """
        poles = ev.singular if with_singular and run.near_pole else []
        evaluations = dyn.evaluations
        try:
            sol = integrate_to(stop, ev.box[:-1] + poles)
        except StateOverflow:
            dyn.evaluations = evaluations
            return None
        if sol.status < 0 or not float(np.max(np.abs(sol.y), initial=0.0)) < ev.scale:
            dyn.evaluations = evaluations
            return None
        k = len(ev.box) - 1
        empty = [np.empty(0)] * (1 + (len(ev.singular) if with_singular and not poles else 0))
        parts = sol.t_events
        sol.t_events = [*parts[:k], *empty, *parts[k:]]
        return sol

    switch: list[Callable[[float, np.ndarray], float]] = []
    if dyn.held is not None:

        def gap(t: float, s: np.ndarray) -> float:
            return dyn.switch_gap(t, s)

        gap.terminal = True  # type: ignore[attr-defined]
        gap.direction = 1.0  # type: ignore[attr-defined]
        switch.append(gap)
    n_box = len(ev.box) - 1
    try:
        sol = solve(b, True)
        hits = [
            float(v[0]) for v in sol.t_events[n_box + 1 : n_box + 1 + len(ev.singular)] if v.size
        ]
        if not hits:
            return sol, False
        t_hit = min(hits)  # the step crossed a pole of the plant: redo the segment up to it
        run.stopped = (
            f"plant: true is singular at t = {t_hit:.9g} "
            f"({fmt_theta(names, scenario.signals.at(t_hit), dyn.width)}): a denominator of A "
            f"or B vanishes there ({'; '.join(e for d in dens for e in d.entries)}). The "
            "integration stopped just before; the trajectory is partial."
        )
        stop = t_hit - 1e-9 * T
        return (solve(stop, False) if stop > a else None), True
    except Singular as exc:  # the model could not be evaluated (e.g. log of a negative)
        run.stopped = (
            f"plant: true could not be evaluated at t = {exc.t:.9g} "
            f"({fmt_theta(names, exc.theta, dyn.width)}): {exc.detail}. The integration "
            "stopped just before; the trajectory is partial."
        )
        stop = exc.t - 1e-9 * T
        try:
            return (solve(stop, False) if stop > a else None), True
        except (Singular, StateOverflow, BudgetExhausted):
            return None, True
    except BudgetExhausted as exc:
        run.stopped = f"{exc.why}; the integration stopped there and the trajectory is partial."
        return None, True
    except StateOverflow as exc:
        run.stopped = (
            f"the state overflowed the float range near t = {exc.t:.6g}: the closed loop "
            "diverged; the integration stopped there."
        )
        return None, True


def _integrate(
    dyn: Dynamics,
    scenario: Scenario,
    system: ClosedLoop,
    dens: Sequence[Denominator],
    run: _Integration,
) -> None:
    """The segment loop between θ's jumps, gathering samples and solver statistics."""
    settings = scenario.solver
    T = scenario.t_final
    ev = _events(dyn, scenario, dens, run.watch)
    s0 = np.concatenate([scenario.x0, system.z0])
    dyn.held = None
    run.message = "no integration was needed" if run.t_end == 0 else ""
    points = [0.0, *run.switches, run.t_end]
    # samples: the uniform grid only; else the solver's steps plus a uniform grid of
    # DENSE_SAMPLES points from the dense output (θ, α and u vary between long steps)
    out_grid = np.linspace(0.0, T, settings.samples or DENSE_SAMPLES)
    for a, b in _segments(points):
        dyn.clamp = float(np.nextafter(b, -np.inf)) if b in run.switches else math.inf
        dyn.cache.clear()
        start, switched = a, False
        while True:  # the pieces of [a, b] between switches of a held nearest vertex
            if dyn.mode == "nearest":
                dyn.hold_nearest(s0, switched=switched)
            piece = _integrate_piece(dyn, scenario, ev, dens, (start, b), s0, out_grid, run)
            if piece is None:
                return _finish(run, s0)
            sol, switched = piece
            s0 = sol.y[:, -1]
            if not switched:
                break
            run.nearest_switches += 1
            start = float(sol.t[-1])
    _finish(run, s0)


def _integrate_piece(
    dyn: Dynamics,
    scenario: Scenario,
    ev: _Events,
    dens: Sequence[Denominator],
    span: tuple[float, float],
    s0: np.ndarray,
    out_grid: np.ndarray,
    run: _Integration,
) -> tuple[Any, bool] | None:
    """One piece of a segment: (sol, whether it ended on a nearest switch), None to stop."""
    a, b = span
    n_box = len(ev.box) - 1
    run.clamps.append(dyn.clamp)
    run.helds.append(dyn.held)
    t_eval = None
    if scenario.solver.samples:
        t_eval = np.unique(np.concatenate([[a], out_grid[(out_grid > a) & (out_grid < b)], [b]]))
    sol, halted = _solve_segment(dyn, scenario, ev, dens, a, b, s0, t_eval, run)
    if sol is None:
        return None
    run.n_segments += 1
    run.nfev += int(sol.nfev)
    run.njev += int(sol.njev)
    run.nlu += int(sol.nlu)
    run.status, run.message = int(sol.status), str(sol.message)
    t_seg, y_seg = sol.t, sol.y
    extra = np.empty(0)
    if t_eval is None and sol.sol is not None and t_seg.size > 1:
        extra = out_grid[(out_grid > t_seg[0]) & (out_grid < t_seg[-1])]
        extra = extra[~np.isin(extra, t_seg)]
    if extra.size:  # a short piece (between nearest switches) may hold no grid point
        t_all = np.concatenate([t_seg, extra])
        order = np.argsort(t_all, kind="stable")
        t_seg = t_all[order]
        y_seg = np.concatenate([y_seg, sol.sol(extra)], axis=1)[:, order]
    good = np.all(np.isfinite(y_seg), axis=0)
    run.ts.append(t_seg[good])
    run.ys.append(y_seg[:, good])
    run.seg_of.append(np.full(int(good.sum()), len(run.clamps) - 1))
    for e in range(n_box):
        run.crossings.extend(float(v) for v in sol.t_events[e])
    if sol.t_events[n_box].size:
        run.t_end = float(sol.t_events[n_box][0])
        run.stopped = (
            f"the state grew beyond {ev.scale:.3g} at t = {run.t_end:.6g}: the closed loop "
            "diverged; the integration stopped there."
        )
        return None
    if sol.status < 0:
        run.t_end = float(sol.t[good][-1]) if good.any() else a
        run.stopped = f"the solver failed at t = {run.t_end:.6g}: {sol.message}"
        return None
    if halted:
        return None
    switched = dyn.held is not None and sol.status == 1 and float(sol.t[-1]) < b
    if switched:
        run.status, run.message = 0, "a nearest-vertex switch (eq. 29) ended the piece"
    return sol, switched


def _finish(run: _Integration, s0: np.ndarray) -> None:
    """The initial point only when nothing was integrated (singular at t = 0)."""
    if not run.ts:  # nothing integrated (singular at t = 0): the initial point only
        run.ts, run.ys, run.seg_of = [np.array([0.0])], [s0[:, None]], [np.array([0])]
        run.clamps = run.clamps or [math.inf]
        run.helds = run.helds or [None]


def _outputs(
    dyn: Dynamics,
    t: np.ndarray,
    Y: np.ndarray,
    seg: np.ndarray,
    clamps: Sequence[float],
    helds: Sequence[int | None],
) -> dict[str, Any]:
    """u, α, eq. (28), θ and the u_d residual at every sample, with its segment's θ limit."""
    M = t.size
    out: dict[str, Any] = {
        "u": np.zeros((M, dyn.m)),
        "alpha": np.zeros((M, dyn.N)),
        "raw": np.zeros((M, dyn.N)) if dyn.mode != "measured" else None,
        "theta": np.zeros((M, dyn.lower.size)),
        "ud_residual": np.zeros(M),
        "u_d": np.zeros((M, dyn.m)) if dyn.sys.u_d != "none" else None,
    }
    for k in np.unique(seg):
        rows = seg == k
        dyn.clamp = clamps[int(k)]
        dyn.held = helds[int(k)]
        info = dyn.signals(t[rows], Y[rows])
        for key, array in out.items():
            if array is not None:
                array[rows] = info[key]
    return out


def _run(
    dyn: Dynamics,
    scenario: Scenario,
    mode: Scheduling,
    *,
    dens: Sequence[Denominator],
    progress: Callable[[float], None] | None,
    span: tuple[float, float],
) -> Trajectory:
    """Integrate one scheduling mode of a scenario and measure it."""
    dyn.progress = progress
    dyn.progress_span = span
    T = scenario.t_final
    n = dyn.n
    notes: list[str] = []
    warnings: list[str] = []
    grid = np.linspace(0.0, T, SCAN_POINTS)
    theta_grid = scenario.signals.on(grid)
    t_end, stopped = singular_stop(dyn, scenario, dens, grid, theta_grid)
    switches = [s for s in jump_times(scenario, T) if s < t_end]  # θ's and w's
    run = _Integration(t_end=t_end, stopped=stopped, switches=switches)
    run.watch = _watched(dyn, theta_grid)
    run.near_pole = _near_pole(dens, theta_grid)
    _integrate(dyn, scenario, dyn.sys, dens, run)
    t = np.concatenate(run.ts)
    Y = np.concatenate(run.ys, axis=1).T
    seg = np.concatenate(run.seg_of)
    t_end = float(t[-1]) if run.stopped is not None else T
    out = _outputs(dyn, t, Y, seg, run.clamps, run.helds)
    intervals, crossing_times = box_report(
        dyn, scenario, (run.switches, run.crossings), grid, theta_grid, t_end, notes, warnings
    )
    if run.stopped is not None:
        warnings.append(run.stopped)
    if run.status < 0 and run.stopped is None:
        warnings.append(f"the solver reported: {run.message}")
    ud_inexact = dyn.sys.u_d != "none" and bool(
        (out["ud_residual"] > scenario.steady_state_tol).any()
    )
    if ud_inexact:
        warnings.append(ud_warning(dyn, scenario, t, out["ud_residual"]))
    if out["raw"] is not None:
        notes.extend(estimate_notes(scenario, mode, t, out["raw"], out["alpha"]))
    x_d_for_metrics = scenario.x_d if scenario.controller != "regulation" else None
    goal, input_range = run_checks(
        dyn, scenario, t, Y[:, :n], out, run.stopped is not None, intervals, ud_inexact
    )
    warnings.extend(w for w in (input_range[1], goal[1]) if w is not None)
    stats = SolverStats(
        method=scenario.solver.method,
        nfev=run.nfev,
        njev=run.njev,
        nlu=run.nlu,
        status=run.status,
        message=run.message,
        segments=run.n_segments,
        steps=int(t.size),
    )
    return Trajectory(
        scheduling=mode,
        alpha_variant=scenario.alpha if mode == "estimated" else None,
        t=_readonly(t),
        x=_readonly(Y[:, :n]),
        u=_readonly(out["u"]),
        theta=_readonly(out["theta"]),
        alpha=_readonly(out["alpha"]),
        alpha_estimate=None if out["raw"] is None else _readonly(out["raw"]),
        controller_states=_readonly(Y[:, n:]),
        box_intervals=intervals,
        crossing_times=crossing_times,
        stopped=run.stopped,
        stats=stats,
        metrics=trajectory_metrics(t, Y[:, :n], out["u"], x_d_for_metrics, intervals),
        notes=tuple(notes),
        warnings=tuple(warnings),
        u_d=None if out["u_d"] is None else _readonly(out["u_d"]),
        goal=goal[0],
        input_range=input_range[0],
        ud_inexact=ud_inexact,
        gain=measure_gain(dyn, t, Y, out["u"], out["theta"], discrete=False),
    )


def _compiled(
    plant: LPVModel, scenario: Scenario, entry_texts: Mapping[str, Sequence[Sequence[str]]] | None
) -> tuple[tuple[Callable[..., Any], Callable[..., Any]], Sequence[Denominator]]:
    """The plant's A(θ), B(θ) functions and its denominators, compiled once per model."""
    plant_fns = per_model(plant, "plant functions", lambda: plant_functions(plant))
    if scenario.plant != "true":
        return plant_fns, []
    texts = entry_texts or {}
    key = ("denominators", repr(sorted(texts.items())))  # the texts are only for messages
    return plant_fns, per_model(plant, key, lambda: denominators(plant, texts))


def simulate(
    model: LPVModel,
    gains: VertexGains,
    scenario: Scenario,
    *,
    design: DesignSpec,
    entry_texts: Mapping[str, Sequence[Sequence[str]]] | None = None,
    covering: CoveringSchedule | None = None,
    augmented: AugmentedOptions | None = None,
    progress: Callable[[float], None] | None = None,
    rates: Sequence[tuple[float, float] | None] | None = None,
    budget: RunBudget | None = None,
    sampled: SampledData | None = None,
) -> SimulationResult:
    """Simulate one scenario, once per scheduling mode.

    Parameters
    ----------
    model
        The model the controller is designed on: its vertices are those of ``gains``.
        It is also the simulated plant unless ``covering`` is given.
    gains
        The vertex gains K_i.
    scenario
        A typed scenario (``Spec.simulations``).
    design
        The design data (Q and R of the LQR design, for eqs. 33 and 35).
    entry_texts
        The plant's entries as written in the spec, for messages about its poles.
    covering
        When the controller is scheduled on ξ(θ): the plant over θ and ξ(θ).
    augmented
        Options of the eq. (35) redesign (``tracking3``).
    progress
        Called with the fraction done (0 to 1) during the integration.
    rates
        The spec's declared rate bounds per parameter (None: arbitrarily fast); a θ(t)
        that breaks them is warned about, as a box exit is.
    budget
        What each run may spend (default :class:`RunBudget`): a run over it stops with
        a partial trajectory and a warning.
    sampled
        Sampled data (u held between samples, :class:`~lpvtool.simulate.sampled.SampledData`);
        a discrete plant (``model.domain``) runs as its difference equation without it.

    Returns
    -------
    SimulationResult
        The runs with their trajectories, metrics, notes and warnings.

    Raises
    ------
    SpecError
        If the controller needs what the design does not give (tracking1 needs LQR).
    DesignError
        If the augmented design of tracking3 fails.
    UnsupportedDomain
        If the controller's model and the plant do not fit together in time (a discrete
        controller on a continuous plant without ``sampled``, or another Ts).
    """
    plant = covering.plant if covering is not None else model
    if sampled is not None and sampled.plant is not None:
        plant = sampled.plant
    how = held_mode(model, plant, sampled)
    if scenario.controller == "tracking1" and any(g.P is None for g in gains.gains):
        raise SpecError(
            "controller tracking1 needs the Riccati solutions P_i of an LQR vertex design "
            f"(design.method: lqr); found design.method: {design.method}",
            path=f"simulations.{scenario.name}.controller",
        )
    plant_fns, dens = _compiled(plant, scenario, entry_texts)
    notes = controller_notes(model, gains, design, scenario)
    if covering is not None:
        notes.append(
            "the controller is scheduled on ("
            + ", ".join(covering.coordinates)
            + "): α of eq. (8) at ξ(θ(t)) over the covering's box, as check certifies it; "
            "the plant runs on θ"
        )
    if how is not None:
        notes.append(held_note(how, scenario, plant))
    runs = []
    k = len(scenario.scheduling)
    for i, mode in enumerate(scenario.scheduling):
        system = assemble(
            model, gains, design, scenario, mode, augmented=augmented, plant_domain=plant.domain
        )
        if i == 0:
            notes.extend(system.notes)
        schedule = covering.schedule if covering is not None else None
        dyn = Dynamics(model, system, scenario, mode, plant_fns, plant=plant, schedule=schedule)
        dyn.max_evaluations = (budget or RunBudget()).max_evaluations
        dyn.should_stop = (budget or RunBudget()).should_stop
        span = (i / k, (i + 1) / k)
        runs.append(
            _run(dyn, scenario, mode, dens=dens, progress=progress, span=span)
            if how is None
            else held_run(dyn, scenario, mode, how, dens=dens)
        )
    if progress is not None:
        progress(1.0)
    p = plant.polytope
    return SimulationResult(
        domain=plant.domain,
        hold=None if how is None else how.sample_time,
        scenario=scenario,
        model_name=plant.name,
        states=tuple(plant.states),
        inputs=tuple(plant.inputs),
        parameters=tuple(p.names),
        vertex_labels=tuple(model.polytope.labels),
        bounds=(_readonly(p.lower), _readonly(p.upper)),
        runs=tuple(runs),
        notes=tuple(notes),
        warnings=tuple(
            rate_warnings(scenario.signals, rates, np.linspace(0.0, scenario.t_final, SCAN_POINTS))
            if rates is not None and any(r is not None for r in rates)
            else ()
        ),
    )
