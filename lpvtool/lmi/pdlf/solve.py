"""Parameter-dependent Lyapunov functions V = xᵀP(θ)x under rate bounds on θ(t).

The quadratic tests of the paper (Lemma 3.1 eq. 11, Theorem 3.2 eqs. 22–23) use one Q for
every θ(t) in the box, however fast it moves.  When the rates are bounded,
θ̇_k ∈ [ρ_k,lower, ρ_k,upper], a Lyapunov matrix that depends on θ proves more.  With the
closed loop A_cl(θ) = A(θ) − B(θ)K(θ), C_cl(θ) = C(θ) − D(θ)K(θ), K(θ) = Σ α_i(θ) K_i
(eq. 9), and Ṗ = Σ_k θ̇_k ∂P/∂θ_k, the conditions are, for every θ in the box and every θ̇
in the rate box, with P(θ) ≻ 0 on the box:

- **(S) stability**, the Lyapunov form of Lemma 3.1 (eq. 11 with P = Q⁻¹ when P is constant):
  A_clᵀP + P A_cl + Ṗ ≺ 0.  Then d/dt V < 0 along every admissible trajectory.
- **(LQ) the LQ bound** (the P-form of Theorem 3.2 eq. 22): A_clᵀP + P A_cl + Ṗ + Π ≺ 0.
  Then d/dt V ≤ −xᵀΠx, so J = ∫ xᵀΠx dt ≤ x₀ᵀP(θ(0))x₀ ≤ β‖x₀‖² with P(θ) ⪯ β I.
- **(L2) the bounded-real lemma with P(θ)** (the P-form of Theorem 3.2 eq. 23):
  [[A_clᵀP + P A_cl + Ṗ, P B_w, C_clᵀ], [B_wᵀP, −γ² I, D_wᵀ], [C_cl, D_w, −I]] ≺ 0.
  By a Schur complement, d/dt V + zᵀz − γ² wᵀw < 0, so ‖z‖₂ < γ‖w‖₂ from x₀ = 0.

The P-form is needed: with Q = P⁻¹ the rate term becomes −Q (d/dt Q⁻¹) Q, not affine in
a parameter-dependent Q.  References: P. Gahinet, P. Apkarian and M. Chilali, "Affine
parameter-dependent Lyapunov functions and real parametric uncertainty", IEEE TAC 41(3)
(1996) 436–442 (affine P(θ), conditions at the vertices of the parameter and rate boxes);
F. Wu and A. Packard, "LQ control design for LPV systems" / F. Wu, X. H. Yang, A. Packard
and G. Becker, "Induced L2-norm control for LPV systems with bounded parameter variation
rates", Int. J. Robust Nonlinear Control 6 (1996) 983–998 (the bounded-real lemma with
P(θ) and Ṗ); P. Apkarian and R. J. Adams, "Advanced gain-scheduling techniques for
uncertain systems", IEEE TCST 6(1) (1998) 21–32 (the same conditions, relaxed on a box).

**From infinitely many LMIs to finitely many.**

1. *Rates:* every condition is affine in θ̇ (Ṗ is), so holding at the 2^r vertices of
   the rate box gives it on the whole rate box.
2. *θ:* P(θ) is affine or multi-affine; its tensor Bernstein coefficients of degree 1 are
   its vertex values P_b (eq. 8), so P ≻ 0 on the box ⟺ P_b ≻ 0 at every vertex.
   With the plant rational with one common denominator d(θ) of one sign s (Remark 2.1.1;
   d = 1 for a multi-affine plant), s·d(θ) times each condition is a matrix polynomial in
   θ of degree (that of :func:`lpvtool.lmi.relaxations.bernstein.closed_loop_bernstein`) + 1 in each
   θ_k on which P depends.  Its Bernstein coefficients are linear in the P_b (and in γ);
   all of them ≺ 0 proves the condition on the box (:mod:`lpvtool.lmi.relaxations.bernstein`, (B1)).
   Coefficient at c:  Σ_b [N_cbᵀ P_b + P_b N_cb + s_cb(θ̇) P_b] (+ d_c Π, or the L2 blocks),
   where N_cb is the coefficient of E_b·(s d A_cl) and s_cb that of s d Σ_k θ̇_k ∂E_b/∂θ_k,
   E_b the Bernstein basis polynomial of vertex b.
3. A parameter with no rate bound (arbitrarily fast) must not enter P: P depends only on the
   rate-bounded parameters.  With no rate bounds at all P is constant ("common"), and the
   conditions are those of the Bernstein relaxation in P-form, coefficient by coefficient
   equivalent (a congruence by P) to the Q-form.

The same builder (:func:`lpvtool.lmi.pdlf.coefficients.coefficient_lmi`) runs on numpy
stacks that become PICOS constraints (to solve, on scaled data) and on midpoint-radius
enclosures of the original data (to verify the returned P rigorously, with
:func:`lpvtool.lmi.verify.strictly_negative`).  Cells (a subdivision of the box, adaptive
with ``refine``) are in :mod:`lpvtool.lmi.pdlf.coefficients`.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from lpvtool.errors import ModelError
from lpvtool.lmi.conic.scaling import choose_scaling
from lpvtool.lmi.conic.solve import SolverClaim, SolverOptions, short_of_optimal
from lpvtool.lmi.families import NUMPY, Family, get
from lpvtool.lmi.pdlf.coefficients import (
    BALL_OPS,
    STACK_OPS,
    Ball,
    CoefficientData,
    Piece,
    ball_coefficient_data,
    bisect,
    cell_P,
    coefficient_data,
    coefficient_lmi,
    piece,
    stacked,
    tensor_cells,
)
from lpvtool.lmi.pdlf.grid import PdlfGridCheck, check_pdlf_on_grid, pdlf_lmi_on_points
from lpvtool.lmi.pdlf.types import (
    LyapunovForm,
    ParameterDependentP,
    PdlfResult,
    RateBox,
)
from lpvtool.lmi.relaxations.bernstein import BernsteinLoop
from lpvtool.lmi.verify import Verification, strictly_negative
from lpvtool.plant.model import LPVModel

__all__ = [
    "LyapunovForm",
    "ParameterDependentP",
    "PdlfGridCheck",
    "PdlfResult",
    "RateBox",
    "check_pdlf_on_grid",
    "pdlf_lmi_on_points",
    "solve_pdlf",
    "verify_pdlf",
]

EPS = float(np.finfo(float).eps)
#: Margin η of the strict LMIs in the scaled problem.
MARGIN = 1e-7
#: Relative increases of γ (or β) tried when the solver's optimum does not verify.
BUMPS = (1e-6, 1e-5, 1e-4, 1e-3)
#: Refinement stops after this many rounds without a 0.2% gain.
PATIENCE = 2
#: A best stability margin t* ≤ this (scaled, trace-normalised units) is no solution.
NO_SOLUTION_T = 1e-7

# ---------------------------------------------------------------------------------------
# Solve and verify.


def _plan(
    model: LPVModel, rates: RateBox, form: LyapunovForm
) -> tuple[tuple[int, ...], np.ndarray]:
    if rates.names != model.parameter_names:
        raise ValueError(
            f"rate bounds for {rates.names}, but the model has {model.parameter_names}"
        )
    depends = () if form == "common" else rates.bounded
    return depends, rates.vertices(depends)


def _n_free(form: LyapunovForm, depends: Sequence[int]) -> int:
    """Number of free symmetric matrices: 2^s (multi-affine) or 1 + s (affine, common)."""
    return 2 ** len(depends) if form == "multiaffine" else 1 + len(depends)


def _vertex_values(form: LyapunovForm, depends: Sequence[int], X: Sequence[Any]) -> list[Any]:
    """P_b from the free matrices (affine: P_b = X₀ + Σ_j b_j X_j, in λ-coordinates)."""
    if form == "multiaffine":
        return list(X)
    out = []
    for b in range(2 ** len(depends)):
        e = X[0]
        for j in range(len(depends)):
            if (b >> j) & 1:
                e = e + X[j + 1]
        out.append(e)
    return out


def _claim(solution: Any, problem: Any, solver: str, seconds: float) -> SolverClaim:
    value = problem.value
    info = getattr(solution, "info", None) or {}
    vendor = next((str(info[k]) for k in ("vendor_status", "status") if k in info), None)
    return SolverClaim(
        solver,
        str(solution.claimedStatus),
        str(solution.problemStatus),
        vendor,
        float(value) if value is not None and np.isfinite(value) else None,
        seconds,
    )


@dataclass(frozen=True)
class _Problem:
    """Everything both the solver and the verification need, computed once per test."""

    family: Family
    form: LyapunovForm
    depends: tuple[int, ...]
    rate_vertices: np.ndarray
    pieces: tuple[Piece, ...]
    verify_data: tuple[CoefficientData, ...]  # Ball enclosures of the original data, per cell
    elevate: int
    Pi: np.ndarray
    n: int

    @property
    def n_lmis(self) -> int:
        """Coefficient LMIs over all cells and rate vertices (P_b ≻ 0 not counted)."""
        return sum(len(d.indices) for d in self.verify_data) * len(self.rate_vertices)

    @property
    def degree(self) -> tuple[int, ...]:
        """Bernstein degree per parameter of each cell's conditions."""
        return self.verify_data[0].degree

    @property
    def boxes(self) -> tuple[tuple[tuple[float, ...], tuple[float, ...]], ...]:
        """The cells, as (lower, upper) tuples."""
        return tuple((tuple(map(float, p.lower)), tuple(map(float, p.upper))) for p in self.pieces)


Box = tuple[np.ndarray, np.ndarray]


def _problem(
    model: LPVModel,
    K: np.ndarray,
    depends: Sequence[int],
    rv: np.ndarray,
    Pi: np.ndarray,
    *,
    family: Family,
    form: LyapunovForm,
    elevate: int,
    boxes: Sequence[Box],
    cache: dict[tuple[float, ...], tuple[Piece, CoefficientData]] | None = None,
) -> _Problem:
    """Interval data of every cell (reused from ``cache`` across refinement rounds)."""
    matrices = family.matrices
    cache = {} if cache is None else cache
    cs, data = [], []
    for lo, hi in boxes:
        key = (*map(float, lo), *map(float, hi))
        if key not in cache:
            pc = piece(model, K, depends, matrices=matrices, lower=lo, upper=hi)
            cd = ball_coefficient_data(pc.loop, depends, rv, pc.widths, elevate=elevate)
            cache[key] = (pc, cd)
        cs.append(cache[key][0])
        data.append(cache[key][1])
    return _Problem(
        family, form, tuple(depends), rv, tuple(cs), tuple(data), elevate, Pi, len(model.states)
    )


def _affine_lmis(
    pr: _Problem,
    sd: CoefficientData,
    cell: Piece,
    Pi_s: Any,
    *,
    with_g: bool,
    x: Any,
    g_fixed: float | None = None,
) -> list[Any]:
    """Every coefficient LMI of one cell as F₀ + Σ_j x_j F_j, one PICOS product each.

    The builder :func:`coefficient_lmi` is affine in x = (vec X_0, vec X_1, …, γ); its
    coefficient matrices are found by evaluating it (numpy) at x = 0 and the unit vectors,
    which is much faster than composing PICOS expressions term by term.
    """
    import picos

    n = pr.n
    m_free = _n_free(pr.form, pr.depends)
    columns = m_free * n * n + (1 if with_g else 0)
    points: list[tuple[list[np.ndarray], float]] = []
    zero = [np.zeros((n, n)) for _ in range(m_free)]
    g0 = g_fixed if g_fixed is not None and not with_g else 0.0
    points.append((zero, g0))
    for i in range(m_free):
        for col in range(n):  # column-major, as PICOS's vec
            for row in range(n):
                X = [np.zeros((n, n)) for _ in range(m_free)]
                X[i][row, col] = 1.0
                points.append((X, g0))
    if with_g:
        points.append((zero, 1.0))
    cells = [
        (cell_P(NUMPY, cell.weights, _vertex_values(pr.form, pr.depends, X), floats=True), g)
        for X, g in points
    ]
    st = stacked(sd)
    out = []
    for r in range(len(pr.rate_vertices)):
        vals = [
            np.asarray(
                coefficient_lmi(STACK_OPS, st, 0, r, Pc, pr.family, Pi=Pi_s, g=g, symmetric=True),
                dtype=float,
            )
            for Pc, g in cells
        ]
        F0s = vals[0]
        size = F0s.shape[-1]
        for k in range(len(sd.indices)):
            F0 = F0s[k]
            M = np.stack([(v[k] - F0).reshape(-1, order="F") for v in vals[1:]], axis=1)
            assert M.shape[1] == columns
            F = (picos.Constant(M) * x).reshaped((size, size)) + picos.Constant(F0)
            out.append(0.5 * (F + F.T))
    return out


def _solve_once(
    pr: _Problem, margin: float, solver: SolverOptions, *, fixed: float | None = None
) -> tuple[SolverClaim, np.ndarray | None, float | None, float | None]:
    """One SDP on scaled data: (claim, P_b in original coordinates or None, γ/β, t*).

    With ``fixed`` (γ, or β in original units) the value is held and the margin t is
    maximised instead (t ≤ 1): a P(θ) strictly inside the feasible set, which verifies
    where the boundary point of the minimisation may not.
    """
    import picos  # only the rate-bounded tests use PICOS: imported where they run

    from lpvtool.lmi.conic.clarabel import picos_solver_options

    family, n = pr.family, pr.n
    loops = [c.loop.to_float() for c in pr.pieces]
    scaling = choose_scaling([x for lp in loops for x in lp.data], enabled=solver.scale)
    T, c = scaling.T, scaling.time_scale
    Pi_s, pi = None, 1.0
    if family.uses_Pi:
        P0 = T.T @ pr.Pi @ T / c
        pi = float(np.linalg.norm(P0, 2)) or 1.0
        Pi_s = P0 / pi
    problem = picos.Problem()
    X = [picos.SymmetricVariable(f"X{i}", n) for i in range(_n_free(pr.form, pr.depends))]
    Pb = _vertex_values(pr.form, pr.depends, X)
    g_var = picos.RealVariable("g") if family.bound is not None and fixed is None else None
    t = picos.RealVariable("t") if family.bound is None or fixed is not None else None
    eta: Any = t if t is not None else margin
    g_fixed = None
    if fixed is not None:
        g_fixed = fixed / pi if family.uses_Pi else fixed
    x = picos.block([[Xi.vec] for Xi in X] + ([[g_var]] if g_var is not None else []))
    for cell, lp in zip(pr.pieces, loops, strict=True):
        scaled = BernsteinLoop(
            lp.degree,
            lp.elevation,
            lp.indices,
            tuple(scaling.data(y) for y in lp.data),
            "float",
            lp.denominator,
        )
        sd = coefficient_data(
            scaled, pr.depends, pr.rate_vertices / c, cell.widths, elevate=pr.elevate
        )
        for F in _affine_lmis(pr, sd, cell, Pi_s, with_g=g_var is not None, x=x, g_fixed=g_fixed):
            problem.add_constraint(F << -eta * picos.Constant(np.eye(F.shape[0])))
    TtT = picos.Constant(T.T @ T)
    for P in Pb:
        problem.add_constraint(P >> eta * picos.Constant(np.eye(n)))
        if family.uses_Pi:
            cap = g_var if g_var is not None else g_fixed
            problem.add_constraint(P << cap * TtT)
    if t is not None:
        if family.bound is None:
            problem.add_constraint(sum(picos.trace(P) for P in Pb) <= n * len(Pb))
        else:
            problem.add_constraint(t <= 1)
        problem.set_objective("max", t)
    else:
        problem.set_objective("min", g_var)
    extra = picos_solver_options(solver.solver)
    if solver.max_iterations is not None:
        extra["max_iterations"] = solver.max_iterations
    start = time.perf_counter()
    try:
        solution = problem.solve(primals=None, duals=False, verbosity=0, **extra)
    except Exception as exc:  # solver trouble is an answer: inconclusive
        claim = SolverClaim(
            solver.solver,
            "failure",
            "unknown",
            None,
            None,
            time.perf_counter() - start,
            f"{type(exc).__name__}: {exc}",
        )
        return claim, None, None, None
    claim = _claim(solution, problem, solver.solver, time.perf_counter() - start)
    if any(x.value is None for x in X) or (g_var is not None and g_var.value is None):
        return claim, None, None, None
    Ps = np.stack([np.array(P.value, dtype=float).reshape(n, n) for P in Pb])
    value = float(g_var.value) if g_var is not None else g_fixed
    factor = pi if family.uses_Pi else (value or 0.0) / c if family.has_gamma else 1.0
    Tinv = np.linalg.inv(T)
    P_orig = np.stack([factor * (Tinv.T @ P @ Tinv) for P in Ps])
    P_orig = 0.5 * (P_orig + np.swapaxes(P_orig, 1, 2))
    if family.uses_Pi and value is not None:
        value *= pi
    return claim, P_orig, value, float(t.value) if t is not None else None


def _pdlf_family(family: Family | str) -> Family:
    """The registered family, if it has the P(θ) form of this module (continuous time)."""
    found = get(family)
    if not found.pdlf_theorem or not found.time_scalable:
        raise ValueError(f"{found!r} has no parameter-dependent (PDLF) form")
    return found


def solve_pdlf(
    model: LPVModel,
    K: np.ndarray,
    rates: RateBox,
    *,
    family: Family | str,
    form: LyapunovForm = "affine",
    Pi: np.ndarray | None = None,
    elevate: int = 0,
    cells: int | Sequence[int] = 1,
    refine: int = 0,
    max_cells: int = 64,
    max_lmis: int | None = None,
    solver: SolverOptions | None = None,
    floor: float | None = None,
    tolerance: float = 0.0,
) -> PdlfResult:
    """Solve a PDLF test on the Bernstein relaxation and verify its P(θ) on intervals.

    ``family`` (a registered family or its name): eq. (11) maximises the margin of (S);
    eq. (22) minimises β in (LQ) (J ≤ β‖x₀‖²); eq. (23) minimises γ in (L2).  ``form``
    chooses P(θ): ``common`` (constant), ``affine`` or ``multiaffine`` in the rate-bounded
    parameters.  ``elevate``
    raises the Bernstein degree of every condition per parameter; ``cells`` subdivides
    the box uniformly (per parameter, or the same number for all), each cell with its own
    Bernstein expansion and one global P(θ).  ``refine`` rounds of adaptive subdivision
    then bisect the cells whose LMIs bind at the optimum, along the axis of largest second
    differences of their Bernstein coefficients (the excess of the enclosure), while the
    cells number at most ``max_cells`` and the LMIs of one SDP at most ``max_lmis`` (the
    first SDP is not refused here: :func:`lpvtool.pipeline.budget.check_pdlf_work` does that before
    a command starts); the best certified result is returned.  With a ``floor``
    (:func:`lpvtool.lmi.pdlf.floor.pdlf_floor`) the refinement also stops once the
    certified γ or β is within 1 + ``tolerance`` of it.
    """
    family = _pdlf_family(family)
    solver = solver or SolverOptions()
    n = len(model.states)
    Pi = np.eye(n) if Pi is None else np.asarray(Pi, dtype=float)
    depends, rv = _plan(model, rates, form)
    if not depends:
        form = "common"
        # a constant P assumes nothing about the rates: say so in the certificate
        rates = RateBox.arbitrary(model.parameter_names)
    q = len(model.parameter_names)
    counts = [cells] * q if isinstance(cells, int) else [int(m) for m in cells]
    if len(counts) != q or any(m < 1 for m in counts):
        raise ValueError(f"cells must be ≥ 1, one per parameter ({q}), got {cells}")
    if elevate < 0 or refine < 0:
        raise ValueError(f"elevate and refine must be ≥ 0, got {elevate} and {refine}")
    base: dict[str, Any] = dict(family=family, form=form, rates=rates)
    boxes = tensor_cells(model, counts)
    cache: dict[tuple[float, ...], tuple[Piece, CoefficientData]] = {}
    best: PdlfResult | None = None
    stalls = 0
    prepare = functools.partial(
        _problem, model, K, depends, rv, Pi, family=family, form=form, elevate=elevate, cache=cache
    )
    for _round in range(refine + 1):
        try:
            pr = prepare(boxes=boxes)
        except ModelError as exc:
            return PdlfResult(status="not_applicable", message=str(exc), **base)
        res = _solve_cells(model, pr, rates, solver, base)
        if res.status != "certified":
            return best or res
        improved = best is None or _objective(res) < _objective(best) - 2e-3 * abs(_objective(best))
        best = res if best is None or _objective(res) < _objective(best) else best
        stalls = 0 if improved else stalls + 1
        if stalls >= PATIENCE:
            break
        value = _value(best)
        if (
            floor is not None
            and value is not None
            and 0 < floor
            and value <= floor * (1 + tolerance)
        ):
            break  # proven / floor ≤ 1 + tolerance (issue 19)
        assert res.P is not None

        def make(box: Box) -> tuple[Piece, CoefficientData]:
            one = prepare(boxes=[box])
            return one.pieces[0], one.verify_data[0]

        split = _cells_to_split(pr, res.P.vertex_values, _value(res), make)
        per_cell = pr.n_lmis / len(pr.pieces)
        grown = len(boxes) + len(split)
        if not split or grown > max_cells or (max_lmis is not None and grown * per_cell > max_lmis):
            break
        new: list[Box] = []
        for i, box in enumerate(boxes):
            if i in split:
                new.extend(bisect(box, split[i]))
            else:
                new.append(box)
        boxes = new
    assert best is not None
    return best


def _value(res: PdlfResult) -> float | None:
    """The certified value the family minimises (γ or β), or None."""
    bound = res.family.bound
    return None if bound is None else getattr(res, bound)


def _objective(res: PdlfResult) -> float:
    """What refinement lowers: γ, β, or −margin."""
    v = _value(res)
    if v is not None:
        return v
    return -(res.margin or 0.0)


#: When the minimiser's P(θ) does not verify, re-solve at γ·(1 + δ) (β for LQ) with the
#: margin maximised, for these δ in turn.
RECENTRE = (1e-4, 1e-3, 1e-2, 3e-2)


def _solve_cells(
    model: LPVModel, pr: _Problem, rates: RateBox, solver: SolverOptions, base: dict[str, Any]
) -> PdlfResult:
    """Solve on the prepared cells and verify; recentre if the optimum does not verify."""
    fields: dict[str, Any] = dict(base, n_lmis=pr.n_lmis, degree=pr.degree, cells=pr.boxes)
    claim, P_orig, value, t_star = _solve_once(pr, MARGIN, solver)
    if P_orig is None:
        msg = (
            f"the solver returned no solution ({claim.status}"
            + (f": {claim.message}" if claim.message else "")
            + "); the relaxation may have none, which refutes nothing"
        )
        return PdlfResult(status="inconclusive", message=msg, claim=claim, **fields)
    if t_star is not None and t_star <= NO_SOLUTION_T:
        return PdlfResult(
            status="inconclusive",
            margin=t_star,
            claim=claim,
            message=f"no strict solution of the relaxation (best margin t* = {t_star:.3e}, "
            "solver's word); this does not refute stability under these rates",
            **fields,
        )
    first = _finish(pr, rates, _P(model, pr, P_orig), value, t_star, claim, fields)
    if first.status == "certified" or pr.family.bound is None or value is None:
        return first
    for delta in RECENTRE:
        target = value * (1 + delta)
        claim2, P2, _, t2 = _solve_once(pr, MARGIN, solver, fixed=target)
        if P2 is None or t2 is None or t2 <= NO_SOLUTION_T:
            continue
        res = _finish(pr, rates, _P(model, pr, P2), target, t2, claim2, fields)
        if res.status == "certified":
            what = pr.family.bound_symbol
            return replace(
                res,
                message=f"{res.message} (P(θ) re-solved at {what}·(1 + {delta:g}) with the "
                f"margin maximised; the minimiser's {what} was {value:.8g})",
            )
    return first


def _P(model: LPVModel, pr: _Problem, P_orig: np.ndarray) -> ParameterDependentP:
    return ParameterDependentP(
        model.parameter_names,
        np.asarray(model.polytope.lower, float),
        np.asarray(model.polytope.upper, float),
        pr.depends,
        P_orig,
        pr.form,
    )


#: A cell binds when the largest eigenvalue of one of its LMIs, after a diagonal scaling
#: to a unit diagonal, is above this.
BINDING = -1e-3
#: ... or when it is within this factor of the tightest cell's.
BINDING_RATIO = 3.0


def _refinable(data: CoefficientData) -> np.ndarray:
    """Which coefficients of a cell a refinement can move: those not at a cell corner.

    At a corner of its cell (c_k ∈ {0, degree_k} on every axis) a Bernstein coefficient
    is the condition's exact value at that point (the form interpolates its corners, and
    subdivision and elevation keep them), so it binds wherever the cell is cut.
    """
    return np.array(
        [any(0 < ck < dk for ck, dk in zip(c, data.degree, strict=True)) for c in data.indices],
        dtype=bool,
    )


def _cell_worst(
    pr: _Problem, pc: Piece, data: CoefficientData, P: Sequence[np.ndarray], g: Any
) -> float:
    """Largest diagonally scaled eigenvalue of a cell's refinable LMIs at (P, γ) (midpoints).

    Only the coefficients :func:`_refinable` names count (−inf when there are none): a
    cell that binds only at its corners binds on the true condition, which no split moves.
    """
    movable = _refinable(data)
    if not movable.any():
        return -np.inf
    Pc = [x.mid for x in cell_P(BALL_OPS, pc.weights, [Ball(x) for x in P], floats=False)]
    st = stacked(data)
    st_mid = CoefficientData(
        st.indices,
        tuple(tuple(x.mid for x in row) for row in st.NA),
        tuple(tuple(x.mid for x in row) for row in st.NB),
        tuple(x.mid for x in st.C),
        tuple(x.mid for x in st.Dw),
        tuple(x.mid for x in st.d),
        tuple(tuple(tuple(x.mid for x in row) for row in r) for r in st.rate),
        st.degree,
    )
    worst = -np.inf
    for r in range(len(pr.rate_vertices)):
        F = np.asarray(coefficient_lmi(STACK_OPS, st_mid, 0, r, Pc, pr.family, Pi=pr.Pi, g=g))
        F = 0.5 * (F + np.swapaxes(F, -1, -2))
        diag = np.abs(np.diagonal(F, axis1=-2, axis2=-1))
        dsc = 1.0 / np.sqrt(np.where(diag > 0, diag, 1.0))
        Fs = dsc[:, :, None] * F * dsc[:, None, :]
        worst = max(worst, float(np.max(np.linalg.eigvalsh(Fs)[movable, -1])))
    return worst


def _cells_to_split(
    pr: _Problem,
    P_vertices: np.ndarray,
    value: float | None,
    make: Any,
) -> dict[int, int]:
    """{cell: axis} for the binding cells, each along the axis whose halves bind least.

    A cell binds when its tightest refinable LMI (largest eigenvalue after a unit-diagonal
    scaling; not at a cell corner) is above ``BINDING``, or within ``BINDING_RATIO`` of the
    tightest over all cells.

    ``make(box)`` gives the (Piece, data) of a box.  For every binding cell and every
    axis, the two halves are expanded and their LMIs evaluated at the current (P, γ);
    the axis whose worse half has the smaller largest eigenvalue is chosen.
    """
    g = value * value if pr.family.has_gamma and value is not None else None
    P = [np.asarray(x, float) for x in P_vertices]
    out: dict[int, int] = {}
    worst = [
        _cell_worst(pr, pc, data, P, g) for pc, data in zip(pr.pieces, pr.verify_data, strict=True)
    ]
    top = max(worst)
    for i, pc in enumerate(pr.pieces):
        if not np.isfinite(worst[i]) or (worst[i] <= BINDING and worst[i] < BINDING_RATIO * top):
            continue
        scores = []
        for axis in range(len(pc.lower)):
            halves = bisect((pc.lower, pc.upper), axis)
            worse = -np.inf
            for h in halves:
                hp, hd = make(h)
                worse = max(worse, _cell_worst(pr, hp, hd, P, g))
            scores.append(worse)
        out[i] = int(np.argmin(scores))
    return out


def _finish(
    pr: _Problem,
    rates: RateBox,
    Pfun: ParameterDependentP,
    value: float | None,
    margin: float | None,
    claim: SolverClaim,
    base: dict[str, Any],
) -> PdlfResult:
    """Verify the solver's P (bumping γ or β a hair if needed) and state the outcome."""
    family = pr.family
    note = ""
    ver = _verify(pr, Pfun.vertex_values, value)
    if family.bound is not None and value is not None and not ver.verified:
        for bump in BUMPS:
            trial = value * (1 + bump)
            again = _verify(pr, Pfun.vertex_values, trial)
            if again.verified:
                ver, value = again, trial
                note = f" (verified at (1 + {bump:g}) times the solver's value)"
                break
    fields: dict[str, Any] = dict(
        P=Pfun,
        margin=margin,
        verification=ver,
        claim=claim,
        **base,
    )
    if family.bound is not None:
        fields[family.bound] = value
    if not ver.verified:
        return PdlfResult(
            status="inconclusive",
            message=f"the solver's P(θ) does not verify: {ver.message}",
            **fields,
        )
    head = family.certified_head(value)
    return PdlfResult(
        status="certified",
        message=f"{head}, assuming {rates.describe()}: {ver.message}{note}"
        + short_of_optimal(claim, upper_bound=family.bound is not None),
        **fields,
    )


def verify_pdlf(
    model: LPVModel,
    K: np.ndarray,
    rates: RateBox,
    P: ParameterDependentP,
    *,
    family: Family | str,
    Pi: np.ndarray | None = None,
    gamma: float | None = None,
    elevate: int = 0,
    cells: Sequence[tuple[Sequence[float], Sequence[float]]] | None = None,
) -> Verification:
    """Check every Bernstein-coefficient LMI of every cell, and P_b ≻ 0, rigorously.

    The coefficients are enclosed from interval enclosures of the vertex data (spec
    expressions, K(θ) at the cells' vertices, A_i − B_i K_j and the Bernstein weights);
    ``gamma`` is the family's bound: γ of eq. (23), or β of eq. (22) (then P_b ⪯ β I is
    checked too).  ``cells`` (a result's ``cells``) must cover the box; default: the box.
    """
    family = _pdlf_family(family)
    n = len(model.states)
    Pi = np.eye(n) if Pi is None else np.asarray(Pi, dtype=float)
    boxes = (
        [(np.asarray(lo, float), np.asarray(hi, float)) for lo, hi in cells]
        if cells
        else tensor_cells(model, [1] * len(model.parameter_names))
    )
    rv = rates.vertices(P.depends)
    pr = _problem(
        model, K, P.depends, rv, Pi, family=family, form=P.form, elevate=elevate, boxes=boxes
    )
    return _verify(pr, P.vertex_values, gamma)


def _verify(pr: _Problem, P_vertices: np.ndarray, value: float | None) -> Verification:
    """The rigorous check of :func:`verify_pdlf` on a prepared problem."""
    family, n = pr.family, pr.n
    g: Any = None
    if family.has_gamma and value is not None:
        g = Ball(value) * Ball(value)
    eigs: list[float] = []
    ok = True
    worst, worst_k, worst_bound, worst_key = -np.inf, -1, 0.0, -np.inf
    for cell, data in zip(pr.pieces, pr.verify_data, strict=True):
        Pc = cell_P(BALL_OPS, cell.weights, [Ball(Pb) for Pb in P_vertices], floats=False)
        st = stacked(data)
        for r in range(len(pr.rate_vertices)):
            F_b = coefficient_lmi(BALL_OPS, st, 0, r, Pc, family, Pi=pr.Pi, g=g)
            for k in range(len(data.indices)):
                mid, rad = F_b.mid[k], F_b.rad[k]
                F = 0.5 * (mid + mid.T)
                E = np.maximum(rad, rad.T) * (1 + 4 * EPS) + EPS * np.abs(F)
                holds, lam_s, bound = strictly_negative(F, E)
                ok = ok and holds
                eigs.append(float(np.linalg.eigvalsh(F)[-1]))
                if lam_s + bound > worst_key:
                    worst_key, worst_k, worst_bound = lam_s + bound, len(eigs) - 1, bound
                    worst = lam_s
    q_min, q_cond = np.inf, 0.0
    for Pb in P_vertices:
        holds, _, _ = strictly_negative(-Pb, np.zeros_like(Pb))
        ok = ok and holds
        ev = np.linalg.eigvalsh(Pb)
        q_min = min(q_min, float(ev[0]))
        q_cond = max(q_cond, float(ev[-1] / ev[0]) if ev[0] > 0 else np.inf)
        if family.uses_Pi and value is not None:
            # J ≤ x₀ᵀP(θ₀)x₀ ≤ β‖x₀‖² needs P_b ⪯ β I; E bounds the rounding of P_b − β I.
            gap = Pb - value * np.eye(n)
            cap, _, _ = strictly_negative(gap, 2 * EPS * (np.abs(Pb) + value * np.eye(n)))
            ok = ok and cap
    count = len(eigs)
    cells = len(pr.pieces)
    if ok:
        msg = (
            f"verified: all {count} Bernstein-coefficient LMIs (degree {pr.degree}, "
            f"{cells} cell{'s' if cells > 1 else ''}, {len(pr.rate_vertices)} rate vertices) "
            f"and P_b ≻ 0 at the {len(P_vertices)} vertices hold on enclosures of the original "
            f"data (worst eigenvalue {max(eigs):.3e})"
        )
    elif q_min <= 0:
        msg = f"P(θ) is not positive definite at a vertex (λ_min = {q_min:.3e})"
    else:
        msg = (
            f"LMI {worst_k + 1} of {count} fails: after exact diagonal scaling its largest "
            f"eigenvalue {worst:.3e} is not below −{worst_bound:.1e} (the error bound)"
        )
    return Verification(
        ok, max(eigs) if eigs else -np.inf, worst_k, worst_bound, q_min, q_cond, msg, tuple(eigs)
    )
