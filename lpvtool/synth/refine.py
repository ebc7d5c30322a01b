"""Synthesis under the refined Bernstein conditions: cells, elevation, one Q (issue 19 item 5).

With Y_j = K_j Q, every synthesis block F of :mod:`lpvtool.synth.lmis` at the pair (i, j) is
F_ij = F(A_i Q − B_i Y_j, C_i Q − D_i Y_j; B_w,i, D_w,i), affine in (Q, Y_j).  For the
interpolated controller K(θ) = Σ α_j(θ) K_j on a multi-affine plant, A(θ)Q − B(θ)K(θ)Q =
Σ_ij α_i α_j (A_i Q − B_i Y_j) (Σ α = 1), and F is affine in its data with Σ_ij α_i α_j = 1, so

    F(θ) = Σ_ij α_i(θ) α_j(θ) F_ij,                                              (R1)

a polynomial of degree 2 in each θ_k whose coefficients are linear in (Q, Y): the product
of two multi-affine functions (B(θ) and Y(θ) = K(θ)Q) has exact degree-2 Bernstein
coefficients, (B2) of :mod:`lpvtool.lmi.relaxations.bernstein`.  On a cell of the box
(normalised bounds [a_k, b_k], elevation e_k), the Bernstein coefficient of F at c is

    F_c = Σ_ij w_c,ij F_ij,   w_c,ij = Π_k β_k[(i_k, j_k)]_c_k,                    (R2)

with β_k[(a, b)] the degree-(2 + e_k) Bernstein coefficients of b_a(λ_k) b_b(λ_k)
(b_0 = 1 − λ, b_1 = λ) restricted to [a_k, b_k] by de Casteljau ((S1), (S2) of
:mod:`lpvtool.lmi.relaxations.subdivide`) and elevated by (B3): exact rationals, ≥ 0
(restriction and elevation are convex combinations of the nonnegative coefficients of a
nonnegative product) and summing to 1 over (i, j) (the coefficients of Σ α_i α_j = 1).
So F_c ≺ 0 at every c of every cell proves F(θ) ≺ 0 on the box (B1), with one Q and one
set of vertex gains K_j for all cells: the controller is the box's K(θ), restricted
exactly to each cell.  On the whole box at elevation 0, (R2) is the mean of F_ij over
the pairs with i + j = c: today's grouping (:func:`~lpvtool.synth.run.as_terms`).

**Rational plants** with one common denominator d of one sign (Remark 2.1.1): the
numerators N = d·M are multi-affine with vertex values d_i M_i, so d(θ)(A(θ)Q − B(θ)Y(θ))
= Σ_ij α_i α_j d_i (A_i Q − B_i Y_j), and as F is affine with Σ α_i α_j d_i = d,
d(θ) F(θ) = Σ_ij α_i α_j d_i F_ij.  Its coefficient at c is Σ_ij w_c,ij d_i F_ij, and
d's is d_c = Σ_ij w_c,ij d_i, of d's sign (a convex combination of the d_i), so

    F(θ) ≺ 0 on the cell  ⟸  Σ_ij (w_c,ij d_i / d_c) F_ij ≺ 0 for every c,           (R3)

again convex weights, exact when the d_i are rational; today's all-pairs conditions
(every F_ij ≺ 0) imply them.

**Refinement.** Bisecting a cell or elevating it replaces its coefficients by convex
combinations of them, so the last solution (Q, Y) satisfies the refined LMIs, and with the
gain bound's tangent taken at that Q (exact at Q = M, :mod:`lpvtool.synth.assemble`) it is
feasible for the refined SDP: γ never increases along the path.  Each step evaluates every
coefficient LMI at the current solution, takes the cells with the largest λ_max (closest
to 0, where the conditions bind), solves each candidate (bisect or elevate, along each
axis) and keeps the one that lowers γ most per added LMI (bisection weighted ×2 as in
:data:`lpvtool.analysis.refine_path.BISECTION_WEIGHT`), then runs the convex–concave rounds
on it.  It stops when no candidate lowers γ by 0.1 %, or at the LMI or CPU budget.  There is
no floor here: with a gain bound the synthesis is not convex (a grid optimum of the rounds
is no lower bound), so only the budget and the stall stop it.

Nothing is certified here: the synthesis verifies its coefficient LMIs for the returned
gains on interval enclosures (:func:`coefficient_enclosures`, every weight an enclosed
rational), and ``check`` re-proves the gains under its own conditions.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from fractions import Fraction

import numpy as np

from lpvtool.lmi.families import NUMPY, LoopData
from lpvtool.lmi.relaxations.bernstein import from_vertex_values
from lpvtool.lmi.relaxations.conditions import Term
from lpvtool.lmi.relaxations.subdivide import Cell, restrict, whole_box
from lpvtool.numerics.intervals import IV
from lpvtool.plant.model import LPVModel, common_coordinates
from lpvtool.synth.assemble import GainBound, Scaled, Sdp, SdpResult
from lpvtool.synth.lmis import bounded_real_block

__all__ = [
    "SYNTH_MAX_LMIS",
    "SynthRefinement",
    "SynthStep",
    "cells_terms",
    "coefficient_enclosures",
    "refine_min_gamma",
    "vertex_denominators",
]

#: Most coefficient LMIs the refined synthesis may use (each holds up to 2^{2q} pair blocks).
SYNTH_MAX_LMIS = 120
#: CPU seconds (time.process_time) the refinement may spend.
SYNTH_CPU_SECONDS = 10.0
#: A candidate counts only if it lowers γ by more than this fraction (else: stalled).
MIN_GAIN = 1e-3
#: Candidates of this many binding cells are tried per step.
BINDING_CELLS = 2
#: Bisection's score weight against elevation's (as the analysis' refinement).
BISECTION_WEIGHT = 2.0
#: Convex–concave rounds after each step, at most.
ROUNDS_PER_STEP = 12

WeightedTerms = tuple[tuple[Term, ...], tuple[tuple[Fraction, ...], ...]]


@functools.cache
def _axis_weights(a: int, b: int, lo: Fraction, hi: Fraction, k: int) -> tuple[Fraction, ...]:
    """Degree-(2 + k) Bernstein coefficients of b_a(λ) b_b(λ) on [lo, hi] (R2), exact."""

    def basis(bit: int) -> np.ndarray:
        return np.array([[[Fraction(1 - bit)]], [[Fraction(bit)]]], dtype=object)

    form = from_vertex_values(basis(a), arithmetic="exact") @ from_vertex_values(
        basis(b), arithmetic="exact"
    )
    form = restrict(form, ((lo, hi),)).elevate(k)
    return tuple(Fraction(x) for x in form.coefficients.ravel())


def cell_terms(
    cell: Cell, n_vertices: int, denominator: Sequence[Fraction] | None = None
) -> WeightedTerms:
    """The cell's coefficient LMIs as weighted sums of pair terms, by (R2) or (R3).

    ``denominator``: the common denominator's vertex values d_i (rational plant, (R3)).
    """
    q = len(cell.bounds)
    bits = [tuple((i >> k) & 1 for k in range(q)) for i in range(n_vertices)]
    pairs = [(i, j) for i in range(n_vertices) for j in range(n_vertices)]
    per_axis = [
        {(a, b): _axis_weights(a, b, lo, hi, e) for a in (0, 1) for b in (0, 1)}
        for (lo, hi), e in zip(cell.bounds, cell.elevation, strict=True)
    ]
    terms, weights = [], []
    for c in np.ndindex(*[3 + e for e in cell.elevation]):
        term, ws = [], []
        for i, j in pairs:
            w = Fraction(1)
            for k in range(q):
                w *= per_axis[k][(bits[i][k], bits[j][k])][c[k]]
            if w:
                term.append((i, j))
                ws.append(w if denominator is None else w * denominator[i])
        if denominator is not None:  # (R3): divided by d_c = Σ w d_i, of d's one sign
            d_c = sum(ws)
            ws = [w / d_c for w in ws]
        terms.append(tuple(term))
        weights.append(tuple(ws))
    return tuple(terms), tuple(weights)


def cells_terms(
    cells: Sequence[Cell], n_vertices: int, denominator: Sequence[Fraction] | None = None
) -> tuple[WeightedTerms, tuple[int, ...]]:
    """Every cell's coefficient LMIs, one after the other, and the cell of each."""
    terms: list[Term] = []
    weights: list[tuple[Fraction, ...]] = []
    owner: list[int] = []
    for k, cell in enumerate(cells):
        t, w = cell_terms(cell, n_vertices, denominator)
        terms.extend(t)
        weights.extend(w)
        owner.extend([k] * len(t))
    return (tuple(terms), tuple(weights)), tuple(owner)


def coefficient_enclosures(
    terms: Sequence[Term],
    weights: Sequence[Sequence[Fraction]],
    enc: Mapping[tuple[int, int], LoopData],
) -> tuple[tuple[Term, ...], dict[tuple[int, int], LoopData]]:
    """Interval data of each coefficient, Σ w_c,ij X_ij with every w an enclosed rational.

    F is affine in the data and Σ_ij w_c,ij = 1, so F(Q; Σ w X_ij) = Σ w F(Q; X_ij): the
    verification of F at these data is that of the weighted coefficient LMI (R2).
    """
    out: dict[tuple[int, int], LoopData] = {}
    for k, (term, ws) in enumerate(zip(terms, weights, strict=True)):
        acc: list[object] | None = None
        for pair, w in zip(term, ws, strict=True):
            s = IV.mpf(w.numerator) / IV.mpf(w.denominator)
            parts = [np.asarray(getattr(enc[pair], f)) * s for f in LoopData.FIELDS]
            acc = parts if acc is None else [x + y for x, y in zip(acc, parts, strict=True)]
        assert acc is not None
        out[(k, k)] = LoopData(*acc)  # type: ignore[arg-type]
    return tuple(((k, k),) for k in range(len(terms))), out


@dataclass(frozen=True)
class SynthStep:
    """One step of the synthesis' refinement path: cells after it, LMIs, γ (or κ)."""

    action: str
    cells: tuple[Cell, ...]
    n_lmis: int
    value: float

    def as_dict(self) -> dict[str, object]:
        """JSON-ready (cells in normalised coordinates λ ∈ [0, 1]^q)."""
        return {
            "action": self.action,
            "cells": [
                {"box": [[float(a), float(b)] for a, b in c.bounds], "elevation": list(c.elevation)}
                for c in self.cells
            ],
            "lmis": self.n_lmis,
            "value": self.value,
        }


@dataclass(frozen=True)
class SynthRefinement:
    """The refined synthesis: its SDP, solution, rounds and path, and why it stopped."""

    sdp: Sdp
    res: SdpResult
    rounds: int
    path: tuple[SynthStep, ...]
    stopped: str
    #: What the path's values are: "γ" (min γ) or "κ" (min max ‖K_i‖₂ at a γ).
    quantity: str = "γ"

    @property
    def improved(self) -> bool:
        """Whether a step lowered the objective (else today's solution stands)."""
        return len(self.path) > 1

    def text(self) -> str:
        """One line for the report: the path's γ (κ) and LMIs, and the stop."""
        if not self.improved:
            return (
                f"Bernstein cells refined: today's {self.path[0].n_lmis} LMIs kept ({self.stopped})"
            )
        steps = " → ".join(f"{s.value:.5g} ({s.n_lmis})" for s in self.path)
        last = self.path[-1]
        return (
            f"Bernstein cells refined: {self.quantity} (LMIs) {steps}; {len(last.cells)} "
            "cells, degrees "
            f"{', '.join('·'.join(str(2 + e) for e in c.elevation) for c in last.cells[:4])}"
            f"{' …' if len(last.cells) > 4 else ''}; stopped: {self.stopped}"
        )

    def as_dict(self) -> dict[str, object]:
        """JSON-ready: the path and the stop."""
        return {
            "text": self.text(),
            "improved": self.improved,
            "quantity": self.quantity,
            "stopped": self.stopped,
            "path": [s.as_dict() for s in self.path],
        }


def _binding(sd: Scaled, sdp: Sdp, res: SdpResult, owner: Sequence[int]) -> list[int]:
    """The cells whose coefficient LMIs have the largest λ_max at the solution (scaled)."""
    top: dict[int, float] = {}
    g = res.value if sdp.gamma is None else sdp.gamma  # min_gamma: the optimum's γ (or γ²)
    w, z = (g, g) if sdp.brl_form == "symmetric" else (g if sdp.gamma is None else g**2, 1.0)
    for k, (term, ws) in enumerate(zip(sdp.brl_terms, sdp.brl_weights, strict=True)):
        F: np.ndarray | None = None
        for (i, j), wt in zip(term, ws, strict=True):
            Z = sd.A[i] @ res.Q - sd.B[i] @ res.Y[j]
            W = sd.C[i] @ res.Q - sd.D[i] @ res.Y[j]
            d = LoopData(sd.A[i], sd.Bw[i], sd.C[i], sd.Dw[i])
            blk = float(wt) * bounded_real_block(NUMPY, Z, W, res.Q, d, w=w, z=z)
            F = blk if F is None else F + blk
        assert F is not None
        lam = float(np.linalg.eigvalsh(0.5 * (F + F.T))[-1])
        top[owner[k]] = max(top.get(owner[k], -math.inf), lam)
    return sorted(top, key=lambda c: -top[c])[:BINDING_CELLS]


def _candidates(cells: Sequence[Cell], i: int) -> list[tuple[str, list[Cell]]]:
    out = []
    cell = cells[i]
    for axis in range(len(cell.bounds)):
        lo, hi = cell.bisected(axis)
        out.append((f"bisect cell {i} along axis {axis}", [*cells[:i], lo, hi, *cells[i + 1 :]]))
    for axis in range(len(cell.elevation)):
        up = cell.elevated(axis, 1)
        out.append((f"elevate cell {i} along axis {axis}", [*cells[:i], up, *cells[i + 1 :]]))
    return out


def _with_cells(
    sdp: Sdp, cells: Sequence[Cell], n_vertices: int, den: Sequence[Fraction] | None
) -> tuple[Sdp, tuple[int, ...]]:
    (terms, weights), owner = cells_terms(cells, n_vertices, den)
    return replace(sdp, brl_terms=terms, brl_weights=weights), owner


def _tangent(sdp: Sdp, res: SdpResult) -> Sdp:
    """The same SDP with the gain bound's tangent at the solution's Q (exact there)."""
    if sdp.gain.form == "none":
        return sdp
    return replace(sdp, gain=GainBound("tangent", sdp.gain.kappa, M=res.Q, ref=sdp.gain.ref))


def refine_min_gamma(
    sd: Scaled,
    sdp: Sdp,
    res: SdpResult,
    *,
    solve: Callable[[Sdp], SdpResult | None],
    rtol: float,
    max_lmis: int = SYNTH_MAX_LMIS,
    cpu_seconds: float = SYNTH_CPU_SECONDS,
    shown: Callable[[float], float] = float,
    quantity: str = "γ",
    denominator: Sequence[Fraction] | None = None,
    target: float | None = None,
) -> SynthRefinement:
    """Refine the Bernstein conditions of min γ from today's solution (``sdp``, ``res``).

    ``sdp`` is the last SDP of today's rounds (grouped pair terms on the whole box),
    ``res`` its solution; ``solve`` returns a usable solution (gain bound checked on the
    gains) or None.  The start is the whole box at elevation 0, i.e. today's LMIs with
    weights (its γ is today's); a step is kept only when its verified-by-solver γ is
    lower, so the result is never worse than ``res`` (:attr:`SynthRefinement.improved`
    says whether any step was).  The same
    loop minimises κ² = s at a fixed γ (``sdp.mode == "min_gain"``, s in units of the
    tangent's ``ref``); ``shown`` turns a value into the reported ``quantity``.  A rational
    plant (``denominator``: d at the vertices, (R3)) starts from today's all-pairs LMIs,
    which imply the box's Bernstein coefficients: those are the first step tried.
    ``target``: a requested γ (issue 19 item 6); the refinement stops as soon as the
    solver's γ is at most it (a step's convex–concave rounds included), stopped "reached".
    """
    t0 = time.process_time()
    N = len(sd.A)
    q = N.bit_length() - 1
    cells = [whole_box(q)]
    cur_sdp, owner = _with_cells(sdp, cells, N, denominator)
    cur, rounds = res, 0
    start = SynthStep("start (today's pairs)", tuple(cells), len(sdp.brl_terms), shown(res.value))
    path = [start]
    if denominator is not None:  # the box's coefficients first: fewer LMIs than all pairs
        got = solve(_tangent(cur_sdp, cur))
        if got is not None and got.value < cur.value * (1 - MIN_GAIN):
            cur_sdp, cur = _tangent(cur_sdp, cur), got
            n = len(cur_sdp.brl_terms)
            path.append(
                SynthStep("Bernstein coefficients of the box", (cells[0],), n, shown(cur.value))
            )

    def finish(stopped: str) -> SynthRefinement:
        return SynthRefinement(cur_sdp, cur, rounds, tuple(path), stopped, quantity)

    def reached() -> bool:
        return target is not None and cur.value <= target

    while True:
        if reached():
            return finish(f"{quantity} = {target:g} reached")
        if time.process_time() - t0 >= cpu_seconds:
            return finish("the CPU-time budget ended")
        trials = []
        over = True
        for i in _binding(sd, cur_sdp, cur, owner):
            for action, new_cells in _candidates(cells, i):
                trial, trial_owner = _with_cells(_tangent(cur_sdp, cur), new_cells, N, denominator)
                added = len(trial.brl_terms) - len(cur_sdp.brl_terms)
                if len(trial.brl_terms) > max_lmis:
                    continue
                over = False
                if time.process_time() - t0 >= cpu_seconds:
                    break
                got = solve(trial)
                if got is None or not got.value < cur.value * (1 - MIN_GAIN):
                    continue
                gain = math.log(cur.value / got.value) / max(added, 1)
                score = gain * (BISECTION_WEIGHT if action.startswith("bisect") else 1.0)
                trials.append((score, action, new_cells, trial, trial_owner, got))
        if not trials:
            stall = f"no bisection or elevation lowered {quantity} by 0.1 %"
            return finish("the LMI budget ended" if over else stall)
        _, action, cells, cur_sdp, owner, cur = max(trials, key=lambda t: t[0])
        for _ in range(ROUNDS_PER_STEP if cur_sdp.gain.form == "tangent" else 0):
            if reached():
                break
            nxt_sdp = _tangent(cur_sdp, cur)
            nxt = solve(nxt_sdp)
            if nxt is None or not nxt.value < cur.value:
                break
            improved = cur.value - nxt.value
            cur_sdp, cur, rounds = nxt_sdp, nxt, rounds + 1
            if improved <= rtol * cur.value:
                break
        path.append(SynthStep(action, tuple(cells), len(cur_sdp.brl_terms), shown(cur.value)))


def vertex_denominators(model: LPVModel, matrices: Sequence[str]) -> tuple[Fraction, ...]:
    """The common denominator's exact values d_i at the vertices, for (R3); () if none.

    Empty when the matrices have no common denominator of one sign, or when its vertex
    values are not exact rationals (the weights of (R3) must be exact).
    """
    coords = common_coordinates(model, matrices)
    d = coords.dependence.denominator
    if coords.kind != "beta" or not hasattr(d, "value_at"):
        return ()
    try:
        return tuple(Fraction(d.value_at(v)) for v in model.polytope.vertices)
    except (ValueError, TypeError):
        return ()
