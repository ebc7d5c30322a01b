"""Adaptive refinement of the Bernstein relaxation of eq. (23), and the common-Q floor.

**Refinement** (issue 19).  The default conditions of γ_min (Theorem 3.2, eq. (23), under
the Bernstein relaxation (B1) of :mod:`lpvtool.lmi.relaxations.bernstein`) are refined
where they bind, by two exact means, with one common Q shared by every cell:

- degree elevation of one cell along one parameter (B3): its new coefficients are convex
  combinations of the old, so every certificate of the old LMIs satisfies the new;
- bisection of one cell along one parameter, by de Casteljau (S1)/(S2) of
  :mod:`lpvtool.lmi.relaxations.subdivide`: the halves' coefficients are convex
  combinations of the cell's, so again the old certificate satisfies the new LMIs.

So the optimal γ never increases along the path, and the best certificate so far is kept
regardless (each candidate's certificate is the solver's claim, verified on interval
enclosures of ALL its coefficient LMIs by the usual path of
:func:`lpvtool.lmi.conic.solve.solve_lmi`; the caller then checks it on the true plant's
grid).  The binding cell is the one whose coefficient LMI has the largest λ_max of F(Q*)
at the optimum (closest to 0).  Each step solves every candidate refinement of that cell
(bisect or elevate, along each axis) and keeps the one that lowers γ most per added LMI.

**Floor.**  The same LMI (23), with the true closed loop, imposed only at the points of
the validation grid, with one common Q, minimised: no common Q proves a smaller γ on the
box (the grid's points are in the box).  It is a necessary condition, the solver's
optimum, never a proof, and never counted toward any verdict.

Both time domains: the L2 family of the test (eq. (23), or the discrete bounded-real lemma of
:mod:`lpvtool.lmi.families.discrete`) is the one refined and floored.

Stopping: proven / floor ≤ 1 + tolerance; a requested γ certified; the LMI budget
(``max_lmis``); the CPU budget (``time.process_time``); or no candidate improves.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from lpvtool.analysis.grid import GridData
from lpvtool.lmi.conic.solve import LmiResult, SolverOptions, solve_lmi
from lpvtool.lmi.data import EnclosedPairs, as_interval
from lpvtool.lmi.families import BRL, Family, LoopData
from lpvtool.lmi.relaxations.bernstein import ClosedLoopForms, closed_loop_forms
from lpvtool.lmi.relaxations.conditions import ConditionChoice
from lpvtool.lmi.relaxations.subdivide import Cell, cell_loop, whole_box
from lpvtool.plant.model import LPVModel

__all__ = [
    "DEFAULT_CPU_SECONDS",
    "DEFAULT_MAX_LMIS",
    "DEFAULT_TOLERANCE",
    "Refinement",
    "RefineBudget",
    "RefineStep",
    "FLOOR_NOTE",
    "STOP_TEXT",
    "StopReason",
    "common_q_floor",
    "kept",
    "refine_test",
    "refine_gamma_min",
]

#: What the floor is, in every report that shows it.
FLOOR_NOTE = (
    "common-Q floor: (23) with one Q at the validation grid's points only, minimised; "
    "a necessary condition (no common Q proves less), not a proof"
)
#: Refinement stops once proven / floor ≤ 1 + this.
DEFAULT_TOLERANCE = 0.02
#: Most coefficient LMIs a refined test may use.
DEFAULT_MAX_LMIS = 400
#: CPU seconds (time.process_time) refinement may spend on one test.
DEFAULT_CPU_SECONDS = 6.0

StopReason = Literal[
    "tolerance", "target", "floor_above_target", "max_lmis", "cpu", "stalled", "not_certified"
]

#: What each stop means, for the report.
STOP_TEXT: dict[str, str] = {
    "tolerance": "proven / floor ≤ 1 + tolerance",
    "target": "the requested γ is certified",
    "floor_above_target": "the common-Q floor is above the requested γ",
    "max_lmis": "the LMI budget ended",
    "cpu": "the CPU-time budget ended",
    "stalled": "no refinement of the binding cells lowered γ by 0.1 %",
    "not_certified": "today's conditions certify no γ to start from",
}

Pairs = Mapping[tuple[int, int], LoopData]


@dataclass(frozen=True)
class RefineBudget:
    """When refinement stops: proven / floor ≤ 1 + ``tolerance``, or a budget ends.

    ``max_lmis``: coefficient LMIs per test; ``cpu_seconds``: CPU time
    (``time.process_time``) per test, which only stops refinement early (tests that
    must be reproducible set a small ``max_lmis`` instead).
    """

    tolerance: float = DEFAULT_TOLERANCE
    max_lmis: int = DEFAULT_MAX_LMIS
    cpu_seconds: float = DEFAULT_CPU_SECONDS

    def __post_init__(self) -> None:
        if not (np.isfinite(self.tolerance) and self.tolerance >= 0):
            raise ValueError(f"tolerance: expected a number ≥ 0, found {self.tolerance!r}")
        if self.max_lmis < 1 or not self.cpu_seconds >= 0:
            raise ValueError("refinement budget: expected max_lmis ≥ 1 and cpu_seconds ≥ 0")


@dataclass(frozen=True)
class RefineStep:
    """One step of the path: the cells after it, their LMIs and the proven γ."""

    action: str
    cells: tuple[Cell, ...]
    n_lmis: int
    gamma: float

    def as_dict(self, lower: Sequence[float], upper: Sequence[float]) -> dict[str, object]:
        """JSON-ready form (cells in θ)."""
        return {
            "action": self.action,
            "cells": [c.as_dict(lower, upper) for c in self.cells],
            "lmis": self.n_lmis,
            "gamma": self.gamma,
        }


@dataclass(frozen=True)
class Refinement:
    """The refined γ_min: the best verified certificate on the path, and the path.

    ``result`` is the certificate of the last step (the start's when no step helped);
    ``terms``, ``data`` (floats) and ``enclosure`` (intervals) are its LMIs, for the
    checks that follow.  ``floor`` is the common-Q floor on the grid, if computed.
    """

    result: LmiResult
    terms: tuple[tuple[tuple[int, int], ...], ...]
    data: Pairs
    enclosure: Pairs
    path: tuple[RefineStep, ...]
    stopped: StopReason
    floor: float | None
    cpu_seconds: float
    lower: tuple[float, ...] = ()
    upper: tuple[float, ...] = ()

    @property
    def n_lmis(self) -> int:
        """Coefficient LMIs of the final conditions."""
        return len(self.terms)

    def as_dict(self) -> dict[str, object]:
        """JSON-ready: the path (cells in θ), why it stopped, the floor, the CPU time."""
        return {
            "stopped": self.stopped,
            "stopped_because": STOP_TEXT[self.stopped],
            "common_q_floor": self.floor,
            "floor_note": FLOOR_NOTE,
            "lmis": self.n_lmis,
            "path": [s.as_dict(self.lower, self.upper) for s in self.path],
        }


@dataclass(frozen=True)
class _Assembled:
    terms: tuple[tuple[tuple[int, int], ...], ...]
    data: Pairs
    enclosure: Pairs
    owner: tuple[int, ...]  # the cell of each LMI


#: Per cell: its enclosed data (as float64 Intervals, converted once) and its floats.
_CellCache = dict[Cell, tuple[tuple[LoopData, ...], tuple[LoopData, ...]]]


def _enclosed(d: LoopData) -> LoopData:
    """The same enclosures as float64 Intervals (what every verification converts to)."""
    fields = (as_interval(getattr(d, f)) for f in LoopData.FIELDS)
    return LoopData(*fields)  # type: ignore[arg-type]  # Intervals: what term_intervals takes


def _assemble(
    forms: ClosedLoopForms, cells: Sequence[Cell], cache: _CellCache | None = None
) -> _Assembled:
    """All cells' coefficient LMIs, keyed (k, k), one common Q (float data = midpoints)."""
    iv: dict[tuple[int, int], LoopData] = {}
    fl: dict[tuple[int, int], LoopData] = {}
    owner: list[int] = []
    cache = {} if cache is None else cache
    for i, cell in enumerate(cells):
        if cell not in cache:
            loop = cell_loop(forms, cell)
            cache[cell] = (tuple(_enclosed(d) for d in loop.data), loop.to_float().data)
        enclosed, flt = cache[cell]
        for d_iv, d_fl in zip(enclosed, flt, strict=True):
            k = len(owner)
            iv[(k, k)], fl[(k, k)] = d_iv, d_fl
            owner.append(i)
    terms = tuple(((k, k),) for k in range(len(owner)))
    return _Assembled(terms, fl, EnclosedPairs(iv), tuple(owner))


def _solve(asm: _Assembled, options: SolverOptions, family: Family = BRL) -> LmiResult:
    return solve_lmi(
        family, asm.terms, asm.data, minimise_gamma=True, options=options, enclosure=asm.enclosure
    )


#: A candidate counts only if it lowers γ by more than this fraction (else: stalled).
MIN_GAIN = 1e-3
#: Refinement tries the candidates of this many binding cells per step.
BINDING_CELLS = 3


def _binding_cells(res: LmiResult, owner: Sequence[int]) -> list[int]:
    """The cells whose coefficient LMIs have the largest λ_max of F(Q*) (closest to 0).

    At the optimum several LMIs are active: those where the true condition binds, and
    those where the relaxation is loose; only a trial solve tells them apart, so the
    candidates of the first :data:`BINDING_CELLS` cells are all tried.
    """
    eigs = res.verification.eigenvalues if res.verification is not None else ()
    if len(eigs) != len(owner):
        return sorted(set(owner))[:BINDING_CELLS]
    top: dict[int, float] = {}
    for cell, lam in zip(owner, eigs, strict=True):
        top[cell] = max(top.get(cell, -np.inf), lam)
    return sorted(top, key=lambda c: -top[c])[:BINDING_CELLS]


def _candidates(cells: Sequence[Cell], i: int) -> list[tuple[str, list[Cell]]]:
    """Bisect cell i along each axis, or elevate it by 1 along each axis."""
    out = []
    cell = cells[i]
    for axis in range(len(cell.bounds)):
        lo, hi = cell.bisected(axis)
        out.append((f"bisect cell {i} along axis {axis}", [*cells[:i], lo, hi, *cells[i + 1 :]]))
        out.append(
            (
                f"elevate cell {i} along axis {axis}",
                [*cells[:i], cell.elevated(axis, 1), *cells[i + 1 :]],
            )
        )
    return out


#: Bisection's score is weighted by this against elevation's: on a cell of width h a
#: bisection's gain compounds in its children (the Bernstein hull converges as O(h²) under
#: subdivision, only as O(1/k) under elevation by k: Prautzsch, Boehm and Paluszny 2002,
#: ch. 6), which a one-step comparison per LMI does not see.
BISECTION_WEIGHT = 2.0


def _score(old: float, new: float, floor: float | None, added: int, bisection: bool) -> float:
    """How much a candidate lowers the bound per added LMI: log of the gap's ratio.

    The gap is γ − floor when the floor is known (else γ itself): a candidate that
    halves the remaining gap scores the same wherever along the path it comes.
    """
    base = floor if floor is not None and 0 < floor < new else 0.0
    gain = float(np.log((old - base) / (new - base)))
    return gain / max(added, 1) * (BISECTION_WEIGHT if bisection else 1.0)


def refine_gamma_min(
    model: LPVModel,
    K: np.ndarray,
    matrices: Sequence[str],
    elevation: Sequence[int],
    start: LmiResult,
    *,
    options: SolverOptions,
    floor: float | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    max_lmis: int = DEFAULT_MAX_LMIS,
    cpu_seconds: float = DEFAULT_CPU_SECONDS,
    target: float | None = None,
    family: Family = BRL,
) -> Refinement:
    """Refine the Bernstein conditions of γ_min from today's (``start``), see the module.

    ``start`` is the certificate of the whole box at ``elevation``; ``target`` a requested
    γ (stop once it is certified).  Returns the best verified certificate on the path.
    """
    t0 = time.process_time()
    forms = closed_loop_forms(model, K, matrices=matrices, arithmetic="interval")
    q = len(model.symbols)
    cells: list[Cell] = [whole_box(q, elevation)]
    cache: _CellCache = {}
    asm = _assemble(forms, cells, cache)
    best = start
    path: list[RefineStep] = []

    box = model.polytope

    def done(stopped: StopReason) -> Refinement:
        return Refinement(
            best,
            asm.terms,
            asm.data,
            asm.enclosure,
            tuple(path),
            stopped,
            floor,
            time.process_time() - t0,
            tuple(float(x) for x in box.lower),
            tuple(float(x) for x in box.upper),
        )

    if best.status != "certified" or best.gamma is None:
        return done("not_certified")
    path.append(RefineStep("start", tuple(cells), len(asm.terms), best.gamma))
    while True:
        assert best.gamma is not None
        if target is not None and best.gamma <= target:
            return done("target")
        if target is not None and floor is not None and floor > target:
            return done("floor_above_target")
        if floor is not None and floor > 0 and best.gamma <= floor * (1 + tolerance):
            return done("tolerance")
        if time.process_time() - t0 >= cpu_seconds:
            return done("cpu")
        trials = []
        candidates = [c for i in _binding_cells(best, asm.owner) for c in _candidates(cells, i)]
        for action, new_cells in candidates:
            added = sum(c.n_lmis(forms.degree) for c in new_cells) - len(asm.terms)
            if len(asm.terms) + added > max_lmis:
                continue
            if time.process_time() - t0 >= cpu_seconds:
                break
            trial_asm = _assemble(forms, new_cells, cache)
            res = _solve(trial_asm, options, family)
            if (
                res.status == "certified"
                and res.gamma is not None
                and res.gamma < best.gamma * (1 - MIN_GAIN)
            ):
                score = _score(best.gamma, res.gamma, floor, added, action.startswith("bisect"))
                trials.append((score, action, new_cells, trial_asm, res))
        if not trials:
            over = all(sum(c.n_lmis(forms.degree) for c in nc) > max_lmis for _, nc in candidates)
            if over:
                return done("max_lmis")
            return done("cpu" if time.process_time() - t0 >= cpu_seconds else "stalled")
        _, action, cells, asm, best = max(trials, key=lambda t: t[0])
        assert best.gamma is not None
        path.append(RefineStep(action, tuple(cells), len(asm.terms), best.gamma))


def common_q_floor(g: GridData, options: SolverOptions, family: Family = BRL) -> float | None:
    """The common-Q floor of eq. (23): min γ with one Q at the grid's points only.

    Necessary, not sufficient: every Q that proves (23) on the box satisfies it at these
    points, so no common-Q certificate proves less.  The solver's optimum (its γ, with
    the solver's tolerance, its Q checked on the grid's float data); None if the solver
    does not find one.
    """
    pairs = {(k, k): LoopData(g.A[k], g.Bw[k], g.C[k], g.Dw[k]) for k in range(len(g.theta))}
    terms = tuple(((k, k),) for k in range(len(g.theta)))
    res = solve_lmi(family, terms, pairs, minimise_gamma=True, options=options, enclosure=None)
    if res.status != "certified" or res.gamma is None or not np.isfinite(res.gamma):
        return None  # no common Q on the grid at all, or the solver failed: no floor
    return float(res.gamma)


def refine_test(
    model: LPVModel,
    K: np.ndarray,
    choice: ConditionChoice,
    role: str,
    family: Family,
    gmin: LmiResult | None,
    res: LmiResult | None,
    conditions: str,
    solver: SolverOptions,
    budget: RefineBudget,
    g: GridData | None,
    target: float | None,
) -> Refinement | None:
    """The refinement of one test of ``check``, or None where it does not apply.

    It applies to the closed-loop L2 test (γ_min of eq. (23)) under ``auto`` Bernstein
    conditions, from today's certificate; a requested γ (``target``, None when it is
    refuted) stops it once certified, and none is needed when today's certifies it.
    The floor is computed on ``g``, the true closed loop on the validation grid.
    """
    if not family.has_gamma or role != "closed_loop" or choice.kind != "bernstein":
        return None
    if conditions != "auto" or gmin is None or gmin.status != "certified":
        return None  # nothing to start from: today's result stands
    if target is not None and res is not None and res.status == "certified":
        return None
    return refine_gamma_min(
        model,
        K,
        choice.coordinates.matrices,
        choice.elevation,
        gmin,
        options=solver,
        floor=common_q_floor(g, solver, family) if g is not None else None,
        tolerance=budget.tolerance,
        max_lmis=budget.max_lmis,
        cpu_seconds=budget.cpu_seconds,
        target=target,
        family=family,
    )


def kept(start: LmiResult | None, new: LmiResult | None) -> bool:
    """Whether the refined γ_min replaces today's: certified, and no larger (monotone)."""
    if start is None or start.gamma is None or new is None or new.gamma is None:
        return False
    return new.status == "certified" and new.gamma <= start.gamma
