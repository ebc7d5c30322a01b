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

**The ℓ2 form** (``family="l2"``; de Oliveira, Geromel and Bernussou, Int. J. Control 75
(2002), with P(θ)): [[P(θ), 0, A_clᵀGᵀ, C_clᵀ], [0, γ²I, B_wᵀGᵀ, D_wᵀ],
[G A_cl, G B_w, G + Gᵀ − P(θ⁺), 0], [C_cl, D_w, 0, I]] ≻ 0.  The same replacement of the
third diagonal block by Gᵀ(P⁺)⁻¹G, the congruence diag(I, I, G⁻¹, I) and a Schur
complement give V(x⁺, θ⁺) − V(x, θ) + |z|² − γ²|w|² < 0, so ‖z‖₂ < γ‖w‖₂ from x[0] = 0.
It needs C, B_w, D_w multi-affine and D free of θ too.

**The LQ form** (``family="cost"``): P(θ) − Π in the (1,1) block gives
A_clᵀP(θ⁺)A_cl − P(θ) + Π ≺ 0, so J = Σ_k x[k]ᵀΠx[k] < x[0]ᵀP(θ[0])x[0] ≤ β‖x[0]‖² with
every nodal P_v ⪯ βI (multi-affine interpolation with weights ≥ 0 keeps P(θ) ⪯ βI).
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Literal

import numpy as np
import picos

from lpvtool.lmi.conic.solve import SolverClaim, SolverOptions
from lpvtool.lmi.pdlf.types import RateBox
from lpvtool.plant.model import LPVModel

MARGIN = 1e-7
GAMMA_BUMPS = (1e-6, 1e-5, 1e-4, 1e-3)

__all__ = ["DiscretePdlf", "discrete_pdlf", "rate_polygon", "verify_discrete_pdlf"]

THEOREM = (
    "discrete PDLF (D-PDLF): [[P(θ), A_clᵀGᵀ], [G A_cl, G + Gᵀ − P(θ+δ)]] ≻ 0 with P(θ) "
    "multi-affine and one slack G (de Oliveira–Bernussou–Geromel 1999; Daafouz–Bernussou "
    "2001), at the corners of the per-step rate polygons (docs/theory.md)"
)

L2_THEOREM = (
    "discrete PDLF bounded-real lemma: [[P(θ), 0, A_clᵀGᵀ, C_clᵀ], [0, γ²I, B_wᵀGᵀ, D_wᵀ], "
    "[G A_cl, G B_w, G + Gᵀ − P(θ+δ), 0], [C_cl, D_w, 0, I]] ≻ 0 (de Oliveira–Geromel–"
    "Bernussou 2002, with P(θ)), at the corners of the per-step rate polygons"
)

LQ_THEOREM = (
    "discrete PDLF LQ bound: [[P(θ) − Π, A_clᵀGᵀ], [G A_cl, G + Gᵀ − P(θ+δ)]] ≻ 0 and "
    "P(θ) ⪯ βI, so J = Σ xᵀΠx ≤ β‖x₀‖², at the corners of the per-step rate polygons"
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
    gamma: float | None = None  # the verified ℓ2 bound (family l2)
    cost_bound: float | None = None  # the verified β of J ≤ β‖x₀‖² (family lq)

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


def _applicable(model: LPVModel, l2: bool) -> str | None:
    """Why the vertex argument fails for this plant, or None."""
    if model.remainder is not None:
        return "the model carries a discretisation remainder, which (D-PDLF) does not account for"
    dep = model.dependence
    varying = ("A", "C", "Bw", "Dw") if l2 else ("A",)
    for name in varying:
        if dep[name].kind not in ("constant", "affine", "multi_affine"):
            return f"{name} is {dep[name].kind}, not multi-affine"
    for name in ("B", "D") if l2 else ("B",):
        if dep[name].kind != "constant":
            return (
                f"{name} depends on θ, so the closed loop (A − BK(θ), C − DK(θ)) has degree "
                "two in θ and (D-PDLF) is not decided at the corners of the rate polygons"
            )
    return None


def _layout(block: Any, Pt: Any, GA: Any, S: Any, l2: Any) -> Any:
    """(D-PDLF) [[P, (GA)ᵀ], [GA, S]], or its ℓ2 form.

    With ``l2`` = (g I, G B_w, C_cl, D_w, I) the matrix is
    [[P, 0, (GA)ᵀ, C_clᵀ], [0, g I, (GB_w)ᵀ, D_wᵀ], [GA, GB_w, S, 0], [C_cl, D_w, 0, I]].
    ``block`` gets rows of blocks, with None for zero blocks and ``T(x)`` for transposes.
    """
    if l2 is None:
        return block([[Pt, ("T", GA)], [GA, S]])
    gI, GB, Ccl, Dw, eye = l2
    return block(
        [
            [Pt, None, ("T", GA), ("T", Ccl)],
            [None, gI, ("T", GB), ("T", Dw)],
            [GA, GB, S, None],
            [Ccl, Dw, None, eye],
        ]
    )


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


def _count(grid: _Grid) -> int:
    """Number of corner LMIs of the grid."""
    return sum(len(pts) for _, _, pts in grid.pieces)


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


PdlfKind = Literal["stability", "cost", "l2"]


@dataclass(frozen=True)
class _Data:
    """Float vertex data of the closed loop (what the solver sees) and the box in rationals."""

    Acl: tuple[np.ndarray, ...]
    Ccl: tuple[np.ndarray, ...]
    Bw: np.ndarray
    Dw: np.ndarray
    lower: Point
    upper: Point

    @classmethod
    def of(cls, model: LPVModel, K: np.ndarray) -> _Data:
        """The vertex data of ``model`` closed by the vertex gains ``K``."""
        B, D = model.at_vertices("B")[0], model.at_vertices("D")[0]
        box = model.polytope
        return cls(
            tuple(a - B @ k for a, k in zip(model.at_vertices("A"), K, strict=True)),
            tuple(c - D @ k for c, k in zip(model.at_vertices("C"), K, strict=True)),
            model.at_vertices("Bw"),
            model.at_vertices("Dw"),
            tuple(Fraction(float(v)) for v in box.lower),
            tuple(Fraction(float(v)) for v in box.upper),
        )


def _problem(grid: _Grid, data: _Data, family: PdlfKind, Pi: np.ndarray | None) -> tuple[Any, ...]:
    """The SDP of (D-PDLF): (problem, nodal P variables, t, g, β, number of corner LMIs)."""
    n = data.Acl[0].shape[0]
    nw, nz = data.Bw.shape[2], data.Ccl[0].shape[0]
    l2 = family == "l2"
    problem = picos.Problem()
    P = [picos.SymmetricVariable(f"P{v}", n) for v in range(grid.n_nodes)]
    t = picos.RealVariable("t") if family == "stability" else None
    g = picos.RealVariable("g") if l2 else None
    beta = picos.RealVariable("beta") if family == "cost" else None
    eye = picos.Constant(np.eye(n))
    Pi_c = picos.Constant(np.asarray(Pi if Pi is not None else np.eye(n), dtype=float))

    def interp(w: dict[int, Fraction]) -> Any:
        terms = [float(c) * P[v] for v, c in w.items()]
        total = terms[0]
        for x in terms[1:]:
            total = total + x
        return total

    def mix(a: list[float], mats: Any) -> Any:
        return picos.Constant(sum(w * m for w, m in zip(a, mats, strict=True)))

    def pblock(rows: Any) -> Any:
        sizes = [n, nw, n, nz] if l2 else [n, n]

        def one(x: Any, r: int, c: int) -> Any:
            if x is None:
                return picos.Constant(np.zeros((sizes[r], sizes[c])))
            return x[1].T if isinstance(x, tuple) else x

        return picos.block(
            [[one(x, r, c) for c, x in enumerate(row)] for r, row in enumerate(rows)]
        )

    lmis = 0
    margin: Any = t if t is not None else MARGIN
    for k, (cell_t, cell_s, pts) in enumerate(grid.pieces):
        G = picos.RealVariable(f"G{k}", (n, n))
        for theta, plus in pts:
            a = [float(w) for w in _multilinear(theta, data.lower, data.upper)]
            Pt, Pp = interp(grid.weights(cell_t, theta)), interp(grid.weights(cell_s, plus))
            if family == "cost":
                Pt = Pt - Pi_c
            extra = None
            if l2:
                extra = (
                    g * picos.Constant(np.eye(nw)),
                    G * mix(a, data.Bw),
                    mix(a, data.Ccl),
                    mix(a, data.Dw),
                    picos.Constant(np.eye(nz)),
                )
            M = _layout(pblock, Pt, G * mix(a, data.Acl), G + G.T - Pp, extra)
            problem.add_constraint(M >> margin * picos.Constant(np.eye(M.shape[0])))
            lmis += 1
    for Pv in P:
        problem.add_constraint(Pv >> margin * eye)
        if t is not None:
            problem.add_constraint(Pv << eye)
        if beta is not None:
            problem.add_constraint(Pv << beta * eye)
    if t is not None:
        problem.add_constraint(t <= 1)
        problem.set_objective("max", t)
    else:
        problem.set_objective("min", g if g is not None else beta)
    return problem, P, t, g, beta, lmis


def _claim(problem: Any, solver: SolverOptions) -> SolverClaim:
    from lpvtool.lmi.conic.clarabel import picos_solver_options

    start = time.perf_counter()
    sol = problem.solve(
        primals=None, duals=False, verbosity=0, **picos_solver_options(solver.solver)
    )
    value = problem.value
    return SolverClaim(
        solver.solver,
        str(sol.claimedStatus),
        str(sol.problemStatus),
        None,
        float(value) if value is not None and np.isfinite(value) else None,
        time.perf_counter() - start,
    )


def discrete_pdlf(
    model: LPVModel,
    K: np.ndarray,
    rates: RateBox,
    *,
    cells: int = 4,
    family: PdlfKind = "stability",
    Pi: np.ndarray | None = None,
    max_lmis: int = 20_000,
    solver: SolverOptions | None = None,
) -> DiscretePdlf:
    """Solve (D-PDLF) for the scheduled gains K (shape (N, m, n)) and verify it on intervals.

    P(θ) is continuous and multi-affine on each of ``cells`` cells per axis (nodal values
    P_v); the slack G is one matrix per pair of cells (of θ and of θ⁺): the proof above
    holds pair by pair, G may be any function of (θ, θ⁺).  ``family``: ``stability``,
    ``cost`` (P(θ) − Π in the (1,1) block and P ⪯ βI, β minimised: J ≤ β‖x₀‖²) or ``l2``
    (module docstring), the bound verified (bound·(1 + bump) at worst).  Above
    ``max_lmis`` corner LMIs the cells are halved, and on one cell the test is not run.
    """
    solver = solver or SolverOptions()
    why = _applicable(model, family == "l2")
    if why is not None:
        return DiscretePdlf("not_applicable", f"(D-PDLF) does not apply: {why}", rates)
    if not rates.per_step:
        return DiscretePdlf("not_applicable", "(D-PDLF) needs per-step rates", rates)
    grid = _grid(model, rates, cells)
    while cells > 1 and _count(grid) > max_lmis:  # fewer cells before giving up
        cells = max(1, cells // 2)
        grid = _grid(model, rates, cells)
    if not grid.pieces:
        return DiscretePdlf("not_applicable", "the per-step rate box admits no step", rates)
    if _count(grid) > max_lmis:
        return DiscretePdlf(
            "inconclusive",
            f"(D-PDLF) would need {_count(grid):,} corner LMIs even on one cell per axis, more "
            f"than the limit {max_lmis:,}: not run (nothing is refuted)",
            rates,
        )
    n = len(model.states)
    K = np.asarray(K, dtype=float)
    problem, P, t, g, beta, lmis = _problem(grid, _Data.of(model, K), family, Pi)
    try:
        claim = _claim(problem, solver)
    except Exception as exc:  # noqa: BLE001 - a solver crash is no verdict
        return DiscretePdlf("inconclusive", f"the solver failed on (D-PDLF): {exc}", rates)
    where = f"{lmis} corner pairs (θ, θ⁺), {cells} cell(s) per axis"
    boxes = grid.boxes()
    bound_var = g if g is not None else beta
    if bound_var is not None:
        solved = bound_var.value is not None and claim.status in ("optimal", "feasible")
    else:
        solved = t is not None and t.value is not None and float(t.value) > 0
    if not solved or any(p.value is None for p in P):
        return DiscretePdlf(
            "inconclusive",
            f"(D-PDLF) infeasible at {rates.describe()} ({where}; the solver's word on a "
            "sufficient condition: nothing is refuted)",
            rates,
            n_lmis=lmis,
            claim=claim,
            cells=boxes,
        )
    Pv = np.stack([0.5 * (np.array(p.value) + np.array(p.value).T) for p in P]).reshape(-1, n, n)
    Gs = [
        np.array(problem.get_variable(f"G{k}").value, dtype=float).reshape(n, n)
        for k in range(len(grid.pieces))
    ]
    bound = None
    if bound_var is not None:
        value = max(float(bound_var.value), 0.0)
        bound = math.sqrt(value) if g is not None else value
        for bump in (0.0, *GAMMA_BUMPS):
            trial = bound * (1 + bump)
            key = {"gamma": trial} if g is not None else {"beta": trial, "Pi": Pi}
            ok, shift = verify_discrete_pdlf(model, K, Pv, Gs, grid, **key)
            if ok:
                bound = trial
                break
    else:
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
            cells=boxes,
        )
    what = {
        "stability": "V = xᵀP(θ)x decreases",
        "cost": f"J = Σ x[k]ᵀΠx[k] ≤ β‖x[0]‖² with β = {bound or 0:.6g}",
        "l2": f"‖z‖₂ < γ‖w‖₂ with γ = {bound or 0:.6g} (from x[0] = 0)",
    }[family]
    return DiscretePdlf(
        "certified",
        f"{what} along every θ[k] in the box with {rates.describe()}: (D-PDLF) proven on "
        f"interval enclosures at {where}",
        rates,
        P=Pv,
        n_lmis=lmis,
        claim=claim,
        worst_shift=shift,
        cells=boxes,
        gamma=bound if family == "l2" else None,
        cost_bound=bound if family == "cost" else None,
        theorem={"stability": THEOREM, "cost": LQ_THEOREM, "l2": L2_THEOREM}[family],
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


def _iv_block(rows: Any) -> Any:
    """Assemble an Interval block matrix; None blocks are zero (sized from their row/column)."""
    from lpvtool.numerics.interval64 import Interval

    def val(x: Any) -> Any:
        return x[1].T if isinstance(x, tuple) else x

    heights = [next(val(x).shape[0] for x in row if x is not None) for row in rows]
    widths = [
        next(val(row[c]).shape[1] for row in rows if row[c] is not None)
        for c in range(len(rows[0]))
    ]

    def part(x: Any, r: int, c: int, field: str) -> np.ndarray:
        if x is None:
            return np.zeros((heights[r], widths[c]))
        return np.asarray(getattr(val(x), field))

    mid = np.block(
        [[part(x, r, c, "mid") for c, x in enumerate(row)] for r, row in enumerate(rows)]
    )
    rad = np.block(
        [[part(x, r, c, "rad") for c, x in enumerate(row)] for r, row in enumerate(rows)]
    )
    return Interval(mid, rad)


def _vertex_data(model: LPVModel, K: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(mid, rad) stacks over the box vertices of A − BK, C − DK, B_w, D_w (enclosed)."""
    from lpvtool.lmi.data import as_interval

    enc = {
        name: [as_interval(x) for x in model.enclose_at_vertices(name)]
        for name in ("A", "B", "C", "D", "Bw", "Dw")
    }
    out = {}
    for name, plant, gain in (("Acl", "A", "B"), ("Ccl", "C", "D")):
        loops = [
            enc[plant][i] - enc[gain][0].matmul(_iv(K[i], np.zeros_like(K[i])))
            for i in range(len(enc[plant]))
        ]
        out[name] = (np.stack([x.mid for x in loops]), np.stack([x.rad for x in loops]))
    for name in ("Bw", "Dw"):
        out[name] = (np.stack([x.mid for x in enc[name]]), np.stack([x.rad for x in enc[name]]))
    return out


def verify_discrete_pdlf(
    model: LPVModel,
    K: np.ndarray,
    P: np.ndarray,
    G: list[np.ndarray],
    grid: _Grid,
    *,
    gamma: float | None = None,
    beta: float | None = None,
    Pi: np.ndarray | None = None,
) -> tuple[bool, float]:
    """Prove every P_v ≻ 0 and M(θ, θ⁺) ≻ 0 at every corner pair on interval enclosures.

    Multi-affine data are exactly Σ_b α_b(θ) X(v_b) (eq. 8), so A_cl(θ) = Σ_i α_i(θ) (A_i −
    B K_i) (and C_cl, B_w, D_w) with the vertex data enclosed; α and the nodal weights are
    exact rationals.  With ``gamma`` the ℓ2 form at γ; with ``beta`` the LQ form
    (P(θ) − Π in the (1,1) block) and βI − P_v ≻ 0 at every node.  Returns (proven, the
    largest shift the Cholesky proofs survived).
    """
    from lpvtool.numerics.interval64 import Interval, certify_positive_definite

    box = model.polytope
    lower = tuple(Fraction(float(v)) for v in box.lower)
    upper = tuple(Fraction(float(v)) for v in box.upper)
    data = _vertex_data(model, K)
    worst = -math.inf
    n = P.shape[1]
    for Pv in P:
        test = certify_positive_definite(_iv(Pv, np.zeros_like(Pv)))
        if not test.proven:
            return False, float(test.shift)
        if beta is not None:  # βI − P_v, with the rounding of the diagonal in the radius
            mid = beta * np.eye(n) - Pv
            rad = np.vectorize(_up)(np.abs(mid) * 2.0**-52) * np.eye(n)
            test = certify_positive_definite(_iv(mid, rad))
            if not test.proven:
                return False, float(test.shift)
    Pi_iv = _iv(np.asarray(Pi if Pi is not None else np.eye(n), dtype=float), np.zeros((n, n)))
    g2 = None
    if gamma is not None:
        exact = Fraction(gamma) ** 2
        g2 = _iv(
            np.full(1, float(exact)), np.full(1, _up(float(abs(exact - Fraction(float(exact))))))
        )
    for (cell_t, cell_s, pts), Gg in zip(grid.pieces, G, strict=True):
        Gi = _iv(Gg, np.zeros_like(Gg))
        for theta, plus in pts:
            a = _multilinear(theta, lower, upper)
            Acl = _weighted(a, *data["Acl"])
            Pt = _nodal(grid.weights(cell_t, theta), P)
            Pp = _nodal(grid.weights(cell_s, plus), P)
            if beta is not None:
                Pt = Pt - Pi_iv
            extra = None
            if g2 is not None:
                Bw = _weighted(a, *data["Bw"])
                nw, nz = Bw.shape[1], data["Ccl"][0].shape[1]
                eye_w = np.eye(nw)
                gI = Interval(g2.mid[0] * eye_w, _up(g2.rad[0]) * eye_w)
                extra = (
                    gI,
                    Gi.matmul(Bw),
                    _weighted(a, *data["Ccl"]),
                    _weighted(a, *data["Dw"]),
                    _iv(np.eye(nz), np.zeros((nz, nz))),
                )
            M = _layout(_iv_block, Pt, Gi.matmul(Acl), Gi + Gi.T - Pp, extra)
            sym = 0.5 * (M.mid + M.mid.T)  # the exact M is symmetric; so is the enclosure's centre
            rad = np.vectorize(_up)(np.maximum(M.rad, M.rad.T) + np.abs(M.mid - sym))
            test = certify_positive_definite(Interval(sym, rad))
            worst = max(worst, float(test.shift))
            if not test.proven:
                return False, worst
    return True, worst
