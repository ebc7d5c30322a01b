"""A region of attraction of the saturated loop, by the generalised sector condition.

Outside the linear region of :mod:`lpvtool.lmi.invariant_ellipsoid` the actuator
saturates: with e = x − x_eq and v = −K(θ) e the applied deviation is sat(v), the clip to
the room of each input, and ė = A_cl(θ) e − B(θ) ψ(v), ψ(v) = v − sat(v) (the dead zone).

**Generalised sector condition** (Tarbouriech, Garcia, Gomes da Silva and Queinnec,
2011): if |v_j − (G e)_j| ≤ ū_j for every j, with ū_j at most the room on either side of
u_eq,j, then ψ(v)ᵀ T (ψ(v) − G e) ≤ 0 for every diagonal T ⪰ 0. (Per input: ψ_j = 0 inside
the limits; above, ψ_j = v_j − room_up > 0 and ψ_j − (Ge)_j ≤ v_j − ū_j − (Ge)_j ≤ 0; below
likewise.) Then, with P = Q⁻¹, S = T⁻¹ diagonal and W = G Q:

- (G1) [[A_cl Q + Q A_clᵀ, −B S + Wᵀ], [−S Bᵀ + W, −2S]] ≺ 0 for every θ: V = eᵀ P e has
  V̇ ≤ V̇ − 2ψᵀT(ψ − Ge) < 0 wherever the sector condition holds, e ≠ 0. The matrix is
  affine in the pair data (G_ij = A_i − B_i K_j, B_i) (Σ_j α_j = 1 puts B(θ) in the same
  form), so the terms of the synthesis conditions prove it on the box (vertex, pairwise
  grouped by Bernstein coefficient, or all pairs, as the caller passes them; here with the
  data G_ij, B_i);
- (G2) E(Q) ⊂ {|(−k_{j,i} − g_j) e| ≤ ū_j}: z Q⁻¹ zᵀ ≤ ū_j² with z = k_{j,i} Q + w_j at
  every vertex gain (convex in k, so for K(θ) too), i.e. [[ū_j², −z], [−zᵀ, Q]] ⪰ 0.

**Discrete time** (Gomes da Silva and Tarbouriech, "Antiwindup design with guaranteed
regions of stability: an LMI-based approach", IEEE TAC 50 (2005), in its state-feedback
form): for e[k+1] = A_cl e − B ψ(v) the same argument with ΔV = V(e[k+1]) − V(e[k]) gives,
by a Schur complement in P⁻¹ = Q and the congruence diag(Q, S, I),

- (G1d) [[−Q, Wᵀ, Q A_clᵀ], [W, −2S, −S Bᵀ], [A_cl Q, −B S, −Q]] ≺ 0 for every θ: then
  ΔV − 2ψᵀT(ψ − Ge) < 0 for (e, ψ) ≠ 0, so ΔV < 0 wherever the sector condition holds;
  (G2) is unchanged. It is affine in (G_ij, B_i) for fixed (Q, S, W) as (G1) is. A model
  remainder widens both: A_cl by R_A + R_B K̄ (:func:`lpvtool.lmi.data.remainder_widening`)
  and B by R_B, since the true loop is e[k+1] = (A_cl + ΔA − ΔB K) e − (B + ΔB) ψ.

So E(Q) is contained in the set where the sector condition holds, V decreases there, and
E(Q) is invariant and a region of attraction of the saturated loop. It is not a region of
linear behaviour: inside it u may saturate. (G1)–(G2) are homogeneous of degree one in
(Q, S, W) jointly (G2 is then linear in the scaling), so as in the linear region the
solution is rescaled exactly onto (G2) in rational arithmetic, and (G1) proven on interval
enclosures (:func:`lpvtool.lmi.verify.verify_certificate`, term by term).
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from lpvtool.errors import SolverError
from lpvtool.lmi.conic.solve import SolverClaim, SolverOptions
from lpvtool.lmi.data import closed_loop_enclosures, widen
from lpvtool.lmi.families import LoopData
from lpvtool.lmi.invariant_ellipsoid import (
    BOUND_SHRINK,
    EllipsoidResult,
    InputCheck,
    ellipsoid_level,
)
from lpvtool.lmi.verify import verify_certificate
from lpvtool.plant.model import LPVModel

__all__ = ["SECTOR_THEOREM", "saturated_region"]

#: Strictness of (G1) for the solver, scale-free: F ⪯ −MARGIN·diag(2Q, 2S) (scaled units).
MARGIN = 1e-5

#: (G1d) in place of (G1) on a discrete-time plant: see the module docstring.
SECTOR_THEOREM = (
    "region of attraction of the saturated loop by the generalised sector condition "
    "(Tarbouriech et al. 2011): (G1) [[A_cl Q + Q A_clᵀ, −B S + Wᵀ], [·, −2S]] ≺ 0, "
    "(G2) (k Q + w) Q⁻¹ (k Q + w)ᵀ ≤ ū²"
)


@dataclass(frozen=True)
class _Data:
    terms: tuple[tuple[tuple[int, int], ...], ...]
    floats: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]]
    enclosed: dict[tuple[int, int], LoopData]


def _data(model: LPVModel, K: np.ndarray, terms: Sequence[Sequence[tuple[int, int]]]) -> _Data:
    from lpvtool.numerics.intervals import mid_rad

    pairs = closed_loop_enclosures(model, K)  # widened by the remainder, if any
    B = model.enclose_at_vertices("B")
    used = dict.fromkeys(p for t in terms for p in t)
    enclosed, floats = {}, {}
    n, m = len(model.states), len(model.inputs)
    empty = np.empty((0, 0), dtype=object)
    rem = model.remainder
    RB = None if rem is None or rem.is_zero else rem.bound("B", (n, m))
    for i, j in used:
        G = pairs[(i, j)].A
        d = LoopData(G, B[i], np.empty((0, n), dtype=object), empty)
        if RB is not None:  # B + ΔB multiplies ψ in the true loop
            zero = np.zeros((0, 0))
            d = widen(d, LoopData(np.zeros((n, n)), RB, np.zeros((0, n)), zero), ("Bw",))
        enclosed[(i, j)] = d
        floats[(i, j)] = (mid_rad(G)[0], mid_rad(B[i])[0])
    return _Data(tuple(tuple(t) for t in terms), floats, enclosed)


def _sector_builder(S: np.ndarray, W: np.ndarray, *, discrete: bool = False) -> Any:
    """(G1), or (G1d), for fixed S, W: a builder ``(ops, Q, d) -> F`` (d.A = G_ij, d.Bw = B_i)."""

    def builder(ops: Any, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
        AQ = ops.mm(ops.const(d.A), Q)
        off = ops.const(W) - ops.mm(ops.const(d.Bw), ops.const(S)).T
        return ops.block([[AQ + AQ.T, off.T], [off, ops.const(-2.0 * S)]])

    def builder_d(ops: Any, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
        AQ = ops.mm(ops.const(d.A), Q)
        BS = ops.mm(ops.const(d.Bw), ops.const(S))
        Wc = ops.const(W)
        return ops.block([[-Q, Wc.T, AQ.T], [Wc, ops.const(-2.0 * S), -BS.T], [AQ, -BS, -Q]])

    return builder_d if discrete else builder


def _scaling(
    data: _Data, K: np.ndarray, u_bar: np.ndarray, *, discrete: bool = False
) -> tuple[np.ndarray, np.ndarray, float]:
    """The state scaling T (one unit of ū / |K| per state), its inverse, the time scale.

    A discrete-time condition is not invariant under a time scale: it stays 1 there.
    """
    n = K.shape[2]
    scale = np.ones(n)
    with np.errstate(divide="ignore", invalid="ignore"):
        for c in range(n):
            col = np.abs(K[:, :, c]) / np.where(np.isfinite(u_bar), u_bar, np.inf)[None, :]
            top = float(np.max(col)) if col.size else 0.0
            scale[c] = 1.0 / top if top > 0 and np.isfinite(top) else 1.0
    T = np.diag(scale)
    Ti = np.diag(1.0 / scale)
    if discrete:
        return T, Ti, 1.0
    speed = (
        max((float(np.max(np.abs(Ti @ G @ T))) for G, _ in data.floats.values()), default=1.0)
        or 1.0
    )
    return T, Ti, speed


def _speed(data: _Data, K: np.ndarray, u_bar: np.ndarray, *, discrete: bool = False) -> float:
    return _scaling(data, K, u_bar, discrete=discrete)[2]


def _solve(
    data: _Data,
    K: np.ndarray,
    u_bar: np.ndarray,
    options: SolverOptions,
    psi_scale: np.ndarray | None = None,
    *,
    discrete: bool = False,
    margin: float = MARGIN,
) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray] | None, SolverClaim]:
    """One solve of (G1)–(G2), maximising (det Q)^{1/n}.

    ``psi_scale`` d: the congruence diag(I, diag d) of (G1) (the same feasible set), which
    a first solve's S sets so that the ψ block is of order one for the solver.
    """
    import picos

    from lpvtool.lmi.conic.clarabel import picos_solver_options

    N, m, n = K.shape
    T, Ti, speed = _scaling(data, K, u_bar, discrete=discrete)

    def const(x: np.ndarray) -> Any:
        return picos.Constant(np.asarray(x, dtype=float))

    P = picos.Problem()
    Q = picos.SymmetricVariable("Q", n)
    s = picos.RealVariable("s", m)
    W = picos.RealVariable("W", (m, n))
    S = picos.diag(s)
    D = const(np.diag(np.ones(m) if psi_scale is None else psi_scale))
    for term in data.terms:
        total: Any = None
        for p in term:
            G, B = data.floats[p]
            Gt, Bt = Ti @ G @ T / speed, Ti @ B / speed
            GQ = const(Gt) * Q
            if discrete:  # (G1d) with diag(I, D, I), every diagonal block shrunk by margin
                BSD = const(Bt) * S * D
                edge = -(1 - margin) * Q
                block = picos.block(
                    [
                        [edge, W.T * D, GQ.T],
                        [D * W, -2 * (1 - margin) * D * S * D, -BSD.T],
                        [GQ, -BSD, edge],
                    ]
                )
                total = block if total is None else total + block
                continue
            off = W / speed - (const(Bt) * S).T
            block = picos.block(
                [
                    [GQ + GQ.T + 2 * margin * Q, off.T * D],
                    [D * off, -2 * (1 - margin) * D * S * D / speed],
                ]
            )
            total = block if total is None else total + block
        P.add_constraint(total << 0)
    P.add_constraint(s >= 0)
    for j in range(m):
        if not np.isfinite(u_bar[j]):
            continue
        for i in range(N):
            z = (const((K[i, j] @ T).reshape(1, n)) * Q + W[j, :]) / float(u_bar[j])
            P.add_constraint(picos.block([[1, z], [z.T, Q]]) >> 0)
    Z = picos.RealVariable("Z", (n, n))
    for r in range(n):
        for col in range(r + 1, n):
            P.add_constraint(Z[r, col] == 0)
    d = picos.maindiag(Z)
    P.add_constraint(picos.block([[Q, Z], [Z.T, picos.diag(d)]]) >> 0)
    t = picos.RealVariable("t")
    P.add_constraint(t <= picos.GeometricMean(d))
    P.set_objective("max", t)
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            solution = P.solve(
                primals=None, duals=False, verbosity=0, **picos_solver_options(options.solver)
            )
    except Exception as exc:  # noqa: BLE001 - any crash of the solver is a SolverError
        raise SolverError(
            f"the solver {options.solver} failed on the saturated-region SDP: "
            f"{type(exc).__name__}: {exc}; try another --solver"
        ) from exc
    claim = SolverClaim(
        options.solver,
        str(solution.claimedStatus),
        str(solution.problemStatus),
        None,
        float(P.value) if P.value is not None else None,
        time.perf_counter() - start,
    )
    if Q.value is None or str(solution.problemStatus) != "feasible":
        return None, claim
    Qs = np.array(Q.value, dtype=float).reshape(n, n)
    Qo = T @ (0.5 * (Qs + Qs.T)) @ T
    Wo = np.array(W.value, dtype=float).reshape(m, n) @ T
    So = np.diag(np.clip(np.array(s.value, dtype=float).ravel(), 0.0, None))
    return (0.5 * (Qo + Qo.T), So, Wo), claim


def _inclusion(
    Q: np.ndarray, W: np.ndarray, K: np.ndarray, u_bar: np.ndarray
) -> tuple[Fraction, tuple[int, int]]:
    """The largest, over (i, j), of z Q⁻¹ zᵀ / ū_j², z = k_{j,i} Q + w_j, exactly (Fraction)."""
    n = Q.shape[0]
    Qf = [[Fraction(float(v)) for v in row] for row in Q]
    worst, where = Fraction(0), (0, 0)
    for j, ub in enumerate(u_bar):
        if not np.isfinite(ub):
            continue
        u2 = Fraction(float(ub)) ** 2
        for i in range(K.shape[0]):
            k = [Fraction(float(v)) for v in K[i, j]]
            z = [
                sum((k[r] * Qf[r][c] for r in range(n)), Fraction(0)) + Fraction(float(W[j, c]))
                for c in range(n)
            ]
            ratio = (ellipsoid_level(Q, z) if any(z) else Fraction(0)) / u2
            if ratio > worst:
                worst, where = ratio, (i, j)
    return worst, where


def saturated_region(
    model: LPVModel,
    K: np.ndarray,
    u_bar: np.ndarray,
    terms: Sequence[Sequence[tuple[int, int]]],
    conditions: str,
    options: SolverOptions | None = None,
) -> EllipsoidResult:
    """Solve and prove (G1)–(G2) (module docstring); ``terms`` over pairs (i, j)."""
    options = options if options is not None else SolverOptions()
    K = np.asarray(K, dtype=float)
    u_bar = np.asarray(u_bar, dtype=float) * (1 - BOUND_SHRINK)
    limited = np.isfinite(u_bar)
    if not terms or not np.any(limited) or np.any(u_bar[limited] <= 0):
        return EllipsoidResult("not_applicable", "no limited input with room around u_eq")
    data = _data(model, K, terms)
    discrete = not model.domain.is_continuous
    # One margin: wider ones (remainder_margins) did not prove a zoh model's (G1d) in our
    # trials (the widened B S couples to a large S), so they are not worth their solves.
    return _attempt(data, K, u_bar, options, conditions, discrete=discrete, margin=MARGIN)


def _attempt(
    data: _Data,
    K: np.ndarray,
    u_bar: np.ndarray,
    options: SolverOptions,
    conditions: str,
    *,
    discrete: bool,
    margin: float,
) -> EllipsoidResult:
    """One solve of (G1)/(G1d)–(G2) at ``margin`` (twice: the ψ block balanced), proven."""
    found, claim = _solve(data, K, u_bar, options, discrete=discrete, margin=margin)
    if found is not None and np.all(np.diag(found[1]) > 0):  # again, the ψ block balanced
        speed = _speed(data, K, u_bar, discrete=discrete)
        again, claim2 = _solve(
            data,
            K,
            u_bar,
            options,
            psi_scale=np.sqrt(speed / (2 * np.diag(found[1]))),
            discrete=discrete,
            margin=margin,
        )
        if again is not None:
            found, claim = again, claim2
    if found is None:
        return EllipsoidResult(
            "inconclusive",
            f"the solver returned no region (status {claim.status}, problem "
            f"{claim.problem_status}): e.g. unbounded, when the saturated loop is globally "
            "stable",
            claim=claim,
            objective="max (det Q)^(1/n), saturated",
        )
    Q, S, W = found
    worst, _ = _inclusion(Q, W, K, u_bar)
    if worst > 0:
        s = float(1 / worst)
        Q, S, W = s * Q, s * S, s * W
    for _ in range(60):
        Q = 0.5 * (Q + Q.T)
        worst, where = _inclusion(Q, W, K, u_bar)
        if worst <= 1:
            break
        Q, S, W = (X * (1 - 2.0**-45) for X in (Q, S, W))
    i, j = where
    inputs = InputCheck(
        worst <= 1,
        float(worst),
        where,
        f"(G2) holds exactly in rational arithmetic: max (kQ + w) Q⁻¹ (kQ + w)ᵀ / ū² = "
        f"{float(worst):.15g} ≤ 1 (vertex {i + 1}, input {j + 1})"
        if worst <= 1
        else f"(G2) fails: {float(worst):.15g} > 1",
    )
    builder = _sector_builder(S, W, discrete=discrete)
    invariance = verify_certificate(builder, Q, data.terms, data.enclosed)
    ok = inputs.verified and invariance.verified
    msg = (
        f"{'certified' if ok else 'not certified'}: {'(G1d)' if discrete else '(G1)'} under "
        f"{conditions}: "
        f"{invariance.message}; {inputs.message}"
    )
    return EllipsoidResult(
        "certified" if ok else "inconclusive",
        msg,
        Q,
        claim,
        invariance,
        inputs,
        objective="max (det Q)^(1/n), saturated",
    )
