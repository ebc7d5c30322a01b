"""Discrete-time vertex-gain synthesis: the Stein and discrete bounded-real LMIs, Y_j = K_j Q.

For x[k+1] = A(θ)x + B(θ)u + B_w(θ)w, z = C x + D u + D_w w and u = −K(θ)x with
K(θ) = Σ α_i K_i, the closed loop enters every discrete LMI of
:mod:`lpvtool.lmi.families.discrete` only through Z = A_cl Q and W = C_cl Q.  With the
change of variables Y_j = K_j Q (Gahinet, Apkarian and Chilali 1996; de Souza and Xie
1992 for the discrete bounded-real lemma), Z_ij = A_i Q − B_i Y_j and W_ij = C_i Q − D_i Y_j
are linear in (Q, Y_1 … Y_N), and so is every block below:

- :func:`disk_block` — the disk |z − c| < r (Chilali and Gahinet 1996, L = −r I₂,
  M = [[−c, 1], [0, −c]]): [[−r Q, Z − c Q], [(Z − c Q)ᵀ, −r Q]] ≺ 0, i.e.
  (A_cl − cI)ᵀ P (A_cl − cI) ≺ r² P with P = Q⁻¹.  With c = 0, r = 1 it is the Stein
  inequality (S) itself; with c = 0, r < 1 it bounds the spectral radius ρ(A_cl(θ)) < r at
  every frozen θ *and* gives V(x[k+1]) < r² V(x[k]) along every θ[k] sequence.  For a
  disk inside the unit disc (|c| + r ≤ 1) the P-norm of A_cl is < |c| + r ≤ 1, so it
  also proves quadratic stability; the synthesis imposes (S) beside it anyway.
- :func:`bounded_real_block` — (S-BRL), the discrete bounded-real lemma, with Z and W.
- :func:`lq_block` — [[−Q, Z, 0], [Zᵀ, −Q, Wᵀ], [0, W, −I]] ≺ 0 with W = C_q,cl Q,
  C_q = [Π^{1/2}; 0], D_q = [0; R^{1/2}]: two Schur complements give
  A_clᵀ P A_cl − P + Π + Kᵀ R K ≺ 0, so V(x[k+1]) − V(x[k]) ≤ −(xᵀΠx + uᵀRu) along every
  θ[k] and J = Σ_k (x[k]ᵀΠx[k] + u[k]ᵀRu[k]) ≤ x[0]ᵀ P x[0] (:data:`DLQ_SYNTH_MEANING`).

Each block is affine in (Z, W, B_w, D_w) with constant parts depending on Q alone, so the
vertex, pairwise (Bernstein-grouped) and all-pairs conditions of
:func:`lpvtool.synth.run.synthesis_conditions` are proofs for them exactly as for the
continuous blocks.  Every answer is re-verified on interval enclosures of the original
closed-loop data with the same builders (:func:`lpvtool.lmi.verify.verify_certificate`);
a certificate of the gains comes only from ``check``.

The continuous region keys are mapped to their exact images under z = e^{s Ts}, where
that image is a disk: ``decay`` a (Re s < −a) ↦ |z| < e^{−a Ts}; ``max_speed`` r, with
``center`` c, is the disk |z − c| < r itself (in the z-plane).  A damping cone has no disk
image (its image is a cardioid-like region) and is refused
(:func:`discrete_region_refusal`).  No state or time scaling is applied here.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import picos

from lpvtool.errors import SolverError
from lpvtool.lmi.conic.solve import SolverClaim, SolverOptions
from lpvtool.lmi.families import PICOS, LoopData
from lpvtool.lmi.relaxations.conditions import Hypothesis
from lpvtool.lmi.verify import Verification, verify_certificate
from lpvtool.numerics.intervals import IV_OPS
from lpvtool.plant.model import LPVModel
from lpvtool.synth.types import (
    Region,
    SynthesisInfeasible,
    SynthesisOptions,
    SynthesisProblem,
    SynthesisResult,
    verification_status,
)

__all__ = [
    "DLQ_SYNTH_MEANING",
    "bounded_real_block",
    "discrete_region_refusal",
    "disk_block",
    "lq_block",
    "region_disks",
    "synthesize_discrete",
]

MARGIN = 1e-7
ALL_MATRICES = ("A", "B", "C", "D", "Bw", "Dw")
RUNAWAY_GAIN = 1e9
GAMMA_BUMPS = (1e-6, 1e-5, 1e-4, 1e-3)

DLQ_SYNTH_MEANING = (
    "with P = Q⁻¹ the synthesis LMI is A_clᵀ P A_cl − P + Π + Kᵀ R K ≺ 0 for every admissible "
    "θ[k], so V(x[k+1]) − V(x[k]) ≤ −(x[k]ᵀΠx[k] + u[k]ᵀRu[k]) and "
    "J = Σ_k (xᵀΠx + uᵀRu) ≤ x0ᵀ Q⁻¹ x0 for every x0 (and E J ≤ tr Q⁻¹ when E x0 x0ᵀ = I)"
)
STEIN_THEOREM = (
    "Stein inequality (S) in Schur form [[−Q, Z], [Zᵀ, −Q]] ≺ 0 with Z = A Q − B Y, "
    "Y_i = K_i Q (Kalman–Bertram 1960; Gahinet–Apkarian–Chilali 1996), disk regions "
    "[[−rQ, Z − cQ], [·, −rQ]] ≺ 0 (Chilali–Gahinet 1996)"
)
L2_THEOREM = (
    "discrete bounded-real lemma (S-BRL) with Z = A Q − B Y, W = C Q − D Y, Y_i = K_i Q "
    "(de Souza–Xie 1992; Gahinet–Apkarian 1994)"
)
LQ_THEOREM = (
    "discrete guaranteed cost [[−Q, Z, 0], [Zᵀ, −Q, Wᵀ], [0, W, −I]] ≺ 0, W = [Π^{1/2}Q; "
    "−R^{1/2}Y], i.e. A_clᵀPA_cl − P + Π + KᵀRK ≺ 0 (Boyd et al. 1994 §7.2, discrete form)"
)
RADIUS_THEOREM = (
    "spectral-radius bound: the disk [[−rQ, Z], [Zᵀ, −rQ]] ≺ 0, i.e. A_clᵀ P A_cl ≺ r² P "
    "(Chilali–Gahinet 1996; Boyd et al. 1994 §5.1), bisection on r"
)


# --------------------------------------------------------------------------- blocks


def _eye(ops: Any, k: int) -> Any:
    return ops.const(np.eye(k))


def _zero(ops: Any, rows: int, cols: int) -> Any:
    return ops.const(np.zeros((rows, cols)))


def disk_block(ops: Any, Z: Any, W: Any, Q: Any, d: LoopData, *, c: float, r: float) -> Any:
    """[[−r Q, Z − c Q], [(Z − c Q)ᵀ, −r Q]]: the disk |z − c| < r (c = 0, r = 1: (S))."""
    S = Z - Q * c if c else Z
    return ops.block([[Q * (-r), S], [S.T, Q * (-r)]])


def bounded_real_block(ops: Any, Z: Any, W: Any, Q: Any, d: LoopData, *, w: Any, z: Any) -> Any:
    """(S-BRL) with Z = A_cl Q, W = C_cl Q; (w, z) = (γ², 1), or (γ, γ) for Q̂ = γ Q."""
    Bw, Dw = ops.const(d.Bw), ops.const(d.Dw)
    n, nw, nz = d.A.shape[0], d.Bw.shape[1], d.C.shape[0]
    return ops.block(
        [
            [Q * -1.0, Z, Bw, _zero(ops, n, nz)],
            [Z.T, Q * -1.0, _zero(ops, n, nw), W.T],
            [Bw.T, _zero(ops, nw, n), _eye(ops, nw) * (-w), Dw.T],
            [_zero(ops, nz, n), W, Dw, _eye(ops, nz) * (-z)],
        ]
    )


def lq_block(ops: Any, Z: Any, W: Any, Q: Any, d: LoopData) -> Any:
    """[[−Q, Z, 0], [Zᵀ, −Q, Wᵀ], [0, W, −I]] with W = C_q,cl Q (discrete guaranteed cost)."""
    n, nq = d.A.shape[0], d.C.shape[0]
    return ops.block(
        [
            [Q * -1.0, Z, _zero(ops, n, nq)],
            [Z.T, Q * -1.0, W.T],
            [_zero(ops, nq, n), W, _eye(ops, nq) * -1.0],
        ]
    )


def _verifier(block: Callable[..., Any], **params: Any) -> Callable[..., Any]:
    """A builder for :func:`verify_certificate` on closed-loop data: Z = A_cl Q, W = C_cl Q."""

    def builder(ops: Any, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
        Q = ops.const(Q)
        Z = ops.mm(ops.const(d.A), Q)
        W = ops.mm(ops.const(d.C), Q)
        if block is bounded_real_block:
            return block(ops, Z, W, Q, d, w=g, z=1.0)
        return block(ops, Z, W, Q, d, **params)

    return builder


# --------------------------------------------------------------------------- regions


def discrete_region_refusal(region: Region) -> str | None:
    """Why ``region`` has no sound discrete meaning here (the key), or None."""
    if region.damping is not None:
        return (
            "damping: a damping cone has no disk image under z = e^{s Ts} (its image is not an "
            "LMI disk), so a discrete synthesis cannot impose it; use max_speed (with center) "
            "for a disk |z − center| < max_speed inside the unit disc, or decay"
        )
    return None


def region_disks(region: Region, sample_time: float) -> tuple[tuple[str, float, float], ...]:
    """(name, c, r) of every disk the region asks for on a plant sampled at ``sample_time``."""
    out = []
    if region.decay is not None:
        r = math.exp(-region.decay * sample_time)
        out.append((f"decay {region.decay:g}/s ↦ |z| < e^(−a·Ts) = {r:.6g}", 0.0, r))
    if region.max_speed is not None:
        c = region.center if region.center is not None else 0.0
        out.append((f"disk |z − {c:g}| < {region.max_speed:g}", c, region.max_speed))
    return tuple(out)


# --------------------------------------------------------------------------- setup


@dataclass(frozen=True)
class _Setup:
    model: LPVModel
    options: SynthesisOptions
    l2: Any  # SynthesisConditions
    qs: Any
    mats: dict[str, np.ndarray]
    Cq: np.ndarray
    Dq: np.ndarray
    disks: tuple[tuple[str, float, float], ...]


@dataclass(frozen=True)
class _Sdp:
    mode: str  # "min_gamma", "min_cost", "max_margin"
    brl: bool = False
    lq: bool = False
    gamma: float | None = None  # fixed γ (squared form) when not min_gamma
    disks: tuple[tuple[str, float, float], ...] = ()


@dataclass(frozen=True)
class _Res:
    Q: np.ndarray
    Y: tuple[np.ndarray, ...]
    value: float
    claim: SolverClaim
    margin: float | None


def _setup(model: LPVModel, options: SynthesisOptions, conditions: tuple[Any, Any]) -> _Setup:
    from lpvtool.errors import DesignError

    l2, qs = conditions
    uses_l2 = options.objective == "l2_gain" or options.gamma is not None
    for choice in (l2, qs) if uses_l2 else (qs,):
        if choice.kind == "not_applicable":
            raise DesignError(
                f"synthesis: no finite LMI test applies to this plant ({choice.reason}). "
                "Declare scheduling variables under `scheduling:` (fictitious parameters that "
                "make the plant multi-affine, Remark 2.1.1)"
            )
    mats = {name: model.at_vertices(name) for name in ALL_MATRICES}
    n, m = mats["B"].shape[1], mats["B"].shape[2]
    Pi = np.asarray(options.Pi, dtype=float) if options.Pi is not None else np.eye(n)
    R = np.asarray(options.R, dtype=float) if options.R is not None else np.eye(m)
    Pi_half = np.linalg.cholesky(0.5 * (Pi + Pi.T)).T
    R_half = np.linalg.cholesky(0.5 * (R + R.T)).T
    Cq = np.vstack([Pi_half, np.zeros((m, n))])
    Dq = np.vstack([np.zeros((n, m)), R_half])
    Ts = model.domain.sample_time
    assert Ts is not None
    return _Setup(model, options, l2, qs, mats, Cq, Dq, region_disks(options.region, Ts))


def _pc(x: np.ndarray) -> Any:
    return picos.Constant(np.asarray(x, dtype=float))


def _sum(blocks: Sequence[Any]) -> Any:
    total = blocks[0]
    for b in blocks[1:]:
        total = total + b
    return total


def _solve(st: _Setup, sdp: _Sdp, solver: SolverOptions) -> _Res | str:  # noqa: C901
    """One SDP in (Q, Y_j); a string is the solver's reason for no solution."""
    from lpvtool.lmi.conic.clarabel import picos_solver_options

    mats = st.mats
    N, n, m = mats["B"].shape
    problem = picos.Problem()
    Q = picos.SymmetricVariable("Q", n)
    Y = [picos.RealVariable(f"Y{j}", (m, n)) for j in range(N)]
    g = picos.RealVariable("g") if sdp.mode == "min_gamma" else None
    t = picos.RealVariable("t") if sdp.mode == "max_margin" else None
    eta: Any = t if t is not None else MARGIN

    def strict(F: Any) -> None:
        problem.add_constraint(F << -eta * _pc(np.eye(F.shape[0])))

    def Z(i: int, j: int) -> Any:
        return _pc(mats["A"][i]) * Q - _pc(mats["B"][i]) * Y[j]

    def data(i: int) -> LoopData:
        return LoopData(mats["A"][i], mats["Bw"][i], mats["C"][i], mats["Dw"][i])

    if sdp.brl:
        w, z = (g, g) if g is not None else (sdp.gamma**2, 1.0)  # type: ignore[operator]
        for term in st.l2.terms:
            strict(
                _sum(
                    [
                        bounded_real_block(
                            PICOS,
                            Z(i, j),
                            _pc(mats["C"][i]) * Q - _pc(mats["D"][i]) * Y[j],
                            Q,
                            data(i),
                            w=w,
                            z=z,
                        )
                        for i, j in term
                    ]
                )
            )
    if sdp.lq:
        dq = LoopData(mats["A"][0], np.zeros((n, 0)), st.Cq, np.zeros((st.Cq.shape[0], 0)))
        for term in st.qs.terms:
            strict(
                _sum(
                    [
                        lq_block(PICOS, Z(i, j), _pc(st.Cq) * Q - _pc(st.Dq) * Y[j], Q, dq)
                        for i, j in term
                    ]
                )
            )
    for _, c, r in sdp.disks:
        for term in st.qs.terms:
            strict(_sum([disk_block(PICOS, Z(i, j), None, Q, data(i), c=c, r=r) for i, j in term]))
    problem.add_constraint(Q >> MARGIN * _pc(np.eye(n)))
    kappa = st.options.max_gain
    if kappa is not None:  # Q ⪰ μI, [[κ²μI, Y], [Yᵀ, Q]] ⪰ 0 ⇒ ‖Y Q⁻¹‖₂ ≤ κ (assemble.py)
        mu = picos.RealVariable("mu")
        problem.add_constraint(Q - mu * _pc(np.eye(n)) >> 0)
        for Yj in Y:
            problem.add_constraint(
                picos.block([[mu * _pc(np.eye(m)), Yj / kappa], [Yj.T / kappa, Q]]) >> 0
            )
    if sdp.mode == "min_gamma":
        problem.set_objective("min", g)
    elif sdp.mode == "min_cost":
        x0 = st.options.x0
        if x0 is not None:
            J = picos.RealVariable("J")
            col = _pc(np.asarray(x0, dtype=float).reshape(n, 1))
            problem.add_constraint(picos.block([[J, col.T], [col, Q]]) >> 0)
            problem.set_objective("min", J)
        else:
            Zc = picos.SymmetricVariable("Zc", n)
            eye = _pc(np.eye(n))
            problem.add_constraint(picos.block([[Zc, eye], [eye, Q]]) >> 0)
            problem.set_objective("min", picos.trace(Zc))
    else:
        assert t is not None
        if not sdp.brl:
            problem.add_constraint(picos.trace(Q) <= n)
        problem.add_constraint(t <= 1)
        problem.set_objective("max", t)
    extra = picos_solver_options(solver.solver)
    if solver.max_iterations is not None:
        extra["max_iterations"] = solver.max_iterations
    start = time.perf_counter()
    try:
        solution = problem.solve(primals=None, duals=False, verbosity=0, **extra)
    except Exception as exc:  # noqa: BLE001 - any crash of the solver is a SolverError
        raise SolverError(
            f"the solver {solver.solver} failed on the discrete synthesis SDP: "
            f"{type(exc).__name__}: {exc}; try another --solver"
        ) from exc
    value = problem.value
    info = getattr(solution, "info", None) or {}
    vendor = next((str(info[k]) for k in ("clarabel_status", "status") if k in info), None)
    claim = SolverClaim(
        solver.solver,
        str(solution.claimedStatus),
        str(solution.problemStatus),
        vendor,
        float(value) if value is not None and np.isfinite(value) else None,
        time.perf_counter() - start,
    )
    if solution.problemStatus in ("infeasible", "infeasible or unbounded"):
        return f"the solver reports the discrete synthesis LMIs infeasible ({claim.status})"
    if Q.value is None or any(Yj.value is None for Yj in Y):
        return f"the solver returned no solution (status {claim.status})"
    if claim.status not in ("optimal", "feasible"):
        return f"the solver stopped with status {claim.status} ({claim.vendor_status})"
    Qv = np.array(Q.value, dtype=float).reshape(n, n)
    Yv = tuple(np.array(Yj.value, dtype=float).reshape(m, n) for Yj in Y)
    val = claim.objective if claim.objective is not None else float("nan")
    margin = float(t.value) if t is not None else None
    return _Res(0.5 * (Qv + Qv.T), Yv, val, claim, margin)


# --------------------------------------------------------------------------- verification


def _gains(res: _Res) -> np.ndarray:
    return np.stack([np.linalg.solve(res.Q.T, Yj.T).T for Yj in res.Y])


def _enclosures(st: _Setup, K: np.ndarray, *, lq: bool) -> dict[tuple[int, int], LoopData]:
    """Interval enclosures of every closed-loop pair (A_i − B_i K_j, …) of the original data."""
    model = st.model
    enc = {name: model.enclose_at_vertices(name) for name in ALL_MATRICES}
    N, n = model.polytope.n_vertices, len(model.states)
    out = {}
    for i in range(N):
        for j in range(N):
            Kj = IV_OPS.const(K[j])
            A = enc["A"][i] - np.dot(enc["B"][i], Kj)
            if lq:
                C = IV_OPS.const(st.Cq) - np.dot(IV_OPS.const(st.Dq), Kj)
                none_w = IV_OPS.const(np.zeros((n, 0)))
                out[(i, j)] = LoopData(A, none_w, C, IV_OPS.const(np.zeros((C.shape[0], 0))))
            else:
                C = enc["C"][i] - np.dot(enc["D"][i], Kj)
                out[(i, j)] = LoopData(A, enc["Bw"][i], C, enc["Dw"][i])
    return out


def _verify(
    st: _Setup, sdp: _Sdp, K: np.ndarray, Q: np.ndarray, gamma: float | None
) -> tuple[tuple[tuple[str, Verification], ...], float | None]:
    """Every LMI family of ``sdp`` for the returned K on the original data (Q of (S))."""
    out: list[tuple[str, Verification]] = []
    enc = _enclosures(st, K, lq=False)
    if sdp.brl and gamma is not None:
        builder = _verifier(bounded_real_block)
        v = verify_certificate(builder, Q, st.l2.terms, enc, g=gamma**2)
        for bump in GAMMA_BUMPS:
            if v.verified:
                break
            again = verify_certificate(builder, Q, st.l2.terms, enc, g=(gamma * (1 + bump)) ** 2)
            if again.verified:
                v, gamma = again, gamma * (1 + bump)
        out.append(("discrete bounded_real (S-BRL)", v))
    if sdp.lq:
        enc_q = _enclosures(st, K, lq=True)
        out.append(
            (
                "discrete guaranteed_cost",
                verify_certificate(_verifier(lq_block), Q, st.qs.terms, enc_q),
            )
        )
    for name, c, r in sdp.disks:
        out.append((name, verify_certificate(_verifier(disk_block, c=c, r=r), Q, st.qs.terms, enc)))
    return tuple(out), gamma


def _finish(
    st: _Setup,
    sdp: _Sdp,
    res: _Res,
    *,
    theorem: str,
    gamma: float | None = None,
    decay: float | None = None,
    message: str = "",
) -> SynthesisResult:
    K = _gains(res)
    Q = res.Q / gamma if sdp.mode == "min_gamma" and gamma else res.Q
    verifications, gamma_ok = _verify(st, sdp, K, Q, gamma)
    cost = meaning = None
    if sdp.lq:
        P = np.linalg.inv(Q)
        x0 = st.options.x0
        cost = float(x0 @ P @ x0) if x0 is not None else float(np.trace(P))
        meaning = DLQ_SYNTH_MEANING
    choice = st.l2 if sdp.brl else st.qs
    opts = st.options
    hyps: tuple[Hypothesis, ...] = tuple(choice.hypotheses[:2])
    n_terms = len(st.l2.terms) * sdp.brl + len(st.qs.terms) * (sdp.lq + len(sdp.disks))
    problem = SynthesisProblem(
        theorem=theorem,
        objective=opts.objective,
        conditions=choice.kind,
        reason=choice.reason,
        hypotheses=hyps,
        n_lmis=n_terms,
        gamma=opts.gamma,
        max_gain=opts.max_gain,
        region=opts.region,
        gain_bound=(
            "none"
            if opts.max_gain is None
            else f"‖K_i‖₂ ≤ κ = {opts.max_gain:.6g}: Q ⪰ μI and [[κ²μI, Y_i], [Y_iᵀ, Q]] ⪰ 0"
        ),
        cost_meaning=meaning,
    )
    status = verification_status(verifications)
    domain = st.model.domain.describe()
    text = f"{domain} synthesis; " + (f"{message}; {status}" if message else status)
    return SynthesisResult(
        K=K,
        Q=Q,
        problem=problem,
        claim=res.claim,
        verifications=verifications,
        gamma=gamma_ok,
        cost=cost,
        decay=decay,
        message=text,
    )


# --------------------------------------------------------------------------- objectives


def _stability_disks(st: _Setup) -> tuple[tuple[str, float, float], ...]:
    return (("Stein (S): |z| < 1", 0.0, 1.0), *st.disks)


def _first(st: _Setup, sdp: _Sdp, what: str) -> _Res:
    res = _solve(st, sdp, st.options.solver)
    if isinstance(res, str):
        raise SynthesisInfeasible(
            f"discrete synthesis infeasible ({what}, {st.qs.kind} conditions): {res} (the "
            "solver's word on sufficient conditions; this disproves nothing)"
        )
    return res


def _l2(st: _Setup) -> SynthesisResult:
    opts = st.options
    if opts.gamma is not None:
        sdp = _Sdp("max_margin", brl=True, gamma=opts.gamma, disks=st.disks)
        res = _first(st, sdp, f"γ = {opts.gamma:g}")
        if res.margin is None or res.margin <= 0:
            raise SynthesisInfeasible(
                f"discrete synthesis infeasible at γ = {opts.gamma:g} (no strictly feasible point)"
            )
        return _finish(
            st,
            sdp,
            res,
            theorem=L2_THEOREM,
            gamma=opts.gamma,
            message=f"γ = {opts.gamma:g} reached",
        )
    sdp = _Sdp("min_gamma", brl=True, disks=st.disks)
    res = _first(st, sdp, "minimum γ")
    size = float(max(np.linalg.norm(k, 2) for k in _gains(res)))
    if opts.max_gain is None and size > RUNAWAY_GAIN:
        raise SynthesisInfeasible(
            f"γ has no minimum under these conditions: the solver drives it to {res.value:.3g} "
            f"with gains ‖K_i‖₂ ≈ {size:.3g}. Bound the gains (design.max_gain) or ask for a γ "
            "(design.gamma)"
        )
    return _finish(st, sdp, res, theorem=L2_THEOREM, gamma=res.value)


def _lq(st: _Setup) -> SynthesisResult:
    opts = st.options
    sdp = _Sdp("min_cost", lq=True, brl=opts.gamma is not None, gamma=opts.gamma, disks=st.disks)
    res = _first(st, sdp, "guaranteed LQ cost")
    return _finish(st, sdp, res, theorem=LQ_THEOREM, gamma=opts.gamma)


def _radius_at(st: _Setup, r: float) -> SynthesisResult | None:
    opts = st.options
    disks = (*_stability_disks(st), (f"spectral radius ρ(A_cl) < {r:.6g}", 0.0, r))
    sdp = _Sdp("max_margin", brl=opts.gamma is not None, gamma=opts.gamma, disks=disks)
    res = _solve(st, sdp, opts.solver)
    if isinstance(res, str) or res.margin is None or res.margin <= 0:
        return None
    Ts = st.model.domain.sample_time
    assert Ts is not None
    found = _finish(st, sdp, res, theorem=RADIUS_THEOREM, gamma=opts.gamma, decay=-math.log(r) / Ts)
    return found if found.verified else None


def _radius(st: _Setup) -> SynthesisResult:
    """Smallest spectral-radius bound r (bisection): ρ(A_cl(θ)) < r, V contracts by r²/step."""
    opts = st.options
    hi = min([1.0] + [c_r[2] + abs(c_r[1]) for c_r in st.disks])
    best = _radius_at(st, hi)
    if best is None:
        raise SynthesisInfeasible(
            f"discrete synthesis infeasible: no verified gains with spectral-radius bound {hi:g} "
            f"({st.qs.kind} conditions; the solver's word on sufficient conditions)"
        )
    lo = 0.0
    while hi - lo > opts.decay_rtol * hi:
        mid = 0.5 * (lo + hi)
        found = _radius_at(st, mid)
        if found is None:
            lo = mid
        else:
            best, hi = found, mid
    Ts = st.model.domain.sample_time
    return replace(
        best,
        message=(
            f"spectral-radius bound r = {hi:.6g} (bisection down to {lo:.6g}): "
            f"ρ(A_cl(θ)) < r at every frozen θ and xᵀQ⁻¹x contracts by r² per step along every "
            f"θ[k], i.e. a decay rate −ln(r)/Ts = {-math.log(hi) / Ts:.6g}/s; {best.message}"  # type: ignore[operator]
        ),
    )


def synthesize_discrete(
    model: LPVModel, options: SynthesisOptions, conditions: tuple[Any, Any]
) -> SynthesisResult:
    """Vertex gains of a discrete-time plant with their (re-verified) synthesis certificate.

    ``conditions`` are the (L2, QS) conditions of
    :func:`lpvtool.synth.run.synthesis_conditions`: the same vertex, Bernstein-grouped
    pairwise or all-pairs terms as the continuous synthesis.

    Raises
    ------
    DesignError
        No finite LMI test applies, or a region without a discrete meaning (damping).
    SynthesisInfeasible
        The discrete synthesis LMIs (sufficient conditions) have no solution.
    """
    from lpvtool.errors import DesignError

    refusal = discrete_region_refusal(options.region)
    if refusal is not None:
        raise DesignError(f"synthesis on a discrete plant: region.{refusal}")
    st = _setup(model, options, conditions)
    if options.objective == "l2_gain":
        return _l2(st)
    if options.objective == "lq_cost":
        return _lq(st)
    if options.objective == "decay":
        return _radius(st)
    if options.gamma is not None:
        sdp = _Sdp("max_margin", brl=True, gamma=options.gamma, disks=_stability_disks(st))
    else:
        sdp = _Sdp("max_margin", disks=_stability_disks(st))
    res = _first(st, sdp, "quadratic stabilisation")
    if res.margin is None or res.margin <= 0:
        raise SynthesisInfeasible(
            "discrete synthesis infeasible: no strictly feasible quadratically stabilising gains"
        )
    return _finish(st, sdp, res, theorem=STEIN_THEOREM, gamma=options.gamma)
