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

Both time domains for γ_min: the L2 family of the test (eq. (23), or the discrete
bounded-real lemma of :mod:`lpvtool.lmi.families.discrete`) is the one refined and floored;
the feasibility refinement is eq. (11)'s and (22)'s, continuous time only.

Stopping: proven / floor ≤ 1 + tolerance; a requested γ certified; the LMI budget
(``max_lmis``); the CPU budget (``time.process_time``); or no candidate improves.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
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
from lpvtool.lmi.conic.solve import LmiResult, SolverOptions, solve_lmi
from lpvtool.lmi.families import BRL, LQ, LYAPUNOV, Family, LoopData
from lpvtool.lmi.relaxations.bernstein import ClosedLoopForms, closed_loop_forms
from lpvtool.lmi.relaxations.conditions import ConditionChoice
from lpvtool.lmi.relaxations.subdivide import Cell, whole_box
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
    for axis in range(len(cell.bounds)):  # θ's axes (under a covering, not ξ's)
        lo, hi = cell.bisected(axis)
        out.append((f"bisect cell {i} along axis {axis}", [*cells[:i], lo, hi, *cells[i + 1 :]]))
    for axis in range(len(cell.elevation)):  # the Bernstein degrees' axes (ξ's)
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

    ``start`` is the certificate of the whole box at ``elevation`` (or of ``cells``,
    reached by the steps ``prefix``); ``target`` a requested γ (stop once it is
    certified).  Returns the best verified certificate on the path.  Under a covering
    (``cover``) the cells are cells of the plant's own θ, each with its own box of ξ
    (:mod:`lpvtool.analysis.refine_cover`).  A model with its own cells refines inside
    them (``model_cells``, :mod:`lpvtool.analysis.refine_cells`).
    """
    t0 = time.process_time()
    forms: ClosedLoopForms | CellForms = (
        model_cells
        if model_cells is not None
        else closed_loop_forms(model, K, matrices=matrices, arithmetic="interval")
    )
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
        if time.process_time() - t0 >= cpu_seconds:
            return done("cpu")
        trials: list[tuple[float, str, list[Cell], _Assembled, LmiResult]] = []
        binding = _binding_cells(best, asm.owner)
        candidates = [c for i in binding for c in _candidates(cells, i)]
        for action, new_cells in [*candidates, (None, []), *_joint(cells, binding)]:
            if action is None:  # the joint bisections only when no single one helps
                if trials:
                    break
                continue
            added = sum(c.n_lmis(forms.degree) for c in new_cells) - len(asm.terms)
            if len(asm.terms) + added > max_lmis:
                continue
            if time.process_time() - t0 >= cpu_seconds:
                break
            trial_asm = assemble(new_cells)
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
