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
grid).  The binding cells are those whose coefficient LMIs have the largest λ_max of
F(Q*) at the optimum (closest to 0), counting only coefficients that a refinement can
move: a coefficient at a corner of its cell is the exact F there, and one at c moves
only along the axes where c is interior (:func:`_refinable`).  Each step tries those
cells' candidates along those axes (bisect, or elevate by 1), compared by the solver's
γ alone on float data (a trial only chooses), and keeps the one that lowers γ most per
added LMI, once it is solved again and verified on interval enclosures; when none
helps, the top cells along every axis, then their joint bisections.

**Floor.**  The same LMI (23), with the true closed loop, imposed only at the points of
the validation grid, with one common Q, minimised: no common Q proves a smaller γ on the
box (the grid's points are in the box).  It is a necessary condition, the solver's
optimum, never a proof, and never counted toward any verdict.

Both time domains for γ_min: the L2 family of the test (eq. (23), or the discrete
bounded-real lemma of :mod:`lpvtool.lmi.families.discrete`) is the one refined and floored;
the feasibility refinement is eq. (11)'s and (22)'s, continuous time only.

Stopping: proven / floor ≤ 1 + tolerance; a requested γ certified; the LMI budget
(``max_lmis``); the CPU budget (``time.process_time``); or no candidate improves.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import TypeVar

import numpy as np

from lpvtool.analysis.grid import GridData
from lpvtool.analysis.refine_cells import CellForms, cell_forms
from lpvtool.analysis.refine_cover import CoverMap, cover_map
from lpvtool.analysis.refine_feasible import NO_GRID_Q_NOTE, grid_common_q, refine_feasible
from lpvtool.analysis.refine_path import (
    BISECTION_WEIGHT,
    DEFAULT_CPU_SECONDS,
    DEFAULT_MAX_LMIS,
    DEFAULT_TOLERANCE,
    FLOOR_NOTE,
    STOP_TEXT,
    RefineBudget,
    Refinement,
    RefineStep,
    StopReason,
    _assemble,
    _Assembled,
    _CellCache,
)
from lpvtool.analysis.results import TruePlant
from lpvtool.lmi.conic.problem import LmiProblem
from lpvtool.lmi.conic.solve import LmiResult, SolverOptions, solve_lmi, solver_gamma_min
from lpvtool.lmi.families import BRL, LQ, LYAPUNOV, Family, LoopData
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
    "annotate",
    "kept",
    "kept_solve",
    "refine_test",
    "refine_gamma_min",
]


def _solve(asm: _Assembled, options: SolverOptions, family: Family = BRL) -> LmiResult:
    return solve_lmi(
        family, asm.terms, asm.data, minimise_gamma=True, options=options, enclosure=asm.enclosure
    )


#: A candidate counts only if it lowers γ by more than this fraction (else: stalled).
MIN_GAIN = 1e-3
#: Refinement tries the candidates of at most this many binding cells per step.
BINDING_CELLS = 3
#: A cell binds when its top refinable coefficient LMI has λ_max within this factor of
#: the top one's (both < 0); within a cell, the coefficients within :data:`AXIS_FACTOR`
#: of its top one name the axes to refine.
BINDING_FACTOR = 100.0
AXIS_FACTOR = 10.0

#: A binding cell, the axes along which to elevate it and those along which to bisect it
#: (None: every axis).
_Binding = tuple[int, tuple[int, ...] | None, tuple[int, ...] | None]


def _refinable(
    c: tuple[int, ...], shape: Sequence[int], cell: Cell, cover: CoverMap | None
) -> tuple[tuple[int, ...], tuple[int, ...]] | None:
    """The axes along which elevation, and bisection, can move the coefficient LMI at c.

    Along an axis where c is interior (0 < c_k < degree_k) both can.  A coefficient at a
    corner of its cell is the exact F at that point (the Bernstein form interpolates its
    corners, and (S1), (S2), (B3) keep them), so nothing moves it: None.  Under a
    covering the cell is a box of ξ, whose corners and ends along a fictitious axis are
    points of the plant only where the θ-cell's corners reach them
    (:meth:`~lpvtool.analysis.refine_cover.CoverMap.corner_images`, a float test: it only
    chooses); where they are not, bisecting θ shrinks the box and can move them.
    """
    interior = tuple(a for a, (ck, n) in enumerate(zip(c, shape, strict=True)) if 0 < ck < n - 1)
    if cover is None:
        return (interior, interior) if interior else None
    images = cover.corner_images(cell)
    ends = tuple(None if a in interior else int(c[a] > 0) for a in range(len(c)))
    every = tuple(range(cover.q_theta))
    if not interior:
        return None if ends in images else ((), every)
    bisect = {cover.kept_index[a] for a in interior} - {None}
    fictitious = [a for a, k in enumerate(cover.kept_index) if k is None]
    if any(a in interior or all(img[a] != ends[a] for img in images) for a in fictitious):
        unkept = set(every) - set(cover.kept_index)
        bisect |= unkept or set(every)
    return interior, tuple(sorted(k for k in bisect if k is not None))


def _binding_cells(
    res: LmiResult,
    owner: Sequence[int],
    cells: Sequence[Cell] = (),
    degree: Sequence[int] = (),
    cover: CoverMap | None = None,
) -> list[_Binding]:
    """The cells whose refinable coefficient LMIs have the largest λ_max of F(Q*).

    At the optimum several LMIs are active (λ_max near 0): those where the true condition
    binds (a cell's corner, :func:`_refinable`: no refinement moves it), and those where
    the relaxation is loose.  The cells ranked by their top refinable λ_max, those within
    :data:`BINDING_FACTOR` of the first (at most :data:`BINDING_CELLS`), each with the
    axes of its coefficients within :data:`AXIS_FACTOR` of its top one.  Without the
    eigenvalues (or ``cells``), the first cells along every axis.
    """
    eigs = res.verification.eigenvalues if res.verification is not None else ()
    if len(eigs) != len(owner):
        return [(c, None, None) for c in sorted(set(owner))[:BINDING_CELLS]]
    if not cells:
        top0: dict[int, float] = {}
        for j, lam in zip(owner, eigs, strict=True):
            top0[j] = max(top0.get(j, -np.inf), lam)
        return [(c, None, None) for c in sorted(top0, key=lambda c: -top0[c])[:BINDING_CELLS]]
    per_cell: dict[int, list[tuple[float, tuple[int, ...], tuple[int, ...]]]] = {}
    k = 0
    for i, cell in enumerate(cells):
        shape = [d + e + 1 for d, e in zip(degree, cell.elevation, strict=True)]
        for c in np.ndindex(*shape):
            axes = _refinable(c, shape, cell, cover)
            if axes is not None:
                per_cell.setdefault(i, []).append((float(eigs[k]), *axes))
            k += 1
    tops = {i: max(lam for lam, _, _ in v) for i, v in per_cell.items()}
    out: list[_Binding] = []
    for i in sorted(tops, key=lambda c: -tops[c])[:BINDING_CELLS]:
        if tops[i] < BINDING_FACTOR * max(tops.values()):
            break
        near = [(e, b) for lam, e, b in per_cell[i] if lam >= AXIS_FACTOR * tops[i]]
        elevate = tuple(sorted({a for e, _ in near for a in e}))
        out.append((i, elevate, tuple(sorted({a for _, b in near for a in b}))))
    return out


def _candidates(
    cells: Sequence[Cell],
    i: int,
    elevate: Sequence[int] | None = None,
    bisect: Sequence[int] | None = None,
) -> list[tuple[str, list[Cell]]]:
    """Bisect cell i along each axis of ``bisect``, or elevate it by 1 along each of ``elevate``.

    None: every axis (θ's for bisection, the Bernstein degrees' (ξ's) for elevation).
    """
    out = []
    cell = cells[i]
    for axis in range(len(cell.bounds)) if bisect is None else bisect:
        lo, hi = cell.bisected(axis)
        out.append((f"bisect cell {i} along axis {axis}", [*cells[:i], lo, hi, *cells[i + 1 :]]))
    for axis in range(len(cell.elevation)) if elevate is None else elevate:
        out.append(
            (
                f"elevate cell {i} along axis {axis}",
                [*cells[:i], cell.elevated(axis, 1), *cells[i + 1 :]],
            )
        )
    return out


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
    cells: Sequence[Cell] | None = None,
    prefix: Sequence[RefineStep] = (),
    cover: CoverMap | None = None,
    family: Family = BRL,
    model_cells: CellForms | None = None,
) -> Refinement:
    """Refine the Bernstein conditions of γ_min from today's (``start``), see the module.

    ``start`` certifies the whole box at ``elevation`` (or ``cells``, reached by the steps
    ``prefix``); ``target`` is a requested γ (stop once certified).  Returns the best
    verified certificate on the path.  Under a covering (``cover``) the cells are cells
    of the plant's θ, each with its box of ξ (:mod:`lpvtool.analysis.refine_cover`); a
    model with cells refines inside them (:mod:`lpvtool.analysis.refine_cells`).  A trial
    only chooses: candidates are compared by the solver's γ on float data
    (:func:`lpvtool.lmi.conic.solve.solver_gamma_min`); the chosen one is assembled in
    interval arithmetic, solved and verified (:func:`lpvtool.lmi.conic.solve.solve_lmi`),
    and becomes the next step only if its verified γ is lower (else the next best).
    """
    t0 = time.process_time()
    forms, trials = _forms_and_trials(model, K, matrices, model_cells, cover, options, family)
    q = len(model.symbols)
    whole = cover.whole(elevation) if cover is not None else whole_box(q, elevation)
    cells = [whole] if cells is None else list(cells)
    cache: _CellCache = {}

    def assemble(cs: Sequence[Cell]) -> _Assembled:
        return _assemble(forms, [cover.xi_cell(c) for c in cs] if cover else cs, cache)

    asm = assemble(cells)
    best = start
    path: list[RefineStep] = list(prefix)

    box = cover if cover is not None else model.polytope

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
            base_degree=tuple(forms.degree),
            covering=cover is not None,
        )

    def out_of_time() -> bool:
        return time.process_time() - t0 >= cpu_seconds

    if best.status != "certified" or best.gamma is None:
        return done("not_certified")
    path.append(
        RefineStep(
            "start" if not prefix else "minimise γ on these cells",
            tuple(cells),
            len(asm.terms),
            best.gamma,
        )
    )
    while True:
        assert best.gamma is not None
        if target is not None and best.gamma <= target:
            return done("target")
        if target is not None and floor is not None and floor > target:
            return done("floor_above_target")
        if floor is not None and floor > 0 and best.gamma <= floor * (1 + tolerance):
            return done("tolerance")
        if out_of_time():
            return done("cpu")
        targeted = _binding_cells(best, asm.owner, cells, forms.degree, cover)
        broad = _binding_cells(best, asm.owner)  # the top cells along every axis
        stages = [
            [c for i, e, b in targeted for c in _candidates(cells, i, e, b)],
            [c for i, _, _ in broad for c in _candidates(cells, i)],
            _joint(cells, [i for i, _, _ in broad]),  # only when no single one helps
        ]
        tried: set[tuple[Cell, ...]] = set()
        chosen = None
        for stage in stages:
            fresh = [(a, nc) for a, nc in stage if tuple(nc) not in tried]
            tried.update(tuple(nc) for _, nc in fresh)
            n = len(asm.terms)
            for _, action, new_cells in _ranked(
                fresh, trials, best.gamma, floor, n, max_lmis, out_of_time
            ):
                if out_of_time():
                    break
                trial_asm = assemble(new_cells)
                res = _solve(trial_asm, options, family)
                if res.status == "certified" and res.gamma is not None and res.gamma < best.gamma:
                    chosen = (action, new_cells, trial_asm, res)
                    break
            if chosen is not None or out_of_time():
                break
        if chosen is None:
            every = [nc for stage in stages[:2] for _, nc in stage]
            if every and all(sum(c.n_lmis(forms.degree) for c in nc) > max_lmis for nc in every):
                return done("max_lmis")
            return done("cpu" if out_of_time() else "stalled")
        action, cells, asm, best = chosen
        assert best.gamma is not None
        path.append(RefineStep(action, tuple(cells), len(asm.terms), best.gamma))


def _forms_and_trials(
    model: LPVModel,
    K: np.ndarray | None,
    matrices: Sequence[str],
    model_cells: CellForms | None,
    cover: CoverMap | None,
    options: SolverOptions,
    family: Family,
) -> tuple[ClosedLoopForms | CellForms, _Trials]:
    """The interval forms that are verified, and the trials on float data that choose."""
    if model_cells is not None:  # its interval data, taken at the midpoints per trial
        return model_cells, _Trials(model_cells, cover, options, family)
    forms = closed_loop_forms(model, K, matrices=matrices, arithmetic="interval")
    float_forms = closed_loop_forms(model, K, matrices=matrices, arithmetic="float")
    return forms, _Trials(float_forms, cover, options, family)


def _ranked(
    candidates: Sequence[tuple[str, list[Cell]]],
    trials: _Trials,
    gamma: float,
    floor: float | None,
    n_lmis: int,
    max_lmis: int,
    out_of_time: Callable[[], bool],
) -> list[tuple[float, str, list[Cell]]]:
    """The candidates within the LMI budget whose solver's γ lowers ``gamma``, best first.

    Each is scored by :func:`_score` on its unverified trial γ
    (:meth:`_Trials.gamma_min`); the caller verifies them in this order.
    """
    ranked: list[tuple[float, str, list[Cell]]] = []
    for action, new_cells in candidates:
        added = sum(c.n_lmis(trials.forms.degree) for c in new_cells) - n_lmis
        if n_lmis + added > max_lmis:
            continue
        if out_of_time():
            break
        claim = trials.gamma_min(new_cells)
        if claim is not None and claim < gamma * (1 - MIN_GAIN):
            score = _score(gamma, claim, floor, added, action.startswith("bisect"))
            ranked.append((score, action, new_cells))
    return sorted(ranked, key=lambda t: -t[0])


class _Trials:
    """The trial solves of one refinement: float coefficient data per cell, computed once."""

    def __init__(
        self,
        forms: ClosedLoopForms | CellForms,
        cover: CoverMap | None,
        options: SolverOptions,
        family: Family,
    ) -> None:
        self.forms, self.cover, self.options, self.family = forms, cover, options, family
        self.cache: dict[Cell, tuple[LoopData, ...]] = {}

    def gamma_min(self, cells: Sequence[Cell]) -> float | None:
        """The solver's γ_min on these cells (float data, unverified)."""
        data: dict[tuple[int, int], LoopData] = {}
        for c in cells:
            xc = self.cover.xi_cell(c) if self.cover is not None else c
            if xc not in self.cache:
                f = self.forms
                loop = f.loop(xc).to_float() if isinstance(f, CellForms) else cell_loop(f, xc)
                self.cache[xc] = loop.data
            for d in self.cache[xc]:
                data[(len(data), len(data))] = d
        terms = tuple(((k, k),) for k in range(len(data)))
        return solver_gamma_min(LmiProblem(self.family, terms, data), self.options)


def _joint(cells: Sequence[Cell], binding: Sequence[int]) -> list[tuple[str, list[Cell]]]:
    """Bisect all the binding cells at once, along each axis.

    Where two cells bind at a common face (the peak of the frozen gain on their edge,
    typically under a covering), bisecting one alone leaves γ where the other holds it.
    """
    if len(binding) < 2:
        return []
    out = []
    for axis in range(len(cells[0].bounds)):
        new: list[Cell] = []
        for i, c in enumerate(cells):
            new.extend(c.bisected(axis) if i in binding else (c,))
        which = ", ".join(str(i) for i in sorted(binding))
        out.append((f"bisect cells {which} along axis {axis}", new))
    return out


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
    *,
    Pi: np.ndarray | None = None,
    truth: TruePlant | None = None,
) -> Refinement | None:
    """The refinement of one test of ``check``, or None where it does not apply.

    It applies to the closed-loop tests under ``auto`` Bernstein conditions.  The L2
    test (γ_min of eq. (23)) refines from today's certificate; a requested γ
    (``target``, None when it is refuted) stops it once certified, and none is needed
    when today's certifies it.  The floor is computed on ``g``, the true closed loop on
    the validation grid.  The feasibility tests (11) and (22) (no γ) refine when today's
    conditions do not certify them (:mod:`lpvtool.analysis.refine_feasible`).
    Under a covering (``truth``: the plant in its own θ) every test refines on cells of
    θ, each with its own box of ξ (:mod:`lpvtool.analysis.refine_cover`), from today's
    Bernstein or vertex conditions.
    """
    covering = truth is not None and choice.kind in ("bernstein", "vertex")
    if role != "closed_loop" or conditions != "auto":
        return None
    if model.cells:  # γ_min inside the model's own cells; feasibility is not refined
        return _refine_in_cells(model, K, choice, family, gmin, res, solver, budget, g, target)
    if choice.kind != "bernstein" and not covering:
        return None
    cover = cover_map(model, truth) if covering and truth is not None else None
    if not family.has_gamma:
        return _refine_feasible_test(
            model, K, choice, family, res, solver, budget, g, Pi, cover=cover
        )
    if gmin is None or gmin.status == "not_applicable":
        return None  # nothing to start from: today's result stands
    if family is not BRL and gmin.status != "certified":
        return None  # the feasibility refinement below is eq. (11)'s, continuous time
    if target is not None and res is not None and res.status == "certified":
        return None
    t0 = time.process_time()
    elevation = choice.elevation or (0,) * len(model.symbols)  # vertex conditions: none
    cells: tuple[Cell, ...] | None = None
    prefix: tuple[RefineStep, ...] = ()
    start = gmin
    if gmin.status != "certified":
        # no γ at all: first refine for a feasible Q (the Lyapunov block of (23) is (11)),
        # then minimise γ on those cells and refine from there
        feasible = _refine_feasible_test(
            model, K, choice, LYAPUNOV, gmin, solver, budget, g, None, cover=cover
        )
        if feasible is None or feasible.result.status != "certified":
            return feasible and replace(feasible, family=family)
        cells, prefix = feasible.cells, feasible.path
        forms = closed_loop_forms(model, K, matrices=choice.coordinates.matrices)
        xi_cells = [cover.xi_cell(c) for c in cells] if cover is not None else cells
        start = _solve(_assemble(forms, xi_cells), solver, family)
    ref = refine_gamma_min(
        model,
        K,
        choice.coordinates.matrices,
        elevation,
        start,
        options=solver,
        floor=common_q_floor(g, solver, family) if g is not None else None,
        tolerance=budget.tolerance,
        max_lmis=budget.max_lmis,
        cpu_seconds=max(budget.cpu_seconds - (time.process_time() - t0), 0.0),
        target=target,
        cells=cells,
        prefix=prefix,
        cover=cover,
        family=family,
    )
    return ref


def _refine_in_cells(
    model: LPVModel,
    K: np.ndarray,
    choice: ConditionChoice,
    family: Family,
    gmin: LmiResult | None,
    res: LmiResult | None,
    solver: SolverOptions,
    budget: RefineBudget,
    g: GridData | None,
    target: float | None,
) -> Refinement | None:
    """γ_min refined by sub-cells of the model's own cells, from today's certificate."""
    if not family.has_gamma or choice.kind != "bernstein" or gmin is None:
        return None
    if gmin.status != "certified" or (target is not None and res and res.status == "certified"):
        return None
    t0 = time.process_time()
    matrices = choice.coordinates.matrices
    elevation = choice.elevation or (0,) * len(model.symbols)
    forms = cell_forms(model, K, matrices)
    return refine_gamma_min(
        model,
        K,
        matrices,
        elevation,
        gmin,
        options=solver,
        floor=common_q_floor(g, solver, family) if g is not None else None,
        tolerance=budget.tolerance,
        max_lmis=budget.max_lmis,
        cpu_seconds=max(budget.cpu_seconds - (time.process_time() - t0), 0.0),
        target=target,
        cells=forms.start_cells(tuple(elevation)),
        family=family,
        model_cells=forms,
    )


def _refine_feasible_test(
    model: LPVModel,
    K: np.ndarray,
    choice: ConditionChoice,
    family: Family,
    res: LmiResult | None,
    solver: SolverOptions,
    budget: RefineBudget,
    g: GridData | None,
    Pi: np.ndarray | None,
    *,
    cover: CoverMap | None = None,
) -> Refinement | None:
    if res is None or res.status in ("certified", "not_applicable"):
        return None
    if family not in (LYAPUNOV, LQ):
        return None  # eq. (11) and (22) only: the discrete families are not refined for feasibility
    return refine_feasible(
        model,
        K,
        family,
        choice.coordinates.matrices,
        choice.elevation or (0,) * len(model.symbols),  # vertex conditions: none
        res,
        options=solver,
        Pi=np.eye(len(model.states)) if Pi is None else Pi,
        grid_q=grid_common_q(g, solver) if g is not None else None,
        max_lmis=budget.max_lmis,
        cpu_seconds=budget.cpu_seconds,
        cover=cover,
    )


_S = TypeVar("_S")


def annotate(solved: _S, ref: Refinement | None) -> _S:
    """A test's solved stage with what the grid adds: that no common Q exists there.

    ``solved`` is a dataclass with a ``message`` (the analysis' stage 1).  The status is
    untouched: the grid's finding refutes the common-Q class, not the closed loop.
    """
    if ref is None or ref.grid_q is None or ref.grid_q.exists is not False:
        return solved
    message = getattr(solved, "message")  # noqa: B009  # any dataclass with a message
    return replace(solved, message=f"{message}; {NO_GRID_Q_NOTE}")  # type: ignore[type-var]


def kept(start: LmiResult | None, new: LmiResult | None) -> bool:
    """Whether the refined γ_min replaces today's: certified, and no larger (monotone).

    Any certified γ replaces none.
    """
    if new is None or new.gamma is None or new.status != "certified":
        return False
    if start is None or start.gamma is None or start.status != "certified":
        return True
    return new.gamma <= start.gamma


def kept_solve(
    family: Family,
    start_gmin: LmiResult | None,
    new_gmin: LmiResult | None,
    start_res: LmiResult | None,
    new_res: LmiResult | None,
) -> bool:
    """Whether a refined solve replaces today's.

    γ_min by :func:`kept`; a feasibility test (11), (22) when it is certified and
    today's is not.
    """
    if family.has_gamma:
        return kept(start_gmin, new_gmin)
    old = start_res.status if start_res is not None else None
    return new_res is not None and new_res.status == "certified" and old != "certified"
