"""Synthesis under actuator limits: vertex gains whose certified region contains given states.

Given initial states x0_1 … x0_p (a box's corners, or the scenarios' x0) around an
equilibrium x_eq with input half-widths ū (:mod:`lpvtool.analysis.actuator`), find
K_i = Y_i Q⁻¹ and Q ≻ 0 with (docs/theory.md, "Certificates under actuator limits"):

- (S1) Σ_{(i,j) ∈ term} (A_i Q − B_i Y_j + (A_i Q − B_i Y_j)ᵀ) ≺ 0 for every term of the
  synthesis conditions (:func:`lpvtool.synth.run.synthesis_conditions`: vertex, Bernstein-
  grouped pairs or all pairs), i.e. (E1) with Y_j = K_j Q;
  On a discrete-time plant (S1d) Σ_{(i,j) ∈ term} [[−Q, A_i Q − B_i Y_j], [·, −Q]] ≺ 0,
  the Stein inequality (E1d) with Y_j = K_j Q (no time scale: it would change the
  condition);
- (S2) [[ū_j², y_{j,i}], [y_{j,i}ᵀ, Q]] ⪰ 0, y_{j,i} the j-th row of Y_i: with y = k Q this
  is k Q kᵀ ≤ ū_j² by a Schur complement, i.e. (E2);
- (S3) [[1 − δ, (x0 − x_eq)ᵀ], [x0 − x_eq, Q]] ⪰ 0 for every x0: x0 ∈ E(Q) with room δ; a
  box is contained when its corners are (E(Q) is convex).

Among these it minimises tr Q̃ (scaled units): the region need only contain the states,
and a bounded objective keeps Q finite when K = 0 would do (an open loop that is itself
quadratically stable). Tarbouriech et al. (2011) state the same LMIs for one LTI
plant; here they hold for the LPV loop with a common Q.

The gains are then proven as ``check`` proves any gains: (E1) under the check's own
conditions on interval data and (E2) in rational arithmetic, on Q rescaled onto the limits
(:func:`lpvtool.lmi.invariant_ellipsoid.certify_region`), and each x0 ∈ E(Q) exactly.  The
SDP sees the model's float vertex data; a model remainder enters only that proof, whose
enclosures are widened by it.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from lpvtool.errors import SolverError, SynthesisInfeasible
from lpvtool.lmi.conic.scaling import choose_scaling
from lpvtool.lmi.conic.solve import SolverClaim, SolverOptions
from lpvtool.lmi.families import LoopData
from lpvtool.lmi.invariant_ellipsoid import (
    DECAY,
    DISCRETE_DECAY,
    EllipsoidResult,
    certify_region,
    ellipsoid_level,
    region_conditions,
    region_problem,
)
from lpvtool.plant.model import LPVModel

__all__ = ["RegionSynthesis", "box_corners", "synthesize_region"]

#: Room δ of (S3): every x0 with ρ ≤ 1 − δ, so that rounding cannot push it out.
ROOM = 1e-6


@dataclass(frozen=True)
class RegionSynthesis:
    """The gains, the certified region (verified), and ρ of every given state in it."""

    K: np.ndarray
    region: EllipsoidResult
    levels: tuple[float, ...]  # √ρ of each x0 in the certified E(Q)
    contains: bool  # every x0 proven in E(Q), and the region certified
    conditions: str
    claim: SolverClaim


def _sdp(
    model: LPVModel, terms: Any, E: np.ndarray, u_bar: np.ndarray, options: SolverOptions
) -> tuple[np.ndarray, np.ndarray, SolverClaim] | str:
    import picos

    from lpvtool.lmi.conic.clarabel import picos_solver_options

    A, B = model.at_vertices("A"), model.at_vertices("B")
    N, n, m = B.shape
    scaling = choose_scaling(
        (LoopData(A[i], np.zeros((n, 0)), np.zeros((0, n)), np.zeros((0, 0))) for i in range(N)),
        enabled=options.scale,
    )
    discrete = not model.domain.is_continuous
    T, c = scaling.T, (1.0 if discrete else scaling.time_scale)  # τ = c t: continuous only
    Ti = np.linalg.inv(T)
    At = [Ti @ A[i] @ T / c for i in range(N)]
    Bt = [Ti @ B[i] / c for i in range(N)]

    def const(x: np.ndarray) -> Any:
        return picos.Constant(np.asarray(x, dtype=float))

    P = picos.Problem()
    Q = picos.SymmetricVariable("Q", n)
    Y = [picos.RealVariable(f"Y{j}", (m, n)) for j in range(N)]
    for term in terms:
        total: Any = None
        for i, j in term:
            Z = const(At[i]) * Q - const(Bt[i]) * Y[j]
            if discrete:  # (S1d): the Stein inequality, −Q once per pair
                edge = -(1 - DISCRETE_DECAY) * Q
                block = picos.block([[edge, Z], [Z.T, edge]])
            else:
                block = Z + Z.T + 2 * DECAY * Q
            total = block if total is None else total + block
        P.add_constraint(total << 0)
    for j, ub in enumerate(u_bar):
        if not np.isfinite(ub):
            continue
        for i in range(N):
            if ub == 0:  # u_eq on its limit: input j may not move, its gains vanish
                P.add_constraint(Y[i][j, :] == 0)
                continue
            P.add_constraint(
                picos.block([[1, Y[i][j, :] / float(ub)], [Y[i][j, :].T / float(ub), Q]]) >> 0
            )
    for e in E:
        et = const((Ti @ e).reshape(n, 1))
        P.add_constraint(picos.block([[1 - ROOM, et.T], [et, Q]]) >> 0)
    P.set_objective("min", picos.trace(Q))
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            solution = P.solve(
                primals=None, duals=False, verbosity=0, **picos_solver_options(options.solver)
            )
    except Exception as exc:  # noqa: BLE001 - any crash of the solver is a SolverError
        raise SolverError(
            f"the solver {options.solver} failed on the synthesis under actuator limits: "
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
        return f"the solver found no gains (status {claim.status}, problem {claim.problem_status})"
    Qs = np.array(Q.value, dtype=float).reshape(n, n)
    Qs = 0.5 * (Qs + Qs.T)
    K = np.stack(
        [np.linalg.solve(Qs, np.array(Yj.value, dtype=float).reshape(m, n).T).T @ Ti for Yj in Y]
    )
    Qo = T @ Qs @ T
    return K, 0.5 * (Qo + Qo.T), claim


def box_corners(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The 2^n corners of a box of states, shape (2^n, n).

    E(Q) is convex, so it contains the box iff it contains them (e.g. the spec's
    ``state_bounds``, or a box around x_eq).
    """
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        raise ValueError("box_corners: expected a bounded box")
    n = len(lower)
    bits = (np.arange(2**n)[:, None] >> np.arange(n)[None, :]) & 1
    return np.where(bits == 1, upper[None, :], lower[None, :])


def synthesize_region(
    model: LPVModel,
    initial_states: np.ndarray,
    *,
    x_eq: np.ndarray,
    u_bar: np.ndarray,
    options: SolverOptions | None = None,
) -> RegionSynthesis:
    """Vertex gains whose certified region under actuator limits contains ``initial_states``.

    ``initial_states`` has shape (p, n); ``x_eq`` shape (n,), or (p, n): one equilibrium
    per state (the region is then one shape E(Q) centred at each; its (E2) at ``u_bar``,
    the smallest room of them, holds around each). ``u_bar`` the half-widths of the inputs
    around the equilibrium input (:func:`lpvtool.analysis.actuator.actuator_check`
    computes them).

    Raises
    ------
    SynthesisInfeasible
        The solver finds no gains (the solver's word: nothing is proven impossible).
    """
    from lpvtool.synth.run import synthesis_conditions

    options = options if options is not None else SolverOptions()
    X = np.atleast_2d(np.asarray(initial_states, dtype=float))
    centres = np.broadcast_to(np.asarray(x_eq, dtype=float), X.shape)
    E = X - centres
    u_bar = np.asarray(u_bar, dtype=float)
    _, qs = synthesis_conditions(model)
    if qs.kind == "not_applicable":
        raise SynthesisInfeasible(f"synthesis under actuator limits: {qs.reason}")
    found = _sdp(model, qs.terms, E, u_bar, options)
    if isinstance(found, str):
        raise SynthesisInfeasible(
            f"synthesis under actuator limits infeasible: {found} ({qs.kind} conditions, "
            f"{len(X)} initial states; the solver's word, not a proof)"
        )
    K, Q, claim = found
    choice = region_conditions(model, K)
    region = certify_region(region_problem(model, K, u_bar, choice), Q, claim)
    levels, inside = [], region.status == "certified"
    for x, c in zip(X, centres, strict=True):
        ef = [Fraction(float(a)) - Fraction(float(b)) for a, b in zip(x, c, strict=True)]
        if region.Q is None:
            levels.append(float("nan"))
            inside = False
            continue
        rho = ellipsoid_level(region.Q, ef) if any(ef) else Fraction(0)
        levels.append(float(rho) ** 0.5)
        inside = inside and rho <= 1
    return RegionSynthesis(
        K, region, tuple(levels), inside, f"{choice.kind} {choice.n_lmis}", claim
    )
