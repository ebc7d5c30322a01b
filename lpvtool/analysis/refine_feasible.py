"""Refinement of the feasibility tests (11) and (22), and their floor: a common Q on the grid.

**The tests.**  Quadratic stability of the closed loop (Lemma 3.1, eq. (11)) and the LQ
criterion (Theorem 3.2, eq. (22)) are feasibility problems in one common Q; under the
Bernstein relaxation (B1) of :mod:`lpvtool.lmi.relaxations.bernstein` their coefficient
LMIs are sufficient, not necessary.  When today's conditions (degree 2 per parameter) are
infeasible, they are refined by the same two exact means as γ_min
(:mod:`lpvtool.analysis.refine`): degree elevation of one cell along one parameter, and
bisection of one cell by de Casteljau, one Q shared by all cells.  Both replace a cell's
coefficients by convex combinations of them, so a Q of the old LMIs satisfies the new:
feasibility is never lost along the path, and it stops at the first certified step.

(22) is feasible exactly when (11) is, under the same relaxation: the constant Π is
carried once by every coefficient LMI (the data are divided by the denominator's
coefficient), so scaling Q up absorbs it.  Its common-Q form bounds no number of its own
(the cost bound β is the P-form's, the rate-bounded row's): its "bracket" is the same
feasibility question as (11), and both share this module.

**Where to refine.**  An infeasible margin problem returns t* ≈ 0 and no usable Q, so the
optimum cannot say where the relaxation binds.  The grid can: its common Q (below), where
one exists, is a Q that the true closed loop admits at every grid point; a cell whose
coefficient LMIs fail at that Q is where the relaxation, not the closed loop, is loose.
Each step refines the cell with the largest scaled λ_max of F(Q_grid) (or, without a
grid Q, the widest cell), by the candidate that lowers that cell's worst λ_max most per
added LMI, bisection weighted as in :data:`lpvtool.analysis.refine.BISECTION_WEIGHT`.

**Floor.**  Eq. (11) with one Q at the validation grid's points only, its margin
maximised.  Where a Q exists there, refinement may find one on the box (and a budget may
stop it first).  Where the solver proves that none exists (its dual certificate, checked
on the grid's float64 data), no common-Q certificate exists on the box: this refutes the
common-Q class of certificates, and only a necessary condition of it; it does not refute
the stability of the closed loop (a parameter-dependent P under rate bounds may prove
it), and the test's status stays what its own LMIs say.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import fields

import numpy as np

from lpvtool.analysis.grid import GridData
from lpvtool.analysis.refine_cover import CoverMap
from lpvtool.analysis.refine_path import (
    BISECTION_WEIGHT,
    GRID_Q_NOTE,
    NO_GRID_Q_NOTE,
    GridCommonQ,
    Refinement,
    RefineStep,
    StopReason,
    _assemble,
    _CellCache,
)
from lpvtool.lmi.conic.solve import LmiResult, SolverOptions, solve_lmi
from lpvtool.lmi.families import LQ, LYAPUNOV, NUMPY, Family, LoopData
from lpvtool.lmi.relaxations.bernstein import closed_loop_forms
from lpvtool.lmi.relaxations.subdivide import Cell, whole_box
from lpvtool.plant.model import LPVModel

__all__ = [
    "GRID_Q_NOTE",
    "NO_GRID_Q_NOTE",
    "GridCommonQ",
    "grid_common_q",
    "refine_feasible",
]


#: The last grids' answers: a check asks once per test of (11), (22) and (23) for the same
#: grid and options (three identical SDPs on the buck); each entry keeps its grid alive, so
#: an ``id`` names one grid while it is here.
_GRID_Q: list[tuple[GridData, SolverOptions, GridCommonQ]] = []
_GRID_Q_KEPT = 2


def grid_common_q(g: GridData, options: SolverOptions) -> GridCommonQ:
    """(11) with one Q at the grid's points only, the margin maximised (see the module).

    The same grid object with the same options (equal, and the same objects where
    SolverOptions' equality looks away: scalings, the direct path) is answered once: the
    solve is deterministic.
    """
    for grid, opts, found in _GRID_Q:
        if grid is g and _same(opts, options):
            return found
    found = _grid_common_q(g, options)
    _GRID_Q.append((g, options, found))
    del _GRID_Q[:-_GRID_Q_KEPT]
    return found


def _same(a: SolverOptions, b: SolverOptions) -> bool:
    return a is b or (
        a == b and all(getattr(a, f.name) is getattr(b, f.name) for f in fields(a) if not f.compare)
    )


def _grid_common_q(g: GridData, options: SolverOptions) -> GridCommonQ:
    pairs = {(k, k): LoopData(g.A[k], g.Bw[k], g.C[k], g.Dw[k]) for k in range(len(g.theta))}
    terms = tuple(((k, k),) for k in range(len(g.theta)))
    res = solve_lmi(LYAPUNOV, terms, pairs, options=options, enclosure=None)
    if res.status == "certified":
        return GridCommonQ(True, res.Q, res.message)
    if res.status == "infeasible":
        return GridCommonQ(False, None, res.message)
    return GridCommonQ(None, None, res.message)


def _worst_at(family: Family, Q: np.ndarray, data: Sequence[LoopData]) -> float:
    """Largest λ_max of the Lyapunov part of a cell's coefficient LMIs at Q, scaled by ‖Q‖."""
    scale = float(np.linalg.norm(Q, 2))
    worst = -np.inf
    for d in data:
        F = LYAPUNOV.lmi(NUMPY, Q, d)
        F = (F + F.T) / 2
        worst = max(worst, float(np.linalg.eigvalsh(F)[-1]) / scale)
    return worst


def refine_feasible(
    model: LPVModel,
    K: np.ndarray,
    family: Family,
    matrices: Sequence[str],
    elevation: Sequence[int],
    start: LmiResult,
    *,
    options: SolverOptions,
    Pi: np.ndarray,
    grid_q: GridCommonQ | None,
    max_lmis: int,
    cpu_seconds: float,
    cover: CoverMap | None = None,
) -> Refinement:
    """Refine the Bernstein conditions of (11) or (22) from today's (``start``).

    The result is the last step's: the solver's claim verified on the interval
    enclosures of all its coefficient LMIs (:func:`lpvtool.lmi.conic.solve.solve_lmi`);
    the caller solves the final cells' LMIs again and checks them on the true grid.
    Under a covering (``cover``) the cells are cells of the plant's own θ, each with
    its own box of ξ (:mod:`lpvtool.analysis.refine_cover`).
    """
    if family not in (LYAPUNOV, LQ):
        raise ValueError(f"refine_feasible: {family} is not a feasibility test of one Q")
    t0 = time.process_time()
    forms = closed_loop_forms(model, K, matrices=matrices, arithmetic="interval")
    q = len(model.symbols)
    cells: list[Cell] = [cover.whole(elevation) if cover else whole_box(q, elevation)]
    cache: _CellCache = {}

    def xi(cell: Cell) -> Cell:
        return cover.xi_cell(cell) if cover is not None else cell

    asm = _assemble(forms, [xi(c) for c in cells], cache)
    best = start
    path = [_step("start", cells, len(asm.terms), start)]
    Qg = grid_q.Q if grid_q is not None and grid_q.exists else None

    def worst(cell: Cell) -> float:
        _assemble(forms, [xi(cell)], cache)
        return _worst_at(family, Qg, cache[xi(cell)][1]) if Qg is not None else 0.0

    box = cover if cover is not None else model.polytope

    def done(stopped: StopReason) -> Refinement:
        return Refinement(
            best,
            asm.terms,
            asm.data,
            asm.enclosure,
            tuple(path),
            stopped,
            None,
            time.process_time() - t0,
            tuple(float(x) for x in box.lower),
            tuple(float(x) for x in box.upper),
            family=family,
            grid_q=grid_q,
            base_degree=tuple(forms.degree),
            covering=cover is not None,
        )

    while True:
        if best.status == "certified":
            return done("certified")
        if grid_q is not None and grid_q.exists is False:
            return done("no_common_q")
        if time.process_time() - t0 >= cpu_seconds:
            return done("cpu")
        n_now = len(asm.terms)
        if Qg is not None:
            i = max(range(len(cells)), key=lambda j: worst(cells[j]))
        else:  # the widest cell: uniform refinement
            i = max(range(len(cells)), key=lambda j: _width(cells[j]))
        cell, old = cells[i], worst(cells[i])
        trials = []
        for axis in range(len(cell.bounds)):  # θ's axes (under a covering, not ξ's)
            lo, hi = cell.bisected(axis)
            trials.append((f"bisect cell {i} along axis {axis}", [lo, hi], True))
        for axis in range(q):  # the Bernstein degrees' axes (ξ's)
            trials.append((f"elevate cell {i} along axis {axis}", [cell.elevated(axis, 1)], False))
        scored = []
        for action, new, bisection in trials:
            added = sum(c.n_lmis(forms.degree) for c in new) - cell.n_lmis(forms.degree)
            if n_now + added > max_lmis:
                continue
            gain = old - max(worst(c) for c in new) if Qg is not None else float(bisection)
            gain *= BISECTION_WEIGHT if bisection else 1.0
            scored.append((gain / max(added, 1), action, new))
        if not scored:
            return done("max_lmis")
        _, action, new = max(scored, key=lambda t: t[0])
        cells = [*cells[:i], *new, *cells[i + 1 :]]
        asm = _assemble(forms, [xi(c) for c in cells], cache)
        best = solve_lmi(
            family,
            asm.terms,
            asm.data,
            Pi=Pi if family.uses_Pi else None,
            options=options,
            enclosure=asm.enclosure,
        )
        path.append(_step(action, cells, len(asm.terms), best))


def _step(action: str, cells: Sequence[Cell], n: int, res: LmiResult) -> RefineStep:
    return RefineStep(action, tuple(cells), n, None, status=res.status, margin=res.margin)


def _width(cell: Cell) -> float:
    return float(max(b - a for a, b in cell.bounds))
