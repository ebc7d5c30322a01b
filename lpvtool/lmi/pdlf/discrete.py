"""A parameter-dependent Lyapunov function for a discrete plant under per-step rate bounds.

For x[k+1] = A_cl(θ[k]) x[k], A_cl(θ) = A(θ) − B K(θ), K(θ) = Σ α_i(θ) K_i (eq. 9), with
θ[k] in the box and θ[k+1] − θ[k] in the per-step rate box R = Π_k [ρ_k⁻, ρ_k⁺], the
function V(x, θ) = xᵀ P(θ) x, P(θ) = Σ_b α_b(θ) P_b multi-affine, decreases along every
admissible sequence when, for every θ in the box and every θ⁺ = θ + δ in the box, δ ∈ R,

    M(θ, θ⁺) = [[P(θ), A_cl(θ)ᵀ Gᵀ], [G A_cl(θ), G + Gᵀ − P(θ⁺)]] ≻ 0          (D-PDLF)

with a slack matrix G (de Oliveira, Bernussou and Geromel, "A new discrete-time robust
stability condition", Systems & Control Letters 37 (1999); Daafouz and Bernussou,
Systems & Control Letters 43 (2001), for time-varying parameters).

**Why it proves stability.**  The (1,1) block gives P(θ) ≻ 0 on the box, so P(θ⁺) ≻ 0
too.  (G − P⁺)ᵀ (P⁺)⁻¹ (G − P⁺) ⪰ 0 gives Gᵀ (P⁺)⁻¹ G ⪰ G + Gᵀ − P⁺ ≻ 0, so G is
invertible and M ≻ 0 implies [[P, A_clᵀGᵀ], [G A_cl, Gᵀ(P⁺)⁻¹G]] ≻ 0; the congruence
diag(I, G⁻¹) and a Schur complement give A_clᵀ P(θ⁺) A_cl − P(θ) ≺ 0, i.e.
V(x[k+1], θ[k+1]) < V(x[k], θ[k]).  The box is compact, so the inequalities are uniform
and V decays geometrically (a strict LMI on a compact set has a margin).

G may be any function of (θ, θ⁺): the argument is pointwise.  Here P(θ) is continuous and
multi-affine on each cell of a grid (``cells`` per axis, nodal values P_v, all proven ≻ 0),
and G is one matrix per pair (cell of θ, cell of θ⁺).

**From infinitely many LMIs to finitely many (the vertex argument).**  M is the sum of a
function of θ alone and one of θ⁺ alone, −P(θ⁺) in the (2,2) block.  When A_cl(θ) is
multi-affine in θ (A multi-affine, B free of θ: then A_cl = Σ α_i (A_i − B K_i)), each of
the two is multi-affine on a pair of cells, so M is *jointly affine* in each pair
(θ_k, θ⁺_k) with the other pairs fixed: no product θ_k θ⁺_k appears (that is what a slack
G constant on the pair of cells buys; the
direct Schur form [[P(θ), A_clᵀ P(θ⁺)], [P(θ⁺) A_cl, P(θ⁺)]] has such products, and a
bilinear function on a hexagon is not decided at its corners).  For θ_k in cell a and θ⁺_k
in cell b the admissible (θ_k, θ⁺_k) form the polygon
S_k = {t ∈ a, t⁺ ∈ b, ρ_k⁻ ≤ t⁺ − t ≤ ρ_k⁺} (at most six corners), and the admissible
(θ, θ⁺) of a pair of cells the product of the S_k.  M ≻ 0 at every combination of corners
then gives M ≻ 0 on the product: for each axis in turn, with the others fixed, M is affine
on S_k and the positive-definite cone is convex.  The corners are exact rationals (the
intersections of two of the six boundary lines, :func:`rate_polygon`), so nothing is lost
to rounding.

**Verification.**  At every combination the matrix M is enclosed on the original data:
A(θ), B(θ) by :func:`lpvtool.numerics.intervals.enclose_matrix_at`, α(θ) and the
interpolated K(θ), P(θ), P(θ⁺) exactly in rationals then rounded to midpoint–radius, and
M ≻ 0 proven by the shifted Cholesky test
(:func:`lpvtool.numerics.interval64.certify_positive_definite`).  A plant with θ-dependent
B (A_cl of degree two in θ), a rational plant or a model with a remainder is refused
(not applicable): the vertex argument above needs A_cl multi-affine.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
import picos

from lpvtool.lmi.conic.solve import SolverClaim, SolverOptions
from lpvtool.lmi.pdlf.types import RateBox
from lpvtool.plant.model import LPVModel

__all__ = ["DiscretePdlf", "discrete_pdlf", "rate_polygon", "verify_discrete_pdlf"]

THEOREM = (
    "discrete PDLF (D-PDLF): [[P(θ), A_clᵀGᵀ], [G A_cl, G + Gᵀ − P(θ+δ)]] ≻ 0 with P(θ) "
    "multi-affine and one slack G (de Oliveira–Bernussou–Geromel 1999; Daafouz–Bernussou "
    "2001), at the corners of the per-step rate polygons (docs/theory.md)"
)


@dataclass(frozen=True)
class DiscretePdlf:
    """The result of (D-PDLF): ``certified`` only when every corner LMI is proven on intervals.

    ``status`` is ``certified``, ``inconclusive`` (the LMIs infeasible or not verified:
    nothing is refuted) or ``not_applicable`` (the vertex argument does not hold here).
    """

    status: str
    message: str
    rates: RateBox
    theorem: str = THEOREM
    P: np.ndarray | None = None  # (nodes, n, n), the nodal values P_v of P(θ)
    n_lmis: int = 0
    claim: SolverClaim | None = None
    worst_shift: float | None = None
    #: the cells on which P(θ) is multi-affine, as (lower, upper) corners
    cells: tuple[tuple[tuple[float, ...], tuple[float, ...]], ...] = ()

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "status": self.status,
            "message": self.message,
            "theorem": self.theorem,
            "rates": self.rates.as_dict(),
            "rates_text": self.rates.describe(),
            "n_lmis": self.n_lmis,
            "claim": self.claim.as_dict() if self.claim is not None else None,
        }


def _up(x: float) -> float:
    return math.nextafter(x, math.inf)


Point = tuple[Fraction, ...]


def rate_polygon(
    t_range: tuple[Fraction, Fraction],
    s_range: tuple[Fraction, Fraction],
    rate: tuple[Fraction, Fraction],
) -> tuple[tuple[Fraction, Fraction], ...]:
    """Corners (t, t⁺) of {t ∈ t_range, t⁺ ∈ s_range, r⁻ ≤ t⁺ − t ≤ r⁺}, exactly.

    Each corner is the intersection of two of the six boundary lines that satisfies all
    six constraints, in rational arithmetic, so none is lost or moved; () when empty.
    """
    (t0, t1), (s0, s1), (r_lo, r_hi) = t_range, s_range, rate
    lines = [(1, 0, t0), (1, 0, t1), (0, 1, s0), (0, 1, s1), (-1, 1, r_lo), (-1, 1, r_hi)]
    pts: dict[tuple[Fraction, Fraction], None] = {}
    for (a1, b1, c1), (a2, b2, c2) in itertools.combinations(lines, 2):
        det = a1 * b2 - a2 * b1
        if det == 0:
            continue
        t = Fraction(c1 * b2 - c2 * b1) / det
        u = Fraction(a1 * c2 - a2 * c1) / det
        if t0 <= t <= t1 and s0 <= u <= s1 and r_lo <= u - t <= r_hi:
            pts[(t, u)] = None
    return tuple(pts)


def _multilinear(point: Point, lower: Point, upper: Point) -> list[Fraction]:
    """Weights of the 2^q corners of the cell [lower, upper] at ``point`` (eq. 8 order)."""
    q = len(point)
    out = []
    for b in range(2**q):
        w = Fraction(1)
        for k in range(q):
            lo, hi, t = lower[k], upper[k], point[k]
            w *= (t - lo) / (hi - lo) if (b >> k) & 1 else (hi - t) / (hi - lo)
        out.append(w)
    return out


def _combine(weights: list[Fraction], mats: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Σ w_b M_b exactly, as (float midpoint, rigorous radius)."""
    shape = mats.shape[1:]
    mid = np.empty(shape)
    rad = np.empty(shape)
    for idx in np.ndindex(*shape):
        parts = (w * Fraction(float(m[idx])) for w, m in zip(weights, mats, strict=True) if w)
        exact = sum(parts, Fraction(0))
        f = float(exact)
        mid[idx] = f
        err = abs(exact - Fraction(f))
        rad[idx] = _up(float(err)) if err else 0.0
    return mid, rad


def _applicable(model: LPVModel) -> str | None:
    """Why the vertex argument fails for this plant, or None."""
    if model.remainder is not None:
        return "the model carries a discretisation remainder, which (D-PDLF) does not account for"
    dep = model.dependence
    if dep["A"].kind not in ("constant", "affine", "multi_affine"):
        return f"A is {dep['A'].kind}, not multi-affine"
    if dep["B"].kind != "constant":
        return (
            "B depends on θ, so A_cl(θ) = A(θ) − B(θ)K(θ) has degree two in θ and (D-PDLF) is "
            "not decided at the corners of the rate polygons"
        )
    return None


@dataclass(frozen=True)
class _Grid:
    """The cell grid of P(θ): nodes per axis (exact), and the cell pairs with their corners."""

    nodes: tuple[tuple[Fraction, ...], ...]
    #: one entry per product of per-axis cell pairs: (cells of θ, cells of θ⁺, corners)
    pieces: tuple[tuple[tuple[int, ...], tuple[int, ...], tuple[tuple[Point, Point], ...]], ...]

    def node_index(self, cell: tuple[int, ...], corner: int) -> int:
        """Flat index of corner ``corner`` (eq. 8 order) of cell ``cell``."""
        idx, stride = 0, 1
        for k, c in enumerate(cell):
            idx += (c + ((corner >> k) & 1)) * stride
            stride *= len(self.nodes[k])
        return idx

    def boxes(self) -> tuple[tuple[tuple[float, ...], tuple[float, ...]], ...]:
        """Every cell as (lower, upper) floats (the nodes are exact: these are roundings)."""
        ranges = [range(len(x) - 1) for x in self.nodes]
        return tuple(
            (
                tuple(float(self.nodes[k][c]) for k, c in enumerate(cell)),
                tuple(float(self.nodes[k][c + 1]) for k, c in enumerate(cell)),
            )
            for cell in itertools.product(*ranges)
        )

    @property
    def n_nodes(self) -> int:
        """Number of nodal matrices P_v."""
        return math.prod(len(x) for x in self.nodes)

    def weights(self, cell: tuple[int, ...], point: Point) -> dict[int, Fraction]:
        """P(point) = Σ w_v P_v for a point of ``cell``: node index → weight."""
        lo = tuple(self.nodes[k][c] for k, c in enumerate(cell))
        hi = tuple(self.nodes[k][c + 1] for k, c in enumerate(cell))
        out: dict[int, Fraction] = {}
        for corner, w in enumerate(_multilinear(point, lo, hi)):
            if w:
                v = self.node_index(cell, corner)
                out[v] = out.get(v, Fraction(0)) + w
        return out


def _grid(model: LPVModel, rates: RateBox, cells: int) -> _Grid:
    box = model.polytope
    q = len(rates.names)
    nodes, per_axis = [], []
    for k in range(q):
        lo, hi = Fraction(float(box.lower[k])), Fraction(float(box.upper[k]))
        x = tuple(lo + (hi - lo) * Fraction(i, cells) for i in range(cells + 1))
        nodes.append(x)
        b = rates.bounds[k]
        rate = (Fraction(b[0]), Fraction(b[1])) if b is not None else (lo - hi, hi - lo)
        pairs = []
        for a in range(cells):
            for c in range(cells):
                corners = rate_polygon((x[a], x[a + 1]), (x[c], x[c + 1]), rate)
                if corners:
                    pairs.append((a, c, corners))
        per_axis.append(pairs)
    pieces = []
    for combo in itertools.product(*per_axis):
        cell_t = tuple(p[0] for p in combo)
        cell_s = tuple(p[1] for p in combo)
        pts = tuple(
            (tuple(c[0] for c in cs), tuple(c[1] for c in cs))
            for cs in itertools.product(*(p[2] for p in combo))
        )
        pieces.append((cell_t, cell_s, pts))
    return _Grid(tuple(nodes), tuple(pieces))


def discrete_pdlf(
    model: LPVModel,
    K: np.ndarray,
    rates: RateBox,
    *,
    cells: int = 4,
    solver: SolverOptions | None = None,
) -> DiscretePdlf:
    """Solve (D-PDLF) for the scheduled gains K (shape (N, m, n)) and verify it on intervals.

    P(θ) is continuous and multi-affine on each of ``cells`` cells per axis (nodal values
    P_v); the slack G is one matrix per pair of cells (of θ and of θ⁺): the proof above
    holds pair by pair, G may be any function of (θ, θ⁺).
    """
    solver = solver or SolverOptions()
    why = _applicable(model)
    if why is not None:
        return DiscretePdlf("not_applicable", f"(D-PDLF) does not apply: {why}", rates)
    if not rates.per_step:
        return DiscretePdlf("not_applicable", "(D-PDLF) needs per-step rates", rates)
    grid = _grid(model, rates, cells)
    if not grid.pieces:
        return DiscretePdlf("not_applicable", "the per-step rate box admits no step", rates)
    box = model.polytope
    lower = tuple(Fraction(float(v)) for v in box.lower)
    upper = tuple(Fraction(float(v)) for v in box.upper)
    n = len(model.states)
    K = np.asarray(K, dtype=float)
    B = model.at_vertices("B")[0]
    Cv = [a - B @ k for a, k in zip(model.at_vertices("A"), K, strict=True)]
    problem = picos.Problem()
    P = [picos.SymmetricVariable(f"P{v}", n) for v in range(grid.n_nodes)]
    t = picos.RealVariable("t")
    eye = picos.Constant(np.eye(n))

    def interp(w: dict[int, Fraction]) -> Any:
        terms = [float(c) * P[v] for v, c in w.items()]
        total = terms[0]
        for x in terms[1:]:
            total = total + x
        return total

    lmis = 0
    for g, (cell_t, cell_s, pts) in enumerate(grid.pieces):
        G = picos.RealVariable(f"G{g}", (n, n))
        for theta, plus in pts:
            a = [float(w) for w in _multilinear(theta, lower, upper)]
            Acl = sum(w * C for w, C in zip(a, Cv, strict=True))
            GA = G * picos.Constant(Acl)
            Pt, Pp = interp(grid.weights(cell_t, theta)), interp(grid.weights(cell_s, plus))
            M = picos.block([[Pt, GA.T], [GA, G + G.T - Pp]])
            problem.add_constraint(M >> t * picos.Constant(np.eye(2 * n)))
            lmis += 1
    for Pv in P:
        problem.add_constraint(Pv << eye)
        problem.add_constraint(Pv >> t * eye)
    problem.add_constraint(t <= 1)
    problem.set_objective("max", t)
    from lpvtool.lmi.conic.clarabel import picos_solver_options

    start = time.perf_counter()
    try:
        extra = picos_solver_options(solver.solver)
        sol = problem.solve(primals=None, duals=False, verbosity=0, **extra)
    except Exception as exc:  # noqa: BLE001 - a solver crash is no verdict
        return DiscretePdlf("inconclusive", f"the solver failed on (D-PDLF): {exc}", rates)
    claim = SolverClaim(
        solver.solver,
        str(sol.claimedStatus),
        str(sol.problemStatus),
        None,
        float(t.value) if t.value is not None else None,
        time.perf_counter() - start,
    )
    where = f"{lmis} corner pairs (θ, θ⁺), {cells} cell(s) per axis"
    if t.value is None or float(t.value) <= 0:
        return DiscretePdlf(
            "inconclusive",
            f"(D-PDLF) infeasible at {rates.describe()} ({where}; the solver's word on a "
            "sufficient condition: nothing is refuted)",
            rates,
            n_lmis=lmis,
            claim=claim,
            cells=grid.boxes(),
        )
    Pv = np.stack([0.5 * (np.array(p.value) + np.array(p.value).T) for p in P]).reshape(-1, n, n)
    Gs = [
        np.array(problem.get_variable(f"G{g}").value, dtype=float).reshape(n, n)
        for g in range(len(grid.pieces))
    ]
    ok, shift = verify_discrete_pdlf(model, K, Pv, Gs, grid)
    if not ok:
        return DiscretePdlf(
            "inconclusive",
            f"(D-PDLF): the solver's P(θ), G were not proven on interval enclosures ({where})",
            rates,
            P=Pv,
            n_lmis=lmis,
            claim=claim,
            worst_shift=shift,
            cells=grid.boxes(),
        )
    return DiscretePdlf(
        "certified",
        f"V = xᵀP(θ)x decreases along every θ[k] in the box with {rates.describe()}: "
        f"(D-PDLF) proven on interval enclosures at {where}",
        rates,
        P=Pv,
        n_lmis=lmis,
        claim=claim,
        worst_shift=shift,
        cells=grid.boxes(),
    )


def _iv(mid: np.ndarray, rad: np.ndarray) -> Any:
    from lpvtool.numerics.interval64 import Interval

    return Interval(np.asarray(mid, dtype=float), np.asarray(rad, dtype=float))


def _weighted(weights: list[Fraction], mid: np.ndarray, rad: np.ndarray) -> Any:
    """Σ w_b [mid_b ± rad_b] for weights w_b ≥ 0, rigorously (rationals, then rounded up)."""
    m, r0 = _combine(weights, mid)
    r1, r2 = _combine(weights, rad)
    return _iv(m, np.vectorize(_up)(r0 + r1 + r2) if r0.size else r0)


def _nodal(w: dict[int, Fraction], P: np.ndarray) -> Any:
    idx = sorted(w)
    return _weighted([w[v] for v in idx], P[idx], np.zeros_like(P[idx]))


def verify_discrete_pdlf(
    model: LPVModel, K: np.ndarray, P: np.ndarray, G: list[np.ndarray], grid: _Grid
) -> tuple[bool, float]:
    """Prove every P_v ≻ 0 and M(θ, θ⁺) ≻ 0 at every corner pair on interval enclosures.

    A multi-affine A is exactly Σ_b α_b(θ) A(v_b) (eq. 8), so A_cl(θ) = Σ_i α_i(θ) C_i with
    C_i = A_i − B K_i enclosed at the box vertices; α and the nodal weights are exact
    rationals.  Returns (proven, the largest shift the Cholesky proofs survived).
    """
    from lpvtool.lmi.data import as_interval
    from lpvtool.numerics.interval64 import Interval, certify_positive_definite

    box = model.polytope
    lower = tuple(Fraction(float(v)) for v in box.lower)
    upper = tuple(Fraction(float(v)) for v in box.upper)
    A_enc = [as_interval(a) for a in model.enclose_at_vertices("A")]
    Bm = as_interval(model.enclose_at_vertices("B")[0])
    C = [A_enc[i] - Bm.matmul(_iv(K[i], np.zeros_like(K[i]))) for i in range(len(A_enc))]
    C_mid = np.stack([c.mid for c in C])
    C_rad = np.stack([c.rad for c in C])
    worst = -math.inf
    for Pv in P:
        test = certify_positive_definite(_iv(Pv, np.zeros_like(Pv)))
        if not test.proven:
            return False, float(test.shift)
    for (cell_t, cell_s, pts), Gg in zip(grid.pieces, G, strict=True):
        Gi = _iv(Gg, np.zeros_like(Gg))
        for theta, plus in pts:
            Acl = _weighted(_multilinear(theta, lower, upper), C_mid, C_rad)
            Pt = _nodal(grid.weights(cell_t, theta), P)
            Pp = _nodal(grid.weights(cell_s, plus), P)
            GA = Gi.matmul(Acl)
            S = Gi + Gi.T - Pp
            mid = np.block([[Pt.mid, GA.mid.T], [GA.mid, S.mid]])
            rad = np.block([[Pt.rad, GA.rad.T], [GA.rad, S.rad]])
            sym = 0.5 * (mid + mid.T)  # the exact M is symmetric; so is the enclosure's centre
            rad = np.vectorize(_up)(np.maximum(rad, rad.T) + np.abs(mid - sym))
            test = certify_positive_definite(Interval(sym, rad))
            worst = max(worst, float(test.shift))
            if not test.proven:
                return False, worst
    return True, worst
