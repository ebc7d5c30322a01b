"""Solve one LMI test with PICOS (Clarabel by default) and verify the answer.

Strict LMIs are solved with a margin: maximise t subject to
Σ F(Q̃; data_ij) ⪯ −t I for every term and Q̃ ⪰ t I, under a normalisation
that keeps t bounded (trace Q̃ ≤ n for the homogeneous Lyapunov test,
trace Q̃ ≤ 10⁶ n for the LQ test; the −γ² I block bounds t in the L2 test).
With the default solver (Clarabel) the problem goes straight to Clarabel, assembled
with numpy (:mod:`lpvtool.lmi.conic.direct`); any other ``--solver`` goes through the
readable PICOS formulation (:func:`picos_problem`), and both hand Clarabel the same
data.  The smallest γ is one SDP, no bisection: γ is a decision variable of the
equivalent form of (23) that is linear in γ (:func:`bounded_real_symmetric`,
a congruence of (23) with Q̂ = γ Q; with γ² as the variable the buck converter's
problem, γ² ≈ 480 against unit blocks, stalls Clarabel).  Every LMI is imposed
⪯ −η I and Q̃ ⪰ η I, so the optimum is strictly feasible and can be verified,
on (23) itself at γ² with Q = Q̂/γ.  The solver's claim and our float64
verification are kept apart.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import Any, Literal

import numpy as np

from lpvtool.errors import UsageError
from lpvtool.lmi.conic.direct import RawSolve, solve_direct
from lpvtool.lmi.conic.problem import LmiProblem, ScaledProblem, as_problem
from lpvtool.lmi.conic.scaling import Scaling, choose_scaling
from lpvtool.lmi.families import Family, LoopData
from lpvtool.lmi.verify import (
    DualCertificate,
    Verification,
    unstable_term,
    verify_certificate,
    verify_lyapunov_dual,
)

__all__ = [
    "MAX_VERIFIABLE_GAMMA",
    "LmiResult",
    "SolverClaim",
    "SolverOptions",
    "picos_problem",
    "short_of_optimal",
    "solve_lmi",
    "solver_gamma_min",
    "sqrt_up",
    "summed_term",
    "validate_solver",
]

Status = Literal["certified", "infeasible", "inconclusive", "not_applicable"]

#: Above this γ, γ² is not representable in float64 (and (23) is not verifiable there).
MAX_VERIFIABLE_GAMMA = 1e150


@dataclass(frozen=True)
class SolverOptions:
    """Solver choice and tolerances; travels explicitly, no global settings.

    Attributes
    ----------
    solver
        PICOS solver name (``clarabel`` by default).
    scale
        Rescale states and time before solving (:mod:`lpvtool.lmi.conic.scaling`).
    max_iterations
        Passed to the solver; None keeps its default.
    gamma_margin
        Margin η imposed on every LMI and on Q when γ is minimised (scaled units).
    gamma_bumps
        Relative increases of γ_min tried when the solver's optimum does not verify.
    infeasible_t
        A best margin t* ≤ this (normalised units; t ≤ 1 for the Lyapunov test,
        t ≤ γ² for the L2 test) means no strict solution of the conditions.
    formulation
        ``"direct"``: Clarabel from the numpy assembly (:mod:`lpvtool.lmi.conic.direct`);
        ``"picos"``: through the PICOS formulation, as every other solver is.
    gamma_form
        The form in which γ_min is solved: ``"schur"``, the Schur complement of eq.
        (23) in P = Q⁻¹ (order n + n_w, linear in γ²; :func:`bounded_real_schur`),
        with ``"symmetric"`` (:func:`bounded_real_symmetric`, linear in γ) tried when
        its answer is not certified; or ``"symmetric"`` alone.
    scaling
        Use this conditioning instead of the one chosen from the data.
    fallback_scaling
        A second conditioning, tried when the first answer is not certified
        (:func:`lpvtool.lmi.conic.settle.solve_settled`). ``run_check`` sets the plant's own
        (open-loop) scaling: with large gains (10⁶ on the synthesised buck converter)
        the closed-loop data balance badly.
    remainder_margins
        Larger margins η tried, in order, when γ_min does not verify on enclosures widened
        by a model's remainder (:func:`lpvtool.lmi.data.remainder_margins`;
        :func:`lpvtool.lmi.conic.settle.solve_settled`); empty for an exact model.
    sample_time
        The discrete plant's Ts: the direct path solves the families with ``delta_form``
        (the Stein inequality, the discrete bounded-real lemma) in δ-operator coordinates
        (:func:`lpvtool.lmi.families.delta_congruence`, an exact congruence); their
        answers are verified on the families' own matrices.  None: as they are.
    direct
        The direct Clarabel path, ``direct(sp, *, margin, max_iterations) -> RawSolve``
        (:func:`lpvtool.lmi.conic.direct.solve_direct`): a seam through which tests stub
        the solver's answer without patching a module.
    """

    solver: str = "clarabel"
    scale: bool = True
    max_iterations: int | None = None
    gamma_margin: float = 1e-7
    gamma_bumps: tuple[float, ...] = (1e-6, 1e-5, 1e-4)
    infeasible_t: float = 1e-7
    formulation: Literal["direct", "picos"] = "direct"
    gamma_form: Literal["schur", "symmetric"] = "schur"
    scaling: Scaling | None = field(default=None, compare=False)
    fallback_scaling: Scaling | None = field(default=None, compare=False)
    remainder_margins: tuple[float, ...] = field(default=(), compare=False, repr=False)
    sample_time: float | None = field(default=None, compare=False, repr=False)
    direct: Callable[..., RawSolve] = field(default=solve_direct, compare=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.solver, str) or not self.solver:
            raise ValueError(f"SolverOptions.solver: expected a solver name, found {self.solver!r}")
        if self.max_iterations is not None and self.max_iterations < 1:
            raise ValueError(
                f"SolverOptions.max_iterations: expected ≥ 1 or None, found {self.max_iterations}"
            )
        for name in ("gamma_margin", "infeasible_t"):
            value = getattr(self, name)
            if not (np.isfinite(value) and 0 < value < 1):
                raise ValueError(f"SolverOptions.{name}: expected 0 < value < 1, found {value!r}")
        bumps = tuple(float(b) for b in self.gamma_bumps)
        if not all(np.isfinite(b) and b > 0 for b in bumps):
            raise ValueError(
                f"SolverOptions.gamma_bumps: expected positive numbers, found {self.gamma_bumps!r}"
            )
        object.__setattr__(self, "gamma_bumps", bumps)
        if self.gamma_form not in ("schur", "symmetric"):
            raise ValueError(
                f"SolverOptions.gamma_form: expected 'schur' or 'symmetric', found "
                f"{self.gamma_form!r}"
            )
        if self.formulation not in ("direct", "picos"):
            raise ValueError(
                f"SolverOptions.formulation: expected 'direct' or 'picos', found "
                f"{self.formulation!r}"
            )


@dataclass(frozen=True)
class SolverClaim:
    """What the solver said, verbatim where possible."""

    solver: str
    status: str
    problem_status: str
    vendor_status: str | None
    objective: float | None
    seconds: float
    message: str | None = None

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "solver": self.solver,
            "status": self.status,
            "problem_status": self.problem_status,
            "vendor_status": self.vendor_status,
            "objective": self.objective,
            "seconds": round(self.seconds, 4),
            "message": self.message,
        }


@dataclass(frozen=True)
class LmiResult:
    """Outcome of one LMI problem: the solver's claim and our verification, apart."""

    status: Status
    message: str
    margin: float | None = None
    Q: np.ndarray | None = None
    gamma: float | None = None
    claim: SolverClaim | None = None
    verification: Verification | None = None
    dual: DualCertificate | None = None


def short_of_optimal(claim: SolverClaim, *, upper_bound: bool) -> str:
    """The note for a verified certificate from a solve that stopped short of optimal.

    The interval verification is the proof, whatever the solver said; its claim stays
    in the result's ``claim``.  With ``upper_bound`` (an optimised γ or β) the verified
    value is a certified upper bound, not claimed to be the optimum.  Empty for
    ``optimal``.
    """
    if claim.status == "optimal":
        return ""
    said = claim.status + (f" ({claim.vendor_status})" if claim.vendor_status else "")
    tail = "; the value is a certified upper bound, not claimed to be the minimum"
    return (
        f" (the solver stopped with {said}, short of optimal; the certificate does not "
        f"rest on its word{tail if upper_bound else ''})"
    )


def validate_solver(name: str) -> None:
    """Refuse an unknown or missing solver; the default path needs Clarabel, not PICOS.

    Raises
    ------
    lpvtool.errors.UsageError
        As :func:`lpvtool.lmi.conic.clarabel.picos_solver_options` does.
    """
    if name == "clarabel":
        try:
            import clarabel  # noqa: F401 - only its presence is checked
        except ImportError:
            pass  # the bridge's message says what to install
        else:
            return
    _solver_options(name)


def _solver_options(name: str) -> dict[str, object]:
    from lpvtool.lmi.conic.clarabel import picos_solver_options

    return picos_solver_options(name)


def _vendor_status(solution: object) -> str | None:
    info = getattr(solution, "info", None) or {}
    for key in ("vendor_status", "vendorStatus", "status", "clarabel_status"):
        if key in info:
            return str(info[key])
    return None


def _lyapunov_dual(
    duals: Sequence[np.ndarray] | None,
    scaling: Scaling,
    terms: Sequence[Sequence[tuple[int, int]]],
    data: object,
) -> DualCertificate | None:
    """Map the solver's duals Z̃_k back (Z = T⁻ᵀ Z̃ T⁻¹) and check them; None if unavailable."""
    if duals is None:
        return None
    Zs = [np.atleast_2d(np.array(d, dtype=float)) for d in duals]
    Tinv = np.linalg.inv(scaling.T)
    return verify_lyapunov_dual([Tinv.T @ z @ Tinv for z in Zs], terms, data)  # type: ignore[arg-type]


def summed_term(
    term: Sequence[tuple[int, int]], data: Mapping[tuple[int, int], LoopData]
) -> LoopData:
    """The data of one term's pairs, summed (float)."""
    parts = [
        np.sum([np.asarray(getattr(data[p], f), dtype=float) for p in term], axis=0)
        for f in LoopData.FIELDS
    ]
    return LoopData(*parts)


def picos_problem(
    sp: ScaledProblem, margin: float = 1e-7
) -> tuple[object, object, object | None, object | None, list[object]]:
    """The readable reference formulation: (problem, Q̃, t, g, LMI constraints), in PICOS.

    Maximise t s.t. Σ F(Q̃; d) ⪯ −t I per term, Q̃ ⪰ t I and the trace normalisation;
    or, for γ_min, minimise γ s.t. Σ F(Q̃; d) ⪯ −η I and Q̃ ⪰ η I.  With ``sp.schur``
    (γ_min only) the variables are P̃ = Q̃⁻¹ (returned in Q̃'s place) and g = γ², and each
    term is the Schur complement of eq. (23) of its summed data
    (:func:`lpvtool.lmi.families.bounded_real_schur`).
    """
    import picos

    from lpvtool.lmi.families import PICOS

    family, terms, sdata, gamma = sp.family, sp.terms, sp.sdata, sp.gamma
    builder = family.solve_form
    n = sp.n
    problem = picos.Problem()
    Qs = picos.SymmetricVariable("Q", n)
    eye_n = picos.Constant(np.eye(n))
    g_var = picos.RealVariable("g") if family.has_gamma and sp.minimise_gamma else None
    g_arg: object = g_var if g_var is not None else (float(gamma) if gamma is not None else None)
    t = picos.RealVariable("t") if not sp.minimise_gamma else None
    constraints = []
    for term in terms:
        F = None
        if sp.schur and g_var is not None and family.schur is not None:
            F = family.schur(PICOS, Qs, summed_term(term, sdata), g=g_var, count=len(term))
        for p in term if F is None else ():
            Fp = builder(PICOS, Qs, sdata[p], Pi=sp.Pi, g=g_arg)
            F = Fp if F is None else F + Fp
        assert F is not None
        eye = picos.Constant(np.eye(F.shape[0]))
        bound = -t * eye if t is not None else -margin * eye
        constraints.append(problem.add_constraint(F << bound))
    if t is not None:
        problem.add_constraint(Qs >> t * eye_n)
        trace = sp.trace_bound
        if trace is not None:
            problem.add_constraint(picos.trace(Qs) <= trace)
        problem.set_objective("max", t)
    else:
        assert g_var is not None
        problem.add_constraint(Qs >> margin * eye_n)
        problem.set_objective("min", g_var)
    return problem, Qs, t, g_var, constraints


def _solve_picos(sp: ScaledProblem, options: SolverOptions) -> RawSolve:
    """Solve the PICOS formulation with ``options.solver`` (any PICOS solver, or Clarabel)."""
    problem, Qs, t, g_var, constraints = picos_problem(sp, margin=options.gamma_margin)
    extra = _solver_options(options.solver)
    if options.max_iterations is not None:
        extra["max_iterations"] = options.max_iterations
    want_duals = sp.family.wants_duals
    start = time.perf_counter()
    try:
        solution = problem.solve(  # type: ignore[attr-defined]
            primals=None, duals=None if want_duals else False, verbosity=0, **extra
        )
    except Exception as exc:  # solver trouble is an answer: inconclusive
        return RawSolve.failed(exc, time.perf_counter() - start)
    seconds = time.perf_counter() - start
    value = problem.value  # type: ignore[attr-defined]
    y_var = g_var if g_var is not None else t
    Q = Qs.value  # type: ignore[attr-defined]
    duals: tuple[np.ndarray, ...] | None = None
    if want_duals:
        try:
            found = [c.dual for c in constraints]  # type: ignore[attr-defined]
        except Exception:  # no duals from this solver
            found = [None]
        if all(d is not None for d in found):
            duals = tuple(np.atleast_2d(np.array(d, dtype=float)) for d in found)
    n = sp.n
    return RawSolve(
        str(solution.claimedStatus),
        str(solution.problemStatus),
        _vendor_status(solution),
        float(value) if value is not None and np.isfinite(value) else None,
        seconds,
        np.array(Q, dtype=float).reshape(n, n) if Q is not None else None,
        float(y_var.value) if y_var is not None and y_var.value is not None else None,  # type: ignore[attr-defined]
        duals,
    )


def _verify_with_bumps(
    builder: Callable[..., Any],
    Q: np.ndarray,
    terms: Sequence[Sequence[tuple[int, int]]],
    check: Any,
    *,
    Pi: np.ndarray | None,
    g: float | None,
    gamma: float | None,
    bumps: Sequence[float],
) -> tuple[Verification, float | None, str]:
    """Verify Q at γ² = g; for γ_min (``gamma`` given) also at γ·(1 + bump) if needed.

    The optimum sits within solver accuracy of the boundary of (23); a γ a hair larger
    leaves the w-block strictly inside.  Returns the verification, the γ² that verified
    and a note saying so.
    """
    verification = verify_certificate(builder, Q, terms, check, Pi=Pi, g=g)
    if gamma is None or verification.verified:
        return verification, g, ""
    for bump in bumps:
        trial = (gamma * (1 + bump)) ** 2
        again = verify_certificate(builder, Q, terms, check, Pi=Pi, g=trial)
        if again.verified:
            note = f" (verified at γ·(1 + {bump:g}); the solver's γ was {gamma:.8g})"
            return again, trial, note
    return verification, g, ""


def _claimed_infeasible(
    family: Family,
    minimise_gamma: bool,
    claim: SolverClaim,
    raw: RawSolve,
    terms: Sequence[Sequence[tuple[int, int]]],
    check: object,
) -> LmiResult:
    """The solver claims the problem infeasible: say so only where that is not disproved.

    The Lyapunov margin problem (max t) is feasible for all data, so a claim that it is
    infeasible is a solver failure, and "infeasible" then needs lpvtool's own proof (an
    LMI matrix with an eigenvalue Re λ > 0 beyond its error bound).  An "Almost"
    infeasibility claim is short of a certificate and settles nothing.  For (22) and
    (23) the result stands only through :mod:`lpvtool.lmi.conic.settle`, which proves it on
    the Lyapunov test those imply, or reports it inconclusive.
    """
    what = "no γ gives a common Q" if minimise_gamma else "the LMIs are infeasible"
    said = f"the solver reports {what} ({raw.vendor_status or claim.status})"
    if family.wants_duals:
        eig_proof = unstable_term(terms, check)  # type: ignore[arg-type]
        if eig_proof is not None:
            return LmiResult("infeasible", f"{said}; {eig_proof}", claim=claim)
        return LmiResult(
            "inconclusive",
            f"{said}, but the margin problem of (11) is feasible for all data, so the "
            "solver failed and nothing is proven",
            claim=claim,
        )
    if (raw.vendor_status or "").startswith("Almost"):
        return LmiResult("inconclusive", f"{said}: short of a certificate", claim=claim)
    return LmiResult("infeasible", said, claim=claim)


def _no_strict_solution(
    family: Family,
    margin: float,
    claim: SolverClaim,
    raw: RawSolve,
    scaling: Scaling,
    terms: Sequence[Sequence[tuple[int, int]]],
    check: object,
    *,
    infeasible_t: float,
    thin: Verification | None,
    Q: np.ndarray,
    gamma: float | None,
) -> LmiResult:
    """The best margin is ≤ ``infeasible_t``: infeasible only with a proof where one is checkable.

    ``thin`` is the verification of the solver's Q when the margin is thin but positive:
    a proof is a proof, and the test is then certified.
    """
    if thin is not None and thin.verified:
        return LmiResult(
            "certified",
            f"{thin.message} (a thin margin: t* = {margin:.3e})"
            + short_of_optimal(claim, upper_bound=False),
            margin=margin,
            Q=Q,
            gamma=gamma,
            claim=claim,
            verification=thin,
        )
    if claim.status != "optimal":
        return LmiResult(
            "inconclusive",
            f"the solver stopped with status {claim.status} and margin {margin:.3e}",
            margin=margin,
            claim=claim,
        )
    lyapunov = family.wants_duals
    dual = _lyapunov_dual(raw.duals, scaling, terms, check) if lyapunov else None
    said = (
        f"no strict solution (solver's word): the best margin is t* = {margin:.3e} "
        f"≤ {infeasible_t:g}"
    )
    eig_proof = unstable_term(terms, check) if lyapunov else None  # type: ignore[arg-type]
    if eig_proof is not None:
        return LmiResult(
            "infeasible", f"{said}; {eig_proof}", margin=margin, claim=claim, dual=dual
        )
    if lyapunov and not (dual is not None and dual.proven):
        # Where infeasibility can be checked, claiming it needs a proof.
        why = dual.message if dual is not None else "the solver returned no duals"
        return LmiResult(
            "inconclusive",
            f"{said}, but infeasibility is not proven: {why}",
            margin=margin,
            claim=claim,
            dual=dual,
        )
    return LmiResult(
        "infeasible",
        said + (f"; {dual.message}" if dual else ""),
        margin=margin,
        claim=claim,
        dual=dual,
    )


def _scaled(
    scaling: Scaling, data: Mapping[tuple[int, int], LoopData], used: Sequence[tuple[int, int]]
) -> dict[tuple[int, int], LoopData]:
    """The scaled data of the pairs used, T⁻¹AT/c, T⁻¹B_w/c, CT, D_w, for all pairs at once.

    T is diagonal with powers of two (``matrix_balance``), so the elementwise form is
    exact and equal, bit for bit, to :meth:`Scaling.data`; any other T takes that path.
    """
    t = np.diag(scaling.T).astype(float)
    if not (np.all(scaling.T == np.diag(t)) and np.all(np.frexp(t)[0] == 0.5)):
        return {p: scaling.data(data[p]) for p in used}
    c = scaling.time_scale
    loops = [data[p] for p in used]
    A = np.stack([d.A for d in loops]) / t[None, :, None] * t[None, None, :] / c
    Bw = np.stack([d.Bw for d in loops]) / t[None, :, None] / c
    C = np.stack([d.C for d in loops]) * t[None, None, :]
    return {p: LoopData(A[k], Bw[k], C[k], loops[k].Dw) for k, p in enumerate(used)}


def _dispatch(sp: ScaledProblem, options: SolverOptions) -> RawSolve:
    """The direct Clarabel path by default, the PICOS formulation for every other solver."""
    if options.solver == "clarabel" and options.formulation == "direct":
        return options.direct(
            sp, margin=options.gamma_margin, max_iterations=options.max_iterations
        )
    return _solve_picos(sp, options)


def _uses_schur(p: LmiProblem, options: SolverOptions) -> bool:
    """γ_min is solved in the Schur complement of eq. (23) (``options.gamma_form``)."""
    return p.family.schur is not None and p.minimise_gamma and options.gamma_form == "schur"


def _from_schur(raw: RawSolve) -> RawSolve:
    """(P̃, γ²) of the Schur complement of eq. (23) as (Q̂ = γ Q̃, γ), the symmetric form's.

    Q̃ = P̃⁻¹ in float64 is only a candidate: it is verified on (23) itself.  No point
    when P̃ is not positive definite or γ² ≤ 0.
    """
    if raw.Q is None or raw.y is None or not raw.y > 0:
        return replace(raw, Q=None, y=None)
    try:
        chol = np.linalg.cholesky(raw.Q)
    except np.linalg.LinAlgError:
        return replace(raw, Q=None, y=None)
    inv = np.linalg.inv(chol)
    Q = inv.T @ inv
    gamma = float(np.sqrt(raw.y))
    return replace(raw, Q=gamma * 0.5 * (Q + Q.T), y=gamma)


def _refused(p: LmiProblem) -> LmiResult | None:
    """Refuse before any work: no γ > 0 (raises), or γ² not representable in float64.

    (How many LMIs a command may impose is decided before it starts, by
    :mod:`lpvtool.pipeline.budget`.)
    """
    if not p.family.has_gamma or p.minimise_gamma:
        return None
    gamma = p.gamma
    if gamma is None or gamma <= 0:
        raise UsageError("the L2 test at a fixed γ needs γ > 0")
    if gamma > MAX_VERIFIABLE_GAMMA:
        return LmiResult(
            "inconclusive",
            f"γ = {gamma:.17g} is too large to verify in float64 (γ² overflows); a "
            "certified γ_min ≤ γ certifies it",
        )
    return None


def sqrt_up(g: float) -> float:
    """The float γ ≥ √g nearest √g, so that γ² ≥ g exactly: a γ verified at γ² = g holds at it.

    (23) at a larger γ is (23) at γ minus a positive semidefinite w-block, so rounding
    the reported γ upwards keeps the certificate.
    """
    root = float(np.sqrt(g))
    if Fraction(root) ** 2 < Fraction(g):
        root = float(np.nextafter(root, np.inf))
    return root


def solve_lmi(
    problem: LmiProblem | Family | str,
    terms: Sequence[Sequence[tuple[int, int]]] | None = None,
    data: Mapping[tuple[int, int], LoopData] | None = None,
    *,
    Pi: np.ndarray | None = None,
    gamma: float | None = None,
    minimise_gamma: bool = False,
    options: SolverOptions,
    enclosure: Mapping[tuple[int, int], LoopData] | None = None,
) -> LmiResult:
    """Solve and verify Σ_{(i,j)∈term} F(Q; data_ij) ≺ 0 for every term.

    ``problem`` is an :class:`~lpvtool.lmi.conic.problem.LmiProblem`, or a registered
    :class:`~lpvtool.lmi.families.Family` (or its name) with ``terms``, ``data`` and the
    rest.  For a family with γ give ``gamma`` (feasibility at that γ) or
    ``minimise_gamma=True``.  ``enclosure``: interval enclosures of the same data, which
    verification uses (:func:`lpvtool.lmi.data.closed_loop_enclosures`); else ``data``
    counts as exact.  γ_min is solved in the Schur complement of eq. (23) first
    (``options.gamma_form``) and, when that answer is not certified, again in the
    symmetric form; either way the certificate is verified on eq. (23) itself.
    """
    p = as_problem(
        problem,
        terms,
        data,
        enclosure=enclosure,
        Pi=Pi,
        gamma=gamma,
        minimise_gamma=minimise_gamma,
    )
    first = _solve_once(p, options)
    if first.status == "certified" or not _uses_schur(p, options):
        return first
    again = replace(options, gamma_form="symmetric")
    second = _solve_once(p, again)
    said = f"in the Schur complement of (23): {first.status}"
    return replace(second, message=f"{second.message} (solved in the symmetric form; {said})")


def solver_gamma_min(problem: LmiProblem, options: SolverOptions) -> float | None:
    """The solver's γ_min of ``problem``, unverified: a claim to compare, never a certificate.

    The same scaling and form as :func:`solve_lmi` (the Schur complement of (23) when the
    family has one), without the verification: for choosing among trial conditions
    (:mod:`lpvtool.analysis.refine`), whose chosen one is then solved and verified by
    :func:`solve_lmi`.  None when the solver returns no optimal γ.
    """
    p = replace(problem, minimise_gamma=True, gamma=None)
    if not p.terms or not p.family.has_gamma:
        return None
    used = sorted({pair for term in p.terms for pair in term})
    scaling = options.scaling or choose_scaling((p.data[q] for q in used), enabled=options.scale)
    if not p.family.time_scalable:
        scaling = Scaling(scaling.T, 1.0)
    schur = _uses_schur(p, options)
    sp = ScaledProblem(p.family, p.terms, _scaled(scaling, p.data, used), None, None, True, schur)
    raw = _dispatch(sp, options)
    if raw.error is not None or raw.status != "optimal" or raw.y is None or not raw.y > 0:
        return None
    return float(np.sqrt(raw.y)) if schur else float(raw.y)


def _solve_once(p: LmiProblem, options: SolverOptions) -> LmiResult:
    """One solve of :func:`solve_lmi` in the form ``options`` names, and its verification."""
    family, terms, check = p.family, p.terms, p.check
    Pi, gamma, minimise_gamma = p.Pi, p.gamma, p.minimise_gamma
    if not terms:
        return LmiResult("not_applicable", "no LMI to solve")
    builder = family.lmi
    refused = _refused(p)
    if refused is not None:
        return refused
    used = sorted({pair for term in terms for pair in term})
    scaling = options.scaling or choose_scaling((p.data[q] for q in used), enabled=options.scale)
    if not family.time_scalable:  # τ = c t changes a discrete-time condition: keep c = 1
        scaling = Scaling(scaling.T, 1.0)
    sdata = _scaled(scaling, p.data, used)
    Pi_s, pi = scaling.lq_weight(Pi) if family.uses_Pi and Pi is not None else (None, 1.0)
    schur = _uses_schur(p, options)
    delta = options.sample_time if family.delta_form and not schur else None
    sp = ScaledProblem(family, terms, sdata, Pi_s, p.fixed_gamma, minimise_gamma, schur, delta)
    raw = _dispatch(sp, options)
    if schur and raw.error is None:
        raw = _from_schur(raw)
    if raw.error is not None:
        claim = SolverClaim(
            options.solver, "failure", "unknown", None, None, raw.seconds, raw.error
        )
        return LmiResult("inconclusive", f"the solver failed: {raw.error}", claim=claim)
    claim = SolverClaim(
        options.solver,
        raw.status,
        raw.problem_status,
        raw.vendor_status,
        raw.objective,
        raw.seconds,
    )
    if raw.problem_status in ("infeasible", "infeasible or unbounded"):
        return _claimed_infeasible(family, minimise_gamma, claim, raw, terms, check)
    if raw.Q is None:
        return LmiResult("inconclusive", "the solver returned no primal solution", claim=claim)

    Q = scaling.unscale_Q(raw.Q, family, pi)
    gamma_val = raw.y if minimise_gamma else gamma
    if family.has_gamma:
        if gamma_val is None or not gamma_val > 0:
            return LmiResult("inconclusive", f"the solver returned γ = {gamma_val}", claim=claim)
        Q = Q / gamma_val  # Q̂ = γ Q in the symmetric form
    g_val = gamma_val**2 if family.has_gamma and gamma_val is not None else None
    margin = raw.y if not minimise_gamma else None
    t_floor = options.infeasible_t * (min(gamma_val, 1.0) if gamma_val else 1.0)
    if margin is not None and margin <= t_floor:
        thin_ok = 0 < margin
        return _no_strict_solution(
            family,
            margin,
            claim,
            raw,
            scaling,
            terms,
            check,
            infeasible_t=options.infeasible_t,
            thin=verify_certificate(builder, Q, terms, check, Pi=Pi, g=g_val) if thin_ok else None,
            Q=Q,
            gamma=sqrt_up(g_val) if g_val is not None and g_val > 0 else None,
        )
    verification, g_val, note = _verify_with_bumps(
        builder,
        Q,
        terms,
        check,
        Pi=Pi,
        g=g_val,
        gamma=gamma_val if minimise_gamma else None,
        bumps=options.gamma_bumps,
    )
    gamma_out = sqrt_up(g_val) if g_val is not None and g_val > 0 else None
    if not verification.verified:
        return LmiResult(
            "inconclusive",
            f"the solver's answer ({claim.status}) does not verify: {verification.message}",
            margin=margin,
            Q=Q,
            gamma=gamma_out,
            claim=claim,
            verification=verification,
        )
    return LmiResult(
        "certified",
        verification.message + note + short_of_optimal(claim, upper_bound=minimise_gamma),
        margin=margin,
        Q=Q,
        gamma=gamma_out,
        claim=claim,
        verification=verification,
    )
