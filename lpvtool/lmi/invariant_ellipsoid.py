"""The largest invariant ellipsoid inside the actuator limits: the certified linear region.

With e = x − x_eq and the closed loop ė = A_cl(θ(t)) e (A_cl = A − B K(θ), K(θ) = Σ α_i K_i,
eqs. 9–10), the ellipsoid E(Q) = {e : eᵀ Q⁻¹ e ≤ 1} is certified by (docs/theory.md,
"Certificates under actuator limits"):

- (E1) invariance: A_cl(θ) Q + Q A_cl(θ)ᵀ ≺ 0 for every θ of the box, through the finite
  LMIs of the run's conditions (vertex, pairwise, all pairs or Bernstein,
  :mod:`lpvtool.lmi.relaxations.conditions`): the LMI of Lemma 3.1, eq. (11), the
  ``closed_loop_qs`` family itself (:data:`lpvtool.lmi.families.LYAPUNOV`). Then
  V(e) = eᵀ Q⁻¹ e decreases along every trajectory for arbitrary θ(t), so every sublevel
  set, E(Q) among them, is invariant, and e → 0.
- (E2) the linear region: k_{j,i} Q k_{j,i}ᵀ ≤ ū_j² for every vertex gain i and input j
  (k_{j,i} the j-th row of K_i), i.e. [[ū_j², k_{j,i} Q], [Q k_{j,i}ᵀ, Q]] ⪰ 0 by a
  Schur complement. k ↦ k Q kᵀ is convex, so K_j(θ) Q K_j(θ)ᵀ ≤ Σ α_i k_{j,i} Q k_{j,i}ᵀ
  ≤ ū_j² at every θ, and max_{e ∈ E(Q)} |K_j(θ) e| = (K_j(θ) Q K_j(θ)ᵀ)^{1/2} ≤ ū_j:
  inside E(Q) the input never leaves u_eq ± ū, so the loop is the linear one.

**Discrete time.** For x[k+1] = A(θ[k]) x[k] + B(θ[k]) u[k] the same region is certified
with (E1) replaced by the Stein inequality in Schur form under the same conditions,

- (E1d) [[−Q, A_cl(θ) Q], [Q A_cl(θ)ᵀ, −Q]] ≺ 0, the ``closed_loop_qs`` family of a discrete
  plant (:data:`lpvtool.lmi.families.STEIN`): its Schur complement and the congruence
  diag(P, P), P = Q⁻¹, give A_clᵀ P A_cl − P ≺ 0, so V(e[k+1]) < V(e[k]) for every
  sequence θ[k] of the box, E(Q) is invariant and e[k] → 0.

(E2) is unchanged: it is a property of the gains and of Q alone.  A model with a remainder
(``discretize:``) is handled as the discrete families handle it: the enclosures of the
closed-loop data are widened by the remainder (:func:`lpvtool.lmi.data.remainder_widening`),
so (E1d) is proven for every plant within it, and (E2) does not involve the plant.

This is the linear-region ellipsoid of Tarbouriech, Garcia, Gomes da Silva and Queinnec,
*Stability and Stabilization of Linear Systems with Saturating Actuators* (2011)
(E(P) ⊂ L(K, u₀) ⇔ K_(j) P⁻¹ K_(j)ᵀ ≤ u₀,(j)²), and of Hu and Lin, *Control Systems with
Actuator Saturation* (2001) (invariant ellipsoids inside the linear region), here for an
LPV gain and a common Q.

**Size.** The solver maximises (det Q)^{1/n}, i.e. log det Q: the volume of E(Q) is
V_n (det Q)^{1/2}, and det is the one size measure invariant (up to a constant factor)
under a change of units x = T x̃, so the answer does not depend on whether a state is
in volts or millivolts. tr Q, the alternative, is linear but unit-dependent, and
maximising it tends to flat ellipsoids (long in one cheap direction, thin in the others).

**What is proven, and how.** The solver's claim and our verification are separate
fields. Because (E1) is homogeneous in Q, the returned Q is rescaled exactly onto the
input limits: s = min_{i,j} ū_j² / (k_{j,i} Q k_{j,i}ᵀ), computed in rational arithmetic
on the float data (Fraction), Q ← s Q rounded, and (E2) re-checked exactly on that Q (it
is then tight up to rounding). (E1) is then proven on interval enclosures of the
original data by :func:`lpvtool.lmi.verify.verify_certificate`, like every other
certificate. Nothing is certified on the solver's word.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Literal

import numpy as np

from lpvtool.errors import SolverError
from lpvtool.lmi.conic.scaling import choose_scaling
from lpvtool.lmi.conic.solve import SolverClaim, SolverOptions
from lpvtool.lmi.data import closed_loop_enclosures, midpoints, remainder_margins
from lpvtool.lmi.families import LYAPUNOV, Family, LoopData, stability
from lpvtool.lmi.relaxations.bernstein import bernstein_data
from lpvtool.lmi.relaxations.conditions import ConditionChoice, choose_conditions
from lpvtool.lmi.verify import Verification, verify_certificate
from lpvtool.numerics.arrays import readonly
from lpvtool.plant.model import LPVModel
from lpvtool.spec.types import ConditionRequest

__all__ = [
    "DISCRETE_THEOREM",
    "THEOREM",
    "EllipsoidProblem",
    "EllipsoidResult",
    "InputCheck",
    "certify_region",
    "ellipsoid_level",
    "input_margin",
    "largest_invariant_ellipsoid",
    "region_conditions",
    "region_problem",
]

THEOREM = (
    "invariant ellipsoid in the linear region (Tarbouriech et al. 2011; Hu & Lin 2001): "
    "(E1) Lemma 3.1 eq. (11) under the run's conditions, (E2) k_{j,i} Q k_{j,i}ᵀ ≤ ū_j²"
)
#: The same on a discrete-time plant: (E1d), the Stein inequality, in place of eq. (11).
DISCRETE_THEOREM = (
    "invariant ellipsoid in the linear region, discrete time (Tarbouriech et al. 2011; "
    "Hu & Lin 2001): (E1d) the Stein inequality [[−Q, A_cl Q], [Q A_clᵀ, −Q]] ≺ 0 under the "
    "run's conditions, (E2) k_{j,i} Q k_{j,i}ᵀ ≤ ū_j²"
)
#: Decay margin of (E1) in the solver's time units: Ã Q̃ + Q̃ Ãᵀ ⪯ −2·DECAY·Q̃ (scale-free).
DECAY = 1e-7
#: Contraction margin of (E1d) for the solver: Aᵀ P A ⪯ (1 − DISCRETE_DECAY)² P (scale-free).
DISCRETE_DECAY = 1e-6
#: Room of a start that the region must contain: eᵀ Q⁻¹ e ≤ 1 − STARTS_ROOM (rounding).
STARTS_ROOM = 1e-6
#: Relative shrink of ū: the loader's float may round a decimal bound up by half an ulp.
BOUND_SHRINK = 2.0**-50

EllipsoidStatus = Literal["certified", "inconclusive", "not_applicable"]


@dataclass(frozen=True, eq=False)
class EllipsoidProblem:
    """The data of (E1)–(E2): the invariance LMIs and the vertex gains with their limits.

    ``terms`` and ``data``/``enclosure`` are those of the ``closed_loop_qs`` test (pairs
    (i, j) or Bernstein coefficients (k, k)); ``K`` has shape (N, m, n); ``u_bar`` (m,)
    the half-widths ū_j ≥ 0 (inf: no limit on u_j).  ``family`` is the invariance LMI:
    :data:`~lpvtool.lmi.families.LYAPUNOV` (E1) or :data:`~lpvtool.lmi.families.STEIN` (E1d).
    """

    terms: tuple[tuple[tuple[int, int], ...], ...]
    data: Mapping[tuple[int, int], LoopData]
    enclosure: Mapping[tuple[int, int], LoopData]
    K: np.ndarray
    u_bar: np.ndarray
    conditions: str
    family: Family = LYAPUNOV
    #: Larger solver margins to retry (E1d) with when a remainder defeats the first proof.
    margins: tuple[float, ...] = ()
    #: Deviations e = x0 − x_eq the region must contain (rows), or None: the largest region.
    starts: np.ndarray | None = None

    def __post_init__(self) -> None:
        K = readonly(np.asarray(self.K, dtype=float))
        u_bar = readonly(np.asarray(self.u_bar, dtype=float).ravel())
        if K.ndim != 3 or u_bar.shape != (K.shape[1],):
            raise ValueError(
                f"EllipsoidProblem: expected K of shape (N, m, n) and m half-widths, found "
                f"{K.shape} and {u_bar.shape}"
            )
        if np.any(np.isnan(u_bar)) or np.any(u_bar < 0):
            raise ValueError(f"EllipsoidProblem: expected half-widths ≥ 0, found {u_bar}")
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "u_bar", u_bar)


@dataclass(frozen=True)
class InputCheck:
    """(E2) checked in rational arithmetic: the worst k Q kᵀ / ū² (≤ 1 proves it)."""

    verified: bool
    worst_ratio: float
    worst: tuple[int, int]  # (vertex i, input j)
    message: str

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "verified": self.verified,
            "worst_ratio": self.worst_ratio,
            "worst_vertex": self.worst[0] + 1,
            "worst_input": self.worst[1] + 1,
            "message": self.message,
        }


@dataclass(frozen=True)
class EllipsoidResult:
    """The certified region E(Q): status, Q, the solver's claim, and our two checks."""

    status: EllipsoidStatus
    message: str
    Q: np.ndarray | None = None
    claim: SolverClaim | None = None
    invariance: Verification | None = None
    inputs: InputCheck | None = None
    objective: str = "max (det Q)^(1/n)"

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form (Q in the original coordinates, as solved and rescaled)."""
        return {
            "status": self.status,
            "message": self.message,
            "objective": self.objective,
            "Q": None if self.Q is None else self.Q.tolist(),
            "solver_claim": None if self.claim is None else _claim_dict(self.claim),
            "verification": {
                "invariance": None if self.invariance is None else self.invariance.as_dict(),
                "input_limits": None if self.inputs is None else self.inputs.as_dict(),
            },
        }


def _claim_dict(claim: SolverClaim) -> dict[str, object]:
    return {
        "solver": claim.solver,
        "status": claim.status,
        "problem_status": claim.problem_status,
        "vendor_status": claim.vendor_status,
        "objective": claim.objective,
    }


def _fractions(M: np.ndarray) -> list[list[Fraction]]:
    return [[Fraction(float(v)) for v in row] for row in np.atleast_2d(M)]


def input_margin(
    Q: np.ndarray, K: np.ndarray, u_bar: np.ndarray
) -> tuple[Fraction, tuple[int, int]]:
    """The largest, over (i, j), of k_{j,i} Q k_{j,i}ᵀ / ū_j², exactly (Fraction), and its (i, j).

    Q, K and ū are taken as the floats they are; ū_j = inf imposes nothing. Returns 0
    (and (0, 0)) when no input is limited.
    """
    Qf = _fractions(Q)
    n = len(Qf)
    worst, where = Fraction(0), (0, 0)
    for j, ub in enumerate(u_bar):
        if not np.isfinite(ub):
            continue
        u2 = Fraction(float(ub)) ** 2
        for i in range(K.shape[0]):
            k = [Fraction(float(v)) for v in K[i, j]]
            Qk = [sum((Qf[r][c] * k[c] for c in range(n)), Fraction(0)) for r in range(n)]
            r_ij = sum((k[r] * Qk[r] for r in range(n)), Fraction(0))
            ratio = r_ij / u2 if u2 > 0 else (Fraction(0) if r_ij == 0 else Fraction(10**300))
            if ratio > worst:
                worst, where = ratio, (i, j)
    return worst, where


def _onto_limits(
    Q: np.ndarray, K: np.ndarray, u_bar: np.ndarray
) -> tuple[np.ndarray, InputCheck] | None:
    """Q scaled so that (E2) is tight, and its exact check; None if no input bounds Q."""
    worst, where = input_margin(Q, K, u_bar)
    if worst == 0:
        return None
    s = 1 / worst
    Qs = float(s) * Q
    for _ in range(60):  # the product rounds: shrink until (E2) holds exactly
        worst, where = input_margin(Qs, K, u_bar)
        if worst <= 1:
            break
        Qs = Qs * (1 - 2.0**-45)
    ok = worst <= 1
    i, j = where
    msg = (
        f"(E2) holds exactly in rational arithmetic: max k_(j,i) Q k_(j,i)ᵀ / ū_j² = "
        f"{float(worst):.15g} ≤ 1 (vertex {i + 1}, input {j + 1})"
        if ok
        else f"(E2) fails: k Q kᵀ / ū² = {float(worst):.15g} > 1 at vertex {i + 1}, input {j + 1}"
    )
    return 0.5 * (Qs + Qs.T), InputCheck(ok, float(worst), where, msg)


def _solve(
    problem: EllipsoidProblem, options: SolverOptions, margin: float = DISCRETE_DECAY
) -> tuple[np.ndarray | None, SolverClaim]:
    """Maximise (det Q̃)^{1/n} s.t. (E1) with a decay margin and (E2), on scaled data (PICOS)."""
    import picos

    from lpvtool.lmi.conic.clarabel import picos_solver_options

    pairs = [p for term in problem.terms for p in term]
    scaling = choose_scaling((problem.data[p] for p in dict.fromkeys(pairs)), enabled=options.scale)
    T = scaling.T
    c = scaling.time_scale if problem.family.time_scalable else 1.0  # τ = c t: continuous only
    Ti = np.linalg.inv(T)
    n = T.shape[0]

    def const(x: np.ndarray) -> Any:
        return picos.Constant(np.asarray(x, dtype=float))

    P = picos.Problem()
    Q = picos.SymmetricVariable("Q", n)
    for term in problem.terms:
        S = np.sum([Ti @ np.asarray(problem.data[p].A, dtype=float) @ T / c for p in term], axis=0)
        SQ = const(S) * Q
        if problem.family.time_scalable:
            P.add_constraint(SQ + SQ.T + 2 * DECAY * len(term) * Q << 0)
        else:  # (E1d) summed over the term, −Q once per pair, contracted by 1 − margin
            edge = -(1 - margin) * len(term) * Q
            P.add_constraint(picos.block([[edge, SQ], [SQ.T, edge]]) << 0)
    for j, ub in enumerate(problem.u_bar):
        if not np.isfinite(ub):
            continue
        for i in range(problem.K.shape[0]):
            w = const((problem.K[i, j] @ T / ub).reshape(1, n))
            P.add_constraint(picos.block([[1, w * Q], [Q * w.T, Q]]) >> 0)
    for e in () if problem.starts is None else problem.starts:  # eᵀ Q⁻¹ e ≤ 1 − STARTS_ROOM
        et = const((Ti @ np.asarray(e, dtype=float)).reshape(n, 1))
        P.add_constraint(picos.block([[1 - STARTS_ROOM, et.T], [et, Q]]) >> 0)
    # (det Q)^{1/n} = geometric mean of diag(Z), Z lower triangular with [[Q, Z], [Zᵀ, diag Z]] ⪰ 0
    Z = picos.RealVariable("Z", (n, n))
    for r in range(n):
        for col in range(r + 1, n):
            P.add_constraint(Z[r, col] == 0)
    d = picos.maindiag(Z)
    P.add_constraint(picos.block([[Q, Z], [Z.T, picos.diag(d)]]) >> 0)
    t = picos.RealVariable("t")
    P.add_constraint(t <= picos.GeometricMean(d))
    P.set_objective("max", t)
    extra = picos_solver_options(options.solver)
    if options.max_iterations is not None:
        extra["max_iterations"] = options.max_iterations
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():  # PICOS's geometric-mean reformulation warns of itself
            warnings.simplefilter("ignore", DeprecationWarning)
            solution = P.solve(primals=None, duals=False, verbosity=0, **extra)
    except Exception as exc:  # noqa: BLE001 - any crash of the solver is a SolverError
        raise SolverError(
            f"the solver {options.solver} failed on the invariant-ellipsoid SDP: "
            f"{type(exc).__name__}: {exc}; try another --solver"
        ) from exc
    value = P.value
    claim = SolverClaim(
        options.solver,
        str(solution.claimedStatus),
        str(solution.problemStatus),
        None,
        float(value) if value is not None and np.isfinite(value) else None,
        time.perf_counter() - start,
    )
    if Q.value is None or str(solution.problemStatus) != "feasible":
        return None, claim
    Qs = np.array(Q.value, dtype=float).reshape(n, n)
    Qo = T @ (0.5 * (Qs + Qs.T)) @ T
    return 0.5 * (Qo + Qo.T), claim


def largest_invariant_ellipsoid(
    problem: EllipsoidProblem, options: SolverOptions | None = None
) -> EllipsoidResult:
    """Solve and verify (E1)–(E2); see the module docstring for what a certificate proves."""
    options = options if options is not None else SolverOptions()
    u_bar = problem.u_bar * (1 - BOUND_SHRINK)
    if not problem.terms:
        return EllipsoidResult(
            "not_applicable", f"no finite LMI test applies ({problem.conditions})"
        )
    limited = np.isfinite(u_bar)
    if not np.any(limited):
        return EllipsoidResult("not_applicable", "no input is limited: every ū_j is infinite")
    if np.any(u_bar[limited] == 0):
        j = int(np.flatnonzero(limited & (u_bar == 0))[0])
        return EllipsoidResult(
            "not_applicable",
            f"the equilibrium input {j + 1} lies on its limit (ū = 0): the region is the "
            "equilibrium alone",
        )
    result: EllipsoidResult | None = None
    for margin in (DISCRETE_DECAY, *problem.margins):  # a remainder may need a wider margin
        Q, claim = _solve(problem, options, margin)
        if Q is None:
            if result is None:
                result = EllipsoidResult(
                    "inconclusive",
                    f"the solver returned no region (status {claim.status}, problem "
                    f"{claim.problem_status}): the closed loop may have no common Lyapunov "
                    "matrix under these conditions, or the gains vanish in some direction "
                    "(an unbounded region)",
                    claim=claim,
                )
            break
        result = certify_region(problem, Q, claim)
        if result.status == "certified":
            break
    assert result is not None
    return result


def certify_region(
    problem: EllipsoidProblem, Q: np.ndarray, claim: SolverClaim | None = None
) -> EllipsoidResult:
    """Prove (E1)–(E2) for ``Q`` (original coordinates), rescaled exactly onto the limits.

    The rescaling s Q (s from rational arithmetic) makes (E2) tight; (E1) is homogeneous
    in Q, so it is proven on the rescaled Q, on interval enclosures of the data. With no
    limited input that any gain bounds, Q is kept as it is and (E2) holds trivially.
    """
    u_bar = problem.u_bar * (1 - BOUND_SHRINK)
    onto = _onto_limits(Q, problem.K, u_bar)
    if onto is None:
        Qc = 0.5 * (Q + Q.T)
        inputs = InputCheck(True, 0.0, (0, 0), "(E2) holds trivially: the limited gains vanish")
    else:
        Qc, inputs = onto
    invariance = verify_certificate(problem.family.lmi, Qc, problem.terms, problem.enclosure)
    ok = inputs.verified and invariance.verified
    status: EllipsoidStatus = "certified" if ok else "inconclusive"
    head = "certified" if ok else "not certified"
    e1 = "(E1)" if problem.family.time_scalable else "(E1d)"
    msg = f"{head}: {e1} under {problem.conditions}: {invariance.message}; {inputs.message}"
    return EllipsoidResult(status, msg, Qc, claim, invariance, inputs)


def ellipsoid_level(Q: np.ndarray, e: Sequence[Fraction]) -> Fraction:
    """eᵀ Q⁻¹ e in rational arithmetic (Gaussian elimination on Q's floats as rationals)."""
    n = Q.shape[0]
    M = [[Fraction(float(Q[r, c])) for c in range(n)] + [e[r]] for r in range(n)]
    for k in range(n):
        p = next(r for r in range(k, n) if M[r][k] != 0)
        M[k], M[p] = M[p], M[k]
        for r in range(k + 1, n):
            f = M[r][k] / M[k][k]
            if f:
                M[r] = [a - f * b for a, b in zip(M[r], M[k], strict=True)]
    y = [Fraction(0)] * n
    for k in range(n - 1, -1, -1):
        y[k] = (M[k][n] - sum((M[k][c] * y[c] for c in range(k + 1, n)), Fraction(0))) / M[k][k]
    return sum((e[r] * y[r] for r in range(n)), Fraction(0))


def region_conditions(
    model: LPVModel, K: np.ndarray, *, request: ConditionRequest = "auto", elevate: Any = 0
) -> ConditionChoice:
    """The conditions of (E1) or (E1d): those of the ``closed_loop_qs`` test of the run."""
    family = stability(model.domain)
    return choose_conditions(
        model,
        K,
        matrices=family.matrices,
        gain_matrices=family.gain_matrices,
        request=request,
        elevate=elevate,
    )


def region_problem(
    model: LPVModel, K: np.ndarray, u_bar: np.ndarray, choice: ConditionChoice
) -> EllipsoidProblem:
    """(E1)–(E2) for the gains K under ``choice``, with the float data and the enclosures.

    The invariance LMI is the stability family of the model's time domain (eq. 11, or the
    Stein inequality); the enclosures are widened by the model's remainder, if it has one.
    """
    if choice.kind == "bernstein":
        data, enclosure = bernstein_data(model, K, [choice])[choice.coordinates.matrices]
    else:
        enclosure = closed_loop_enclosures(model, K)
        data = midpoints(enclosure)
    return EllipsoidProblem(
        tuple(tuple(t) for t in choice.terms),
        data,
        enclosure,
        K,
        u_bar,
        f"{choice.kind} conditions ({choice.n_lmis} LMIs): {choice.reason}",
        stability(model.domain),
        remainder_margins(model, K) if not model.domain.is_continuous else (),
    )
