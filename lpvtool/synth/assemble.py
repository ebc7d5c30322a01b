"""One synthesis SDP on scaled data, with its objective and the gain bound.

The variables are (Q̃, Ỹ_1 … Ỹ_N), the blocks those of :mod:`lpvtool.synth.lmis`.

Scaling (:mod:`lpvtool.lmi.conic.scaling`): with x = T x̃ and τ = c t the data become
Ã = T⁻¹AT/c, B̃ = T⁻¹B/c, B̃_w = T⁻¹B_w/c, C̃ = CT, D̃ = D, D̃_w = D_w, the gain
K̃ = K T, and Q = c T Q̃ T, Y = K Q = c Ỹ T.  Each LMI of the original data is a
congruence of its scaled form (S = diag(cT, I, I)), regions scale as λ̃ = λ/c.

Gain bound ‖K‖₂ ≤ κ, i.e. KᵀK ⪯ κ² I, ⇔ ỸᵀỸ ⪯ κ² (TQ̃)ᵀ(TQ̃) (Y = K Q), imposed
through one of two sufficient LMIs (derivations in docs/synthesis.md):

- ``initial`` — Q ⪰ μ I and [[κ²μ I, Y], [Yᵀ, Q]] ⪰ 0 (μ a variable): then
  Y Q⁻¹ Yᵀ ⪯ κ²μ I and ‖K‖² = ‖Q^{-1/2}(Q^{-1/2}YᵀYQ^{-1/2})Q^{-1/2}‖ ≤ κ²μ/μ;
  scaled: Q̃ ⪰ μ̃ T⁻² and [[μ̃ I, Ỹ/κ], [Ỹᵀ/κ, Q̃]] ⪰ 0.
- ``tangent`` at M̃ — (TQ̃ − TM̃)ᵀ(TQ̃ − TM̃) ⪰ 0 gives
  (TQ̃)ᵀ(TQ̃) ⪰ L(Q̃) := Q̃WM̃ + M̃WQ̃ − M̃WM̃ (W = T²), so
  [[L(Q̃), Ỹᵀ/κ], [Ỹ/κ, I]] ⪰ 0 ⇒ ỸᵀỸ ⪯ κ² L ⪯ κ²(TQ̃)ᵀ(TQ̃).  Exact at Q̃ = M̃: rounds
  with M̃ = the previous Q̃ (the convex–concave procedure) are feasible and monotone.
  With κ² = s a variable, [[L(Q̃), Ỹᵀ], [Ỹ, s I]] ⪰ 0 is linear too.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Literal

import numpy as np
import picos

from lpvtool.errors import SolverError
from lpvtool.lmi.conic.scaling import Scaling
from lpvtool.lmi.conic.solve import SolverClaim, SolverOptions
from lpvtool.lmi.families import PICOS, LoopData
from lpvtool.lmi.relaxations.conditions import Term
from lpvtool.synth.lmis import (
    bounded_real_block,
    decay_block,
    disk_block,
    guaranteed_cost_block,
    sector_block,
)
from lpvtool.synth.types import Region

__all__ = ["GainBound", "Scaled", "Sdp", "SdpResult", "scale_plant", "solve_sdp"]

#: Margin η of every strict LMI (scaled units), as in :mod:`lpvtool.lmi.conic.solve`.
MARGIN = 1e-7

Mode = Literal["min_gamma", "min_gain", "min_cost", "max_margin"]


@dataclass(frozen=True)
class Scaled:
    """The vertex data after x = T x̃, τ = c t (lists over the vertices)."""

    A: tuple[np.ndarray, ...]
    B: tuple[np.ndarray, ...]
    Bw: tuple[np.ndarray, ...]
    C: tuple[np.ndarray, ...]
    D: tuple[np.ndarray, ...]
    Dw: tuple[np.ndarray, ...]
    Cq: np.ndarray  # [Π^{1/2}; 0] T, the LQ output
    Dq: np.ndarray  # [0; R^{1/2}]
    scaling: Scaling

    @property
    def n(self) -> int:
        """Number of states."""
        return self.A[0].shape[0]

    @property
    def m(self) -> int:
        """Number of inputs."""
        return self.B[0].shape[1]


def scale_plant(
    mats: Mapping[str, np.ndarray], scaling: Scaling, Pi: np.ndarray, R: np.ndarray | None
) -> Scaled:
    """Scaled vertex data; ``mats`` maps A, B, Bw, C, D, Dw to (N, r, c) stacks."""
    T, c = scaling.T, scaling.time_scale
    Ti = np.linalg.inv(T)
    N = mats["A"].shape[0]
    n, m = mats["B"].shape[1], mats["B"].shape[2]
    Pi_half = np.linalg.cholesky(0.5 * (Pi + Pi.T)).T
    R_half = np.linalg.cholesky(0.5 * (R + R.T)).T if R is not None else np.zeros((0, m))
    Cq = np.vstack([Pi_half, np.zeros((R_half.shape[0], n))])
    Dq = np.vstack([np.zeros((n, m)), R_half])
    return Scaled(
        A=tuple(Ti @ mats["A"][i] @ T / c for i in range(N)),
        B=tuple(Ti @ mats["B"][i] / c for i in range(N)),
        Bw=tuple(Ti @ mats["Bw"][i] / c for i in range(N)),
        C=tuple(mats["C"][i] @ T for i in range(N)),
        D=tuple(np.asarray(mats["D"][i], dtype=float) for i in range(N)),
        Dw=tuple(np.asarray(mats["Dw"][i], dtype=float) for i in range(N)),
        Cq=Cq @ T,
        Dq=Dq,
        scaling=scaling,
    )


@dataclass(frozen=True)
class GainBound:
    """How ‖K_i‖₂ ≤ κ enters: ``initial`` (μ form), ``tangent`` at M̃, or none."""

    form: Literal["none", "initial", "tangent"]
    kappa: float | None = None  # None with ``tangent``: (κ/ref)² is the variable s (min_gain)
    M: np.ndarray | None = None
    ref: float = 1.0  # κ's unit in min_gain, so that s is O(1)


@dataclass(frozen=True)
class Sdp:
    """One synthesis SDP: which blocks over which terms, the mode and its data."""

    mode: Mode
    brl_terms: tuple[Term, ...] = ()
    #: Exact weight of each pair of each bounded-real term (:mod:`lpvtool.synth.refine`,
    #: the Bernstein coefficients on cells); empty: every pair weighs 1.
    brl_weights: tuple[tuple[Fraction, ...], ...] = ()
    lq_terms: tuple[Term, ...] = ()
    region_terms: tuple[Term, ...] = ()
    gamma: float | None = None  # fixed γ of the bounded-real blocks (min_gamma: None)
    #: ``symmetric``: (w, z) = (γ, γ), Q̃ stands for γQ; ``squared``: (γ², 1), eq. (23) as is.
    brl_form: Literal["symmetric", "squared"] = "symmetric"
    region: Region = Region()
    decay: float | None = None  # overrides region.decay (bisection)
    gain: GainBound = GainBound("none")
    x0: np.ndarray | None = None


@dataclass(frozen=True)
class SdpResult:
    """Scaled solution: Q̃, Ỹ_j, the objective value and the solver's claim."""

    Q: np.ndarray
    Y: tuple[np.ndarray, ...]
    value: float
    claim: SolverClaim
    margin: float | None = None


def _vendor(solution: object) -> str | None:
    info = getattr(solution, "info", None) or {}
    for key in ("clarabel_status", "vendor_status", "status"):
        if key in info:
            return str(info[key])
    return None


def _pc(x: np.ndarray) -> Any:
    return picos.Constant(np.asarray(x, dtype=float))


def _term_sum(blocks: Sequence[Any]) -> Any:
    total = blocks[0]
    for b in blocks[1:]:
        total = total + b
    return total


def _gain_constraints(
    problem: picos.Problem, sd: Scaled, Q: Any, Y: Sequence[Any], g: GainBound
) -> Any:
    """Add the gain-bound LMIs; returns the variable s (κ²) when it is one."""
    if g.form == "none":
        return None
    m = sd.m
    T = sd.scaling.T
    if g.form == "initial":
        assert g.kappa is not None
        mu = picos.RealVariable("mu")
        problem.add_constraint(Q - mu * _pc(np.linalg.inv(T @ T)) >> 0)
        for Yj in Y:
            problem.add_constraint(
                picos.block([[mu * _pc(np.eye(m)), Yj / g.kappa], [Yj.T / g.kappa, Q]]) >> 0
            )
        return None
    assert g.M is not None
    Wt = T @ T
    M = 0.5 * (g.M + g.M.T)
    QWM = Q * _pc(Wt @ M)
    L = QWM + QWM.T - _pc(M @ Wt @ M)
    s = picos.RealVariable("s") if g.kappa is None else None
    for Yj in Y:
        if s is None:
            assert g.kappa is not None
            block = picos.block([[L, Yj.T / g.kappa], [Yj / g.kappa, _pc(np.eye(m))]])
        else:
            block = picos.block([[L, Yj.T / g.ref], [Yj / g.ref, s * _pc(np.eye(m))]])
        problem.add_constraint(block >> 0)
    return s


def _region_blocks(sd: Scaled, sdp: Sdp, Z: Any, Q: Any, d: LoopData) -> list[Any]:
    c = sd.scaling.time_scale
    decay = sdp.decay if sdp.decay is not None else sdp.region.decay
    out = []
    if decay is not None:
        out.append(("decay", decay_block(PICOS, Z, None, Q, d, a=decay / c)))
    if sdp.region.max_speed is not None:
        out.append(("disk", disk_block(PICOS, Z, None, Q, d, r=sdp.region.max_speed / c)))
    if sdp.region.damping is not None:
        out.append(("sector", sector_block(PICOS, Z, None, Q, d, zeta=sdp.region.damping)))
    return out


def _weighted_loop(
    sd: Scaled, Q: Any, Y: Sequence[Any], term: Term, weights: Sequence[Fraction]
) -> tuple[Any, Any, LoopData]:
    """Σ w_ij (Z_ij, W_ij) and the data Σ w_ij (B_w,i, D_w,i) of one coefficient LMI.

    Z = Ā Q − Σ_j B̄_j Y_j with Ā = Σ_ij w_ij A_i, B̄_j = Σ_i w_ij B_i (likewise W with C, D):
    N terms instead of N² pair blocks.
    """
    ws = [float(w) for w in weights]

    def mean(mats: Sequence[np.ndarray]) -> np.ndarray:
        return np.asarray(sum(w * mats[i] for (i, _), w in zip(term, ws, strict=True)))

    A, C, Bw, Dw = mean(sd.A), mean(sd.C), mean(sd.Bw), mean(sd.Dw)
    Bj: dict[int, np.ndarray] = {}
    Dj: dict[int, np.ndarray] = {}
    for (i, j), w in zip(term, ws, strict=True):
        Bj[j] = Bj.get(j, 0.0) + w * sd.B[i]
        Dj[j] = Dj.get(j, 0.0) + w * sd.D[i]
    Z = _pc(A) * Q
    W = _pc(C) * Q
    for j in sorted(Bj):
        Z = Z - _pc(Bj[j]) * Y[j]
        W = W - _pc(Dj[j]) * Y[j]
    return Z, W, LoopData(A, Bw, C, Dw)


def solve_sdp(sd: Scaled, sdp: Sdp, options: SolverOptions) -> SdpResult | str:
    """Solve one SDP; a string is the solver's reason for no solution (infeasible).

    Raises
    ------
    SolverError
        When the solver cannot be run or crashes.
    """
    from lpvtool.lmi.conic.clarabel import picos_solver_options

    n, m = sd.n, sd.m
    N = len(sd.A)
    problem = picos.Problem()
    Q = picos.SymmetricVariable("Q", n)
    Y = [picos.RealVariable(f"Y{j}", (m, n)) for j in range(N)]
    g = picos.RealVariable("g") if sdp.mode == "min_gamma" else None
    t = picos.RealVariable("t") if sdp.mode == "max_margin" else None
    eta: Any = t if t is not None else MARGIN  # max_margin: every LMI ⪯ −t I

    def loop(i: int, j: int) -> tuple[Any, Any, Any, LoopData]:
        Z = _pc(sd.A[i]) * Q - _pc(sd.B[i]) * Y[j]
        W = _pc(sd.C[i]) * Q - _pc(sd.D[i]) * Y[j]
        Wq = _pc(sd.Cq) * Q - _pc(sd.Dq) * Y[j]
        return Z, W, Wq, LoopData(sd.A[i], sd.Bw[i], sd.C[i], sd.Dw[i])

    def strict(F: Any) -> None:
        problem.add_constraint(F << -eta * _pc(np.eye(F.shape[0])))

    weight: Any = g if g is not None else sdp.gamma
    w_block, z_block = (weight, weight) if sdp.brl_form == "symmetric" else (None, 1.0)
    if sdp.brl_form == "squared" and sdp.brl_terms:
        # min_gamma: g stands for γ²; otherwise the fixed γ².
        w_block = g if g is not None else sdp.gamma**2  # type: ignore[operator]
    for k, term in enumerate(sdp.brl_terms):
        if sdp.brl_weights:  # one block at the coefficient's data (F is affine, Σ w = 1)
            Z, W, d = _weighted_loop(sd, Q, Y, term, sdp.brl_weights[k])
            strict(bounded_real_block(PICOS, Z, W, Q, d, w=w_block, z=z_block))
            continue
        blocks = []
        for i, j in term:
            Z, W, _, d = loop(i, j)
            blocks.append(bounded_real_block(PICOS, Z, W, Q, d, w=w_block, z=z_block))
        strict(_term_sum(blocks))
    for term in sdp.lq_terms:
        blocks = []
        for i, j in term:
            Z, _, Wq, d = loop(i, j)
            blocks.append(guaranteed_cost_block(PICOS, Z, Wq, Q, LoopData(d.A, d.Bw, sd.Cq, d.Dw)))
        strict(_term_sum(blocks))
    for term in sdp.region_terms:
        per_kind: dict[str, list[Any]] = {}
        for i, j in term:
            Z, _, _, d = loop(i, j)
            for kind, F in _region_blocks(sd, sdp, Z, Q, d):
                per_kind.setdefault(kind, []).append(F)
        for blocks in per_kind.values():
            strict(_term_sum(blocks))
    problem.add_constraint(Q >> MARGIN * _pc(np.eye(n)))
    s = _gain_constraints(problem, sd, Q, Y, sdp.gain)

    Z_cost = None
    if sdp.mode == "min_gamma":
        assert g is not None
        problem.set_objective("min", g)
    elif sdp.mode == "min_gain":
        assert s is not None
        problem.set_objective("min", s)
    elif sdp.mode == "min_cost":
        if sdp.x0 is not None:
            x0 = np.linalg.solve(sd.scaling.T, np.asarray(sdp.x0, dtype=float).reshape(n, 1))
            Z_cost = picos.RealVariable("J")
            problem.add_constraint(picos.block([[Z_cost, _pc(x0.T)], [_pc(x0), Q]]) >> 0)
            problem.set_objective("min", Z_cost)
        else:
            Z_cost = picos.SymmetricVariable("Z", n)
            problem.add_constraint(
                picos.block([[Z_cost, _pc(np.eye(n))], [_pc(np.eye(n)), Q]]) >> 0
            )
            Tinv2 = np.diag(1.0 / np.diag(sd.scaling.T) ** 2)
            problem.set_objective("min", picos.trace(_pc(Tinv2) * Z_cost))
    else:
        assert t is not None
        if not sdp.brl_terms:  # the homogeneous problem needs a normalisation
            problem.add_constraint(picos.trace(Q) <= n)
        problem.add_constraint(t <= 1)
        problem.set_objective("max", t)

    sdp_solver = options.solver
    extra = picos_solver_options(sdp_solver)
    if options.max_iterations is not None:
        extra["max_iterations"] = options.max_iterations
    start = time.perf_counter()
    try:
        solution = problem.solve(primals=None, duals=False, verbosity=0, **extra)
    except Exception as exc:  # noqa: BLE001 - any crash of the solver is a SolverError
        raise SolverError(
            f"the solver {sdp_solver} failed on the synthesis SDP ({sdp.mode}): "
            f"{type(exc).__name__}: {exc}; try another --solver"
        ) from exc
    value = problem.value
    claim = SolverClaim(
        sdp_solver,
        str(solution.claimedStatus),
        str(solution.problemStatus),
        _vendor(solution),
        float(value) if value is not None and np.isfinite(value) else None,
        time.perf_counter() - start,
    )
    if solution.problemStatus in ("infeasible", "infeasible or unbounded"):
        return f"the solver reports the synthesis LMIs infeasible ({claim.status})"
    if Q.value is None or any(Yj.value is None for Yj in Y):
        return f"the solver returned no solution (status {claim.status})"
    Qv = np.array(Q.value, dtype=float).reshape(n, n)
    Yv = tuple(np.array(Yj.value, dtype=float).reshape(m, n) for Yj in Y)
    val = claim.objective if claim.objective is not None else float("nan")
    return SdpResult(0.5 * (Qv + Qv.T), Yv, val, claim, float(t.value) if t is not None else None)
