"""Run the LMI tests of the paper on a designed LPV controller → :class:`CheckResult`.

Tests, with the names used in reports:

- ``open_loop_qs`` — Theorem 2.1, eq. (3) (Remark 2.1.1 in the rational case).
- ``closed_loop_qs`` — Lemma 3.1, eq. (11), under the conditions of
  :mod:`lpvtool.lmi.relaxations.conditions` (vertex where exact, else by default the Bernstein
  relaxation of :mod:`lpvtool.lmi.relaxations.bernstein`; pairwise or all pairs on request).
- ``lq_cost`` — Theorem 3.2, eq. (22), with Π, same choice of conditions.
- ``l2_gain`` — Theorem 3.2, eq. (23): feasibility at the requested γ, and
  always the smallest certified γ (γ² a decision variable, one SDP).
- ``*.paper_vertex`` — the paper's own vertex test of each, labelled as such;
  it is a proof only when the chosen conditions are ``vertex``.
- ``central_point`` — Lemma 3.1 eq. (12) and Theorem 3.2 eqs. (24)–(25), each
  under the hypotheses the paper states (B, D θ-free, plant multi-affine); it
  concerns θ frozen at the centre of the box only.

Each test is computed in stages — the LMI solve (:mod:`lpvtool.lmi.conic.settle`), the
grid checks of its certificate (:mod:`lpvtool.analysis.grid`), the frozen-θ comparison — and
its :class:`TestResult` is then built once from them, by :func:`_decide`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from lpvtool.analysis.central import central_point
from lpvtool.analysis.frozen_peak import frozen_peak
from lpvtool.analysis.grid import (
    FrozenAnalysis,
    FrozenHinf,
    GridCheck,
    GridData,
    check_on_grid,
    frozen_analysis,
    frozen_hinf,
    grid_data,
)
from lpvtool.analysis.refine import Refinement, annotate, kept_solve, refine_test
from lpvtool.analysis.refutations import Refutations, find_refutations
from lpvtool.analysis.results import (
    CheckOptions,
    CheckResult,
    Conservatism,
    Role,
    TestResult,
    TestStatus,
    TruePlant,
    Verdict,
)
from lpvtool.analysis.witness import Witnesses, witness_for
from lpvtool.design import VertexGains
from lpvtool.lmi.conic.problem import LmiProblem
from lpvtool.lmi.conic.scaling import Scaling, choose_scaling
from lpvtool.lmi.conic.settle import LyapunovMemo, certify_at_gamma, solve_settled
from lpvtool.lmi.conic.solve import LmiResult, SolverOptions
from lpvtool.lmi.data import (
    closed_loop_data,
    closed_loop_enclosures,
    midpoints,
    remainder_margins,
)
from lpvtool.lmi.families import Family, LoopData, checked, stability
from lpvtool.lmi.relaxations.cells import coefficient_data
from lpvtool.lmi.relaxations.conditions import ConditionChoice, Hypothesis, choose_conditions
from lpvtool.numerics.rounding import bound_text
from lpvtool.plant.model import LPVModel
from lpvtool.progress import ProgressHook, notify

if TYPE_CHECKING:
    pass

__all__ = ["closed_loop_data", "closed_loop_enclosures", "run_check", "verdict_of"]


#: What a test is about: the plant, the closed loop (counted in the verdict), the
#: paper's vertex test (reported), the central point (reported).
def _coordinates_text(model: LPVModel, choice: ConditionChoice) -> dict[str, object]:
    """Which parameters the controller is scheduled on, and the plant's exact coordinates."""
    plant = {
        "alpha": "α of eq. (8), the controller's own",
        "beta": "β_i = α_i d_i / Σ α_j d_j (Remark 2.1.1), not the controller's α",
        "polynomial": "none: a polynomial in θ, enclosed by its Bernstein coefficients",
        "none": "none: not multi-affine or rational multi-affine",
    }[choice.coordinates.kind]
    return {
        "controller": list(model.parameter_names),
        "controller_weights": "α(ξ) of eq. (8) over the box of these parameters",
        "plant_exact": plant,
    }


@dataclass(frozen=True)
class _Plan:
    """One LMI test to run: what it is, before anything is solved."""

    name: str
    theorem: str
    role: Role
    family: Family
    choice: ConditionChoice
    hypotheses: tuple[Hypothesis, ...]
    proof: bool = True


@dataclass(frozen=True)
class _Solved:
    """Stage 1: the settled LMI results of a test and its message."""

    res: LmiResult | None
    gmin: LmiResult | None
    gamma: float | None
    message: str
    fixed_gamma: bool = False  # γ was given: the test is "‖z‖₂ < γ‖w‖₂ at this γ"
    unsupported: bool = False  # the family has no proof in the plant's time domain


@dataclass(frozen=True)
class _GridStage:
    """Stage 2: the grid checks of a test's certificates, and the frozen-θ facts."""

    frozen: FrozenAnalysis | None = None
    hinf: FrozenHinf | None = None
    grid: GridCheck | None = None
    grid_gamma_min: GridCheck | None = None
    refutations: Refutations = field(default_factory=Refutations)


def _gamma_text(
    gamma: float,
    other: float | None = None,
    *,
    exact: bool = True,
    toward: Literal["down", "up"] | None = None,
) -> str:
    """γ with the fewest digits (at least 6) that differ from ``other``'s.

    ``exact``: also enough digits to give γ back exactly (a γ the user typed);
    ``toward``: a bound, rounded down (a lower bound) or up (an upper bound) at those
    digits, so that the text is still a bound (:func:`lpvtool.numerics.rounding.bound_text`).
    """
    for digits in range(6, 18):
        text = f"{gamma:.{digits}g}"
        if (not exact or float(text) == gamma) and (other is None or text != f"{other:.{digits}g}"):
            return bound_text(gamma, digits, toward)
    return f"{gamma:.17g}"


def _solve(
    plan: _Plan,
    data: Mapping[tuple[int, int], LoopData],
    enclosure: Mapping[tuple[int, int], LoopData],
    options: CheckOptions,
    Pi: np.ndarray,
    memo: LyapunovMemo | None = None,
    terms: Sequence[Sequence[tuple[int, int]]] | None = None,
    known_gmin: LmiResult | None = None,
) -> _Solved:
    """Stage 1: solve the plan's LMIs (and γ_min for eq. 23), settled through eq. (11).

    ``memo`` is the run's: the Lyapunov test (11) of the same terms and data, which
    (22), γ_min and (23) settle through, is solved once.  ``terms``: the LMIs, if not
    the plan's (a refinement's cells); ``known_gmin``: their certified γ_min, already
    solved and verified on these terms and enclosures (a refinement's), not solved again.
    """
    if plan.choice.kind == "not_applicable":
        return _Solved(None, None, None, f"no finite LMI test applies: {plan.choice.reason}")
    terms = plan.choice.terms if terms is None else terms
    if any(p not in data for term in terms for p in term):  # e.g. vertex pairs for Bernstein
        raise AssertionError(f"{plan.name}: the data do not match its {plan.choice.kind} LMIs")
    problem = LmiProblem(plan.family, tuple(tuple(t) for t in terms), data, enclosure)
    solver = options.solver
    if not plan.family.has_gamma:
        res = solve_settled(problem.replace(Pi=Pi), options=solver, memo=memo)
        return _Solved(res, None, None, res.message)
    gmin = (
        known_gmin
        if known_gmin is not None
        else solve_settled(problem.replace(minimise_gamma=True), options=solver, memo=memo)
    )
    certified_gamma = gmin.gamma if gmin.status == "certified" else None
    gamma = options.gamma
    if gamma is None:
        msg = (
            f"smallest certified γ = {certified_gamma:.6g}: {gmin.message}"
            if certified_gamma is not None
            else gmin.message
        )
        return _Solved(gmin, gmin, gmin.gamma, msg)
    # A certified γ_min ≤ γ certifies γ: no second solve near the boundary.
    at_gamma = problem.replace(gamma=gamma)
    shortcut = certify_at_gamma(gmin, at_gamma)
    res = shortcut if shortcut is not None else solve_settled(at_gamma, options=solver, memo=memo)
    msg = f"at γ = {_gamma_text(gamma, certified_gamma)}: {res.message}"
    if certified_gamma is not None:
        msg += f"; smallest certified γ = {_gamma_text(certified_gamma, gamma, exact=False)}"
    return _Solved(res, gmin, gamma, msg, fixed_gamma=True)


def _unsupported(plan: _Plan, model: LPVModel, options: CheckOptions) -> _Solved:
    """Stage 1 of a family with no proof in the plant's time domain: inconclusive, unsolved.

    A requested γ is still the test's, so that a frozen refutation can disprove it.
    """
    gamma = options.gamma if plan.family.has_gamma else None
    message = (
        f"not tested: the {plan.name} LMI test ({plan.theorem}) is a "
        f"{'/'.join(plan.family.domain)}-time proof and this plant is "
        f"{model.domain.describe()}; nothing is certified by it"
    )
    return _Solved(None, None, gamma, message, gamma is not None, unsupported=True)


def _solve_in_domain(
    plan: _Plan,
    data: Mapping[tuple[int, int], LoopData],
    enclosure: Mapping[tuple[int, int], LoopData],
    *,
    model: LPVModel,
    options: CheckOptions,
    Pi: np.ndarray,
    memo: LyapunovMemo,
) -> _Solved:
    """:func:`_solve`, or :func:`_unsupported` when the family has no proof in the domain."""
    if model.domain.kind not in plan.family.domain:
        return _unsupported(plan, model, options)
    return _solve(plan, data, enclosure, options, Pi, memo)


def _grid_stage(
    plan: _Plan,
    solved: _Solved,
    plant: LPVModel,
    g: GridData,
    frozen: FrozenAnalysis,
    hinf: FrozenHinf | None,
    Pi: np.ndarray,
    refutations: Refutations,
) -> _GridStage:
    """Stage 2: evaluate the returned certificates on the true closed loop over the grid."""
    if plan.role not in ("closed_loop", "paper"):
        return _GridStage()
    grid = grid_gmin = None
    res, gmin = solved.res, solved.gmin
    if (
        res is not None
        and res.Q is not None
        and _status_of(res, plan.proof) in ("certified", "vertex_only")
    ):
        gamma = res.gamma if plan.family.has_gamma else None
        grid = check_on_grid(plant, g, plan.family, res.Q, Pi=Pi, gamma=gamma)
    if plan.family.has_gamma and gmin is not None and gmin.Q is not None:
        if gmin.status == "certified":
            grid_gmin = check_on_grid(plant, g, plan.family, gmin.Q, Pi=Pi, gamma=gmin.gamma)
    return _GridStage(frozen, hinf, grid, grid_gmin, refutations)


def _status_of(result: LmiResult, proof: bool) -> TestStatus:
    if result.status == "certified":
        return "certified" if proof else "vertex_only"
    if result.status == "infeasible":
        return "conditions_infeasible"
    return result.status


def _conditions_text(plan: _Plan, message: str) -> str:
    """What an infeasible LMI test proves: something about the conditions only."""
    about = "the plant" if plan.role == "plant" else "the closed loop"
    return (
        f"conditions infeasible: the {plan.choice.kind} LMI conditions of this test have no "
        f"solution; they are sufficient, not necessary, so this does not show that {about} "
        f"fails the property ({message})"
    )


def _frozen_text(
    plan: _Plan, status: TestStatus, message: str, frozen: FrozenAnalysis, ref: Refutations
) -> tuple[TestStatus, str]:
    """Stage 3a: what the frozen-θ grid (and its interval re-evaluation) adds to a test."""
    where = _theta_text(frozen.at)
    proof = ref.frozen
    if frozen.unstable and proof is not None and proof.proven:
        note = (
            f"refuted: the frozen closed loop A(θ) − B(θ)K(θ) at ({_theta_text(proof.at)}) is "
            f"unstable ({proof.measure_text()} in float64; proven on interval "
            f"enclosures of the plant and controller: {proof.how}), so no LPV certificate can "
            "exist"
        )
        if plan.family.has_gamma:
            note += (
                " (the property of (23) is internal stability together with ‖z‖₂ < γ‖w‖₂; "
                "the frozen input–output gain may still be finite if the unstable mode is "
                "hidden from w and z)"
            )
        if status == "certified":
            return "inconclusive", f"BUG: certified, but {note}. {message}"
        return "refuted", f"{note}; the LMI test: {message}"
    if frozen.unstable:
        found = f"{proof.measure_text()}; {proof.how}" if proof is not None else "not evaluated"
        return status, (
            f"{message}; the float64 grid shows the frozen closed loop unstable at ({where}) "
            f"({frozen.measure_text()}), but the interval evaluation there does "
            f"not confirm it ({found}): this is not a refutation"
        )
    if not frozen.stable:
        return status, (
            f"{message}; the frozen closed loop is only marginally stable at ({where}): "
            f"{frozen.measure_text()} lies within the eigenvalue error bound "
            f"±{frozen.error_bound:.2g} of the float64 grid evaluation, so the grid alone does "
            f"not decide its sign there{' (the certificate does)' * (status == 'certified')}"
        )
    return status, message


def _decide(
    plan: _Plan, solved: _Solved, stage: _GridStage
) -> tuple[TestStatus, str, LmiResult | None]:
    """The final status, message and γ_min result of a test, from all of its stages."""
    res, gmin = solved.res, solved.gmin
    status: TestStatus = (
        "inconclusive"
        if solved.unsupported
        else "not_applicable"
        if res is None
        else _status_of(res, plan.proof)
    )
    message = solved.message
    if status == "conditions_infeasible":
        message = _conditions_text(plan, message)
    if stage.frozen is not None and plan.role == "closed_loop":
        status, message = _frozen_text(plan, status, message, stage.frozen, stage.refutations)
    if stage.grid is not None and not stage.grid.passed:
        at = _theta_text(stage.grid.at)
        if status == "certified":
            status = "inconclusive"
            message = (
                f"BUG: the certificate fails on the true closed loop at ({at}) "
                f"(largest scaled eigenvalue {stage.grid.worst_scaled:.3e}); it is withdrawn. "
                f"Please report this. {message}"
            )
        else:
            message += (
                f"; its Q fails on the true closed loop at ({at}) "
                f"(largest scaled eigenvalue {stage.grid.worst_scaled:.3e})"
            )
    if gmin is not None and stage.grid_gamma_min is not None and not stage.grid_gamma_min.passed:
        at = _theta_text(stage.grid_gamma_min.at)
        if plan.proof and plan.role == "closed_loop":
            gmin = replace(
                gmin,
                status="inconclusive",
                message=f"BUG: the γ_min certificate fails on the true closed loop at ({at}); "
                "it is withdrawn. Please report this.",
            )
            status = "inconclusive" if not solved.fixed_gamma or status == "certified" else status
            message = f"{gmin.message} {message}"
        else:
            message += (
                f"; the Q of γ_min = {gmin.gamma:.4g} fails on the true closed loop at ({at})"
            )
    if plan.family.has_gamma:
        status, message = _hinf_text(plan, solved, stage, status, message, gmin)
    return status, message, gmin


def _hinf_text(
    plan: _Plan,
    solved: _Solved,
    stage: _GridStage,
    status: TestStatus,
    message: str,
    gmin: LmiResult | None,
) -> tuple[TestStatus, str]:
    """Stage 3b: the frozen H∞ norm against γ (a refutation) and against γ_min (a check)."""
    ref = stage.refutations
    gamma = solved.gamma
    if solved.fixed_gamma and gamma is not None and ref.hinf_refutes(gamma):
        assert ref.hinf_at is not None and ref.hinf_lower is not None
        note = (
            f"refuted: at θ frozen at ({_theta_text(ref.hinf_at)}) the closed loop has "
            f"{ref.norm_text()} ≥ "
            f"{_gamma_text(ref.hinf_lower, gamma, exact=False, toward='down')} > "
            f"γ = {_gamma_text(gamma)} at ω = {ref.hinf_omega:.4g} rad/s (a lower bound by "
            "interval arithmetic on enclosures of the plant and controller), so no "
            "certificate can give this γ"
        )
        if status == "certified":
            return "inconclusive", f"BUG: certified, but {note}. {message}"
        return "refuted", f"{note}; the LMI test: {message}"
    hinf = stage.hinf
    if hinf is None or gmin is None or gmin.status != "certified" or gmin.gamma is None:
        return status, message
    proven = hinf.proven
    if proven is not None and gmin.gamma < proven:
        # θ frozen is admissible: a proof cannot give γ below ‖G(jω)‖ there; a non-proof may.
        at = hinf.proven_at or hinf.at
        text = (
            f"γ_min = {_gamma_text(gmin.gamma, proven, exact=False, toward='up')} is below the "
            "proven frozen lower bound ‖G(jω)‖ ≥ "
            f"{_gamma_text(proven, gmin.gamma, exact=False, toward='down')} "
            f"at ({_theta_text(at)}): "
        )
        if not (plan.proof and plan.role == "closed_loop"):
            text += "this test is not a proof for this plant, and its γ does not hold for it"
            return status, f"{message}; {text}"
        text += "a certificate is wrong (a BUG: please report this)"
    elif gmin.gamma < hinf.lower * (1 - 1e-9):
        text = (
            f"γ_min = {_gamma_text(gmin.gamma, hinf.lower, exact=False, toward='up')} is below "
            f"the frozen H∞ norm ≈ {_gamma_text(hinf.lower, gmin.gamma, exact=False)} that "
            f"float64 finds at ({_theta_text(hinf.at)}), which interval arithmetic does not "
            "confirm: "
        )
        if not (plan.proof and plan.role == "closed_loop"):
            text += "this test is not a proof for this plant, and its γ may not hold for it"
            return status, f"{message}; {text}"
        text += (
            "either a certificate is wrong (a BUG: please report this) or the float64 "
            "evaluation of the plant on the grid is inaccurate there"
        )
    else:
        return status, message
    if status == "certified":
        return "inconclusive", f"{text}; the certificate is not trusted. {message}"
    return status, f"{message}; {text}"


def _conservatism(
    gmin: LmiResult | None, hinf: FrozenHinf | None, rtol: float, *, proof: bool = True
) -> Conservatism | None:
    """γ certified / γ frozen: the frozen H∞ maximum is a lower bound on any γ."""
    if hinf is None or gmin is None or gmin.gamma is None or gmin.status != "certified":
        return None
    if not np.isfinite(hinf.max_norm) or hinf.max_norm <= 0:
        return None
    ratio = gmin.gamma / hinf.max_norm
    note = None
    if gmin.gamma < hinf.lower * (1 - 1e-9) and not proof:
        note = "below 1: this test is not a proof for this plant (see the message)"
    elif gmin.gamma < hinf.lower * (1 - 1e-9):
        note = (
            "below 1: γ_min is below the frozen lower bound, which only a bug or an inaccurate "
            "float64 evaluation of the plant can explain (see the message)"
        )
    elif ratio < 1:
        note = (
            "below 1 only within the accuracy of the frozen H∞ norm (relative "
            f"{rtol:g}): γ_min equals the frozen bound to that accuracy, no conservatism"
        )
    return Conservatism(hinf.max_norm, ratio, note)


def _theta_text(at: dict[str, float]) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in at.items())


def _build(
    plan: _Plan,
    solved: _Solved,
    stage: _GridStage,
    model: LPVModel,
    options: CheckOptions,
    refinement: Refinement | None = None,
) -> TestResult:
    """Stage 3: the test's one and final :class:`TestResult`."""
    status, message, gmin = _decide(plan, solved, stage)
    status, message, witness = witness_for(plan, solved, status, message, stage.refutations)
    applicable = plan.choice.kind != "not_applicable"
    return TestResult(
        name=plan.name,
        theorem=plan.theorem,
        role=plan.role,
        family=plan.family,
        conditions=plan.choice.kind,
        proof=plan.proof and applicable,
        status=status,
        message=message,
        hypotheses=tuple(plan.choice.hypotheses) + plan.hypotheses,
        coordinates=_coordinates_text(model, plan.choice),
        n_lmis=(refinement.n_lmis if refinement else len(plan.choice.terms)) if applicable else 0,
        lmi=solved.res,
        gamma=solved.gamma,
        gamma_min=gmin,
        meaning=plan.family.meaning if plan.role == "closed_loop" else None,
        grid=stage.grid,
        grid_gamma_min=stage.grid_gamma_min,
        conservatism=_conservatism(
            gmin, stage.hinf, options.hinf_rtol, proof=plan.proof and plan.role == "closed_loop"
        )
        if plan.family.has_gamma
        else None,
        degree=plan.choice.degree,
        elevation=plan.choice.elevation,
        refinement=refinement,
        witness=witness,
    )


def _plans(
    model: LPVModel,
    K: np.ndarray,
    data: Mapping[tuple[int, int], LoopData],
    Pi: np.ndarray,
    options: CheckOptions,
) -> list[_Plan]:
    """The closed-loop tests and the paper's vertex test of each, in report order."""
    N = model.polytope.n_vertices
    kw: dict[str, Any] = dict(request=options.conditions, elevate=options.elevate)
    choices: dict[tuple[tuple[str, ...], tuple[str, ...]], ConditionChoice] = {}
    families, stab = checked(model.domain), stability(model.domain)
    for f in families:  # one choice per set of matrices, in report order
        key = (f.matrices, f.gain_matrices)
        if key not in choices:
            choices[key] = choose_conditions(model, K, matrices=key[0], gain_matrices=key[1], **kw)
    qs_choice = choices[(stab.matrices, stab.gain_matrices)]
    hurwitz = _stable_hypothesis(stab, data, N, model.polytope.labels)
    pi_ok = Hypothesis("Π is symmetric positive definite", bool(np.all(np.linalg.eigvalsh(Pi) > 0)))
    paper = ConditionChoice(
        "vertex",
        qs_choice.coordinates,
        (Hypothesis("the paper's vertex test (A_cl,i only)", True),),
        "the paper's own test",
        N,
    )
    main = [
        _Plan(
            f.test_name,
            f.theorem,
            "closed_loop",
            f,
            choices[(f.matrices, f.gain_matrices)],
            (hurwitz, pi_ok) if f.uses_Pi else (hurwitz,),
        )
        for f in families
    ]
    vertex = []
    for p in main:
        proof = p.choice.kind == "vertex"
        note = Hypothesis(
            "the vertex test is a proof here"
            if proof
            else f"the vertex test is NOT a proof here: the proof needs {p.choice.kind} conditions",
            proof,
        )
        vertex.append(
            _Plan(
                f"{p.name}.paper_vertex",
                f"{p.theorem}, as stated (vertices only)",
                "paper",
                p.family,
                paper,
                (*p.hypotheses, note),
                proof,
            )
        )
    return main + vertex


def _stable_hypothesis(
    stab: Family, data: Mapping[tuple[int, int], LoopData], N: int, labels: Sequence[str]
) -> Hypothesis:
    bad = [labels[i] for i in range(N) if not stab.is_stable(np.asarray(data[(i, i)].A))]
    return Hypothesis(
        f"A_cl,i = A_i − B_i K_i is {stab.stable_text} at every vertex"
        + (f" (fails at {', '.join(bad)})" if bad else ""),
        not bad,
    )


def verdict_of(tests: Sequence[TestResult]) -> Verdict:
    """The verdict over the closed-loop tests.

    ``certified`` when all are certified; else ``refuted`` when one is refuted (the
    property itself is disproved); else ``conditions_infeasible`` when one has infeasible
    conditions; else ``inconclusive``.
    """
    main = [t for t in tests if t.role == "closed_loop"]
    if all(t.status == "certified" for t in main):
        return "certified"
    if any(t.status == "refuted" for t in main):
        return "refuted"
    if any(t.status == "conditions_infeasible" for t in main):
        return "conditions_infeasible"
    return "inconclusive"


def _open_loop_plan(model: LPVModel, stab: Family) -> _Plan:
    """The open-loop test of the domain's stability family (Theorem 2.1, eq. 3, or Stein)."""
    ol_choice = choose_conditions(model, None, matrices=("A",), gain_matrices=())
    beta = ol_choice.coordinates.kind == "beta"
    theorem = stab.open_loop_theorem + ("; Remark 2.1.1" if beta else "")
    return _Plan("open_loop_qs", theorem, "plant", stab, ol_choice, ())


def _admit(model: LPVModel, truth: TruePlant | None) -> None:
    """Every family of each model's time domain admits it (domain, remainder), or raises."""
    for each in (model,) if truth is None else (model, truth.model):
        for f in checked(each.domain):
            f.admit(each)


def _run_solver(
    solver: SolverOptions, plant_scaling: Scaling, model: LPVModel, K: np.ndarray
) -> SolverOptions:
    """The run's solver options, from the spec's ``solver``.

    The plant's scaling as the fallback, the remainder's margins for γ_min, and a sampled
    plant's Ts (its Stein and BRL LMIs solved in δ form).
    """
    return replace(
        solver,
        fallback_scaling=plant_scaling,
        remainder_margins=remainder_margins(model, K),
        sample_time=model.domain.sample_time,
    )


def run_check(
    model: LPVModel,
    gains: VertexGains,
    options: CheckOptions,
    *,
    truth: TruePlant | None = None,
    progress: ProgressHook | None = None,
) -> CheckResult:
    """Run every test and combine the closed-loop ones into a verdict.

    ``model`` is what the LMIs and the controller use (the plant, or its covering
    over fictitious parameters); ``truth`` is the real plant for the grid checks.
    ``progress`` gets a :class:`~lpvtool.progress.ProgressEvent` as each piece of work starts.
    The families are the model's time domain's; each admits it, or UnsupportedDomain.
    A family with no proof in the plant's time domain is not solved, and its test is
    inconclusive (:func:`_unsupported`); the frozen-θ refutations still run.
    """
    stab = stability(model.domain)
    _admit(model, truth)
    K = gains.K
    Pi = options.Pi if options.Pi is not None else np.eye(len(model.states))

    notify(progress, "build", f"building the LMI data ({model.polytope.n_vertices:,} vertices)")
    ol_enclosure = closed_loop_enclosures(model, None)
    # The plant's own conditioning, the second try of every LMI (large gains condition badly),
    # from the N pairs (i, i): without K the pair (i, j) is vertex i (not N² enclosures).
    ol_mid = midpoints(ol_enclosure)
    plant_scaling = choose_scaling(
        (ol_mid[(i, i)] for i in range(model.polytope.n_vertices)), enabled=options.solver.scale
    )
    options = replace(options, solver=_run_solver(options.solver, plant_scaling, model, K))
    ol_plan = _open_loop_plan(model, stab)
    notify(progress, "build", "building the closed-loop LMI data")
    enclosure = closed_loop_enclosures(model, K)
    data = midpoints(enclosure)  # the solver sees the accurate data, not float64 cancellation
    plans = _plans(model, K, data, Pi, options)
    bern = coefficient_data(model, K, [p.choice for p in plans])  # {matrices: (data, enclosure)}

    def solving(i: int, plan: _Plan) -> None:
        total = 1 + len(plans)
        notify(progress, "solve", f"solving {plan.name}", index=i, total=total, test=plan.name)

    memo = LyapunovMemo()
    solve = partial(_solve_in_domain, model=model, options=options, Pi=Pi, memo=memo)
    solving(1, ol_plan)
    if ol_plan.choice.kind == "bernstein":  # a polynomial plant: its coefficients, not vertices
        ol_solved = solve(ol_plan, *coefficient_data(model, None, [ol_plan.choice])[("A",)])
    else:
        ol_solved = solve(ol_plan, ol_mid, ol_enclosure)
    solved: list[_Solved] = []
    for i, p in enumerate(plans, start=2):
        solving(i, p)
        loop = bern[p.choice.coordinates.matrices] if p.choice.kind == "bernstein" else None
        solved.append(solve(p, *(loop or (data, enclosure))))
    notify(progress, "verify", "verifying the central point A_s (eqs. 24–25)")
    central = central_point(model, gains, options, Pi)

    frozen = hinf = None
    refutations = Refutations()
    stages = [_GridStage() for _ in plans]
    if options.grid:
        plant = truth.model if truth is not None else model
        notify(
            progress, "grid", f"evaluating the closed loop on the grid ({options.grid} per axis)"
        )
        g = grid_data(
            plant,
            K,
            options.grid,
            controller=model.polytope,
            schedule=truth.schedule if truth is not None else None,
        )
        points = len(g.theta)
        notify(progress, "grid", f"frozen-θ stability and H∞ on the grid ({points:,} points)")
        frozen = frozen_analysis(plant, g)
        hinf = frozen_hinf(plant, g, rtol=options.hinf_rtol) if frozen.stable else None
        if hinf is not None:
            hinf = _refined_peak(hinf, plant, model, K, options, truth)
        notify(progress, "verify", "verifying the grid's worst points on interval enclosures")
        refutations = find_refutations(model, K, options, truth, frozen, hinf)
        if hinf is not None and refutations.hinf_lower is not None:
            hinf = replace(hinf, proven=refutations.hinf_lower, proven_at=refutations.hinf_at)
        refutations = Witnesses.attach(
            refutations, plant, K, model.polytope, truth, g, rate_limited=options.rate_limited
        )
        solved, refinements = refine_solved(
            plans, solved, model, K, options, Pi, memo, g, refutations, truth
        )
        on_grid = [p.name for p in plans if p.role in ("closed_loop", "paper")]
        stages = []
        for p, s in zip(plans, solved, strict=True):
            if p.name in on_grid:
                k, m = on_grid.index(p.name) + 1, len(on_grid)
                notify(progress, "grid", f"grid check of {p.name}", index=k, total=m, test=p.name)
            stages.append(_grid_stage(p, s, plant, g, frozen, hinf, Pi, refutations))

    else:
        solved, refinements = refine_solved(plans, solved, model, K, options, Pi, memo, None)
    tests = (
        _build(ol_plan, ol_solved, _GridStage(), model, options),
        *(
            _build(p, s, st, model, options, r)
            for p, s, st, r in zip(plans, solved, stages, refinements, strict=True)
        ),
        central,
    )
    main = [t for t in tests if t.role == "closed_loop"]
    summary = ", ".join(f"{t.name}: {t.status}" for t in main)
    return CheckResult(
        tests,
        verdict_of(tests),
        summary,
        frozen,
        hinf,
        truth.covering if truth is not None else None,
        refutations.frozen,
    )


def refine_solved(
    plans: Sequence[_Plan],
    solved: Sequence[_Solved],
    model: LPVModel,
    K: np.ndarray,
    options: CheckOptions,
    Pi: np.ndarray,
    memo: LyapunovMemo,
    g: GridData | None,
    refutations: Refutations | None = None,
    truth: TruePlant | None = None,
) -> tuple[list[_Solved], list[Refinement | None]]:
    """γ_min of eq. (23) refined by default (:func:`lpvtool.analysis.refine.refine_test`).

    The final cells' LMIs are solved again by :func:`_solve` (γ at a requested value
    settles as usual); kept only if γ_min is certified and no larger than today's.
    """
    out, refs = list(solved), [None for _ in solved]  # type: list[_Solved], list[Refinement | None]
    refutations = refutations if refutations is not None else Refutations()
    for i, (p, s) in enumerate(zip(plans, solved, strict=True)):
        target = options.gamma if not refutations.hinf_refutes(options.gamma or 0.0) else None
        ref = refine_test(
            model,
            K,
            p.choice,
            p.role,
            p.family,
            s.gmin,
            s.res,
            options.conditions,
            options.solver,
            options.refine,
            g=g,
            target=target,
            Pi=Pi,
            truth=truth,
        )
        if ref is None or len(ref.path) < 2:
            out[i], refs[i] = annotate(s, ref), ref
            continue
        known = ref.result if p.family.has_gamma and ref.result.status == "certified" else None
        again = _solve(
            p, ref.data, ref.enclosure, options, Pi, memo, terms=ref.terms, known_gmin=known
        )
        if kept_solve(p.family, s.gmin, again.gmin, s.res, again.res):
            out[i], refs[i] = again, ref
    return out, refs


def _refined_peak(
    hinf: FrozenHinf,
    plant: LPVModel,
    model: LPVModel,
    K: np.ndarray,
    options: CheckOptions,
    truth: TruePlant | None,
) -> FrozenHinf:
    """The grid's frozen H∞ peak refined by a local search (still an attained lower bound)."""
    peak = frozen_peak(
        plant,
        K,
        per_axis=options.grid,
        starts=1,
        rtol=options.hinf_rtol,
        controller=model.polytope,
        schedule=truth.schedule if truth else None,
        points=np.array([[hinf.at[n] for n in plant.parameter_names]]),
    )
    if not (peak.stable and peak.lower > hinf.lower):
        return hinf
    return replace(
        hinf,
        max_norm=max(peak.lower, hinf.max_norm),
        lower=peak.lower,
        at=peak.at,
        peak_frequency=peak.peak_frequency,
        refined=True,
    )
