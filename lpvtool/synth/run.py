"""The objectives of the synthesis, each one or a few SDPs of :mod:`lpvtool.synth.assemble`."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from lpvtool.errors import DesignError, SolverError
from lpvtool.lmi.conic.scaling import choose_scaling
from lpvtool.lmi.families import LoopData
from lpvtool.lmi.relaxations.bernstein import coefficient_pairs
from lpvtool.lmi.relaxations.conditions import ConditionChoice, Hypothesis, Term, choose_conditions
from lpvtool.lmi.verify import Verification, verify_certificate
from lpvtool.numerics.intervals import IV_OPS
from lpvtool.plant.model import LPVModel
from lpvtool.plant.remainder import require_no_remainder
from lpvtool.synth.assemble import GainBound, Scaled, Sdp, SdpResult, scale_plant, solve_sdp
from lpvtool.synth.discrete import synthesize_discrete
from lpvtool.synth.lmis import (
    bounded_real_block,
    closed_loop_builder,
    decay_block,
    disk_block,
    guaranteed_cost_block,
    sector_block,
)
from lpvtool.synth.mode_proof import mode_proof, uncontrollable_vertex_modes
from lpvtool.synth.refine import (
    SynthRefinement,
    coefficient_enclosures,
    refine_min_gamma,
    vertex_denominators,
)
from lpvtool.synth.types import (
    Region,
    SynthesisInfeasible,
    SynthesisOptions,
    SynthesisProblem,
    SynthesisResult,
    UncontrollableMode,
    verification_status,
)

if TYPE_CHECKING:
    from lpvtool.plant.cover import Covering

__all__ = [
    "SynthesisConditions",
    "synthesis_conditions",
    "synthesize",
    "uncontrollable_vertex_modes",
]

ALL_MATRICES = ("A", "B", "C", "D", "Bw", "Dw")
#: Gains beyond this (‖K_i‖₂) mean the solver is chasing an infimum it cannot reach.
RUNAWAY_GAIN = 1e9
#: Relative γ increases tried when the synthesised γ does not verify (solver accuracy).
GAMMA_BUMPS = (1e-6, 1e-5, 1e-4, 1e-3)
#: κ ladder of ``feasible`` at a given γ without a gain bound.
KAPPA_LADDER = tuple(10.0**k for k in range(0, 16))

LQ_MEANING = (
    "with P = Q⁻¹ the synthesis LMI gives d/dt xᵀPx ≤ −(xᵀΠx + uᵀRu) along every admissible "
    "θ(t), so J = ∫ (xᵀΠx + uᵀRu) dt ≤ x0ᵀ Q⁻¹ x0 for every x0 "
    "(and E J ≤ tr Q⁻¹ when E x0 x0ᵀ = I)"
)


def _free_gains(N: int, m: int, n: int) -> np.ndarray:
    """Stand-in for gains still to be found: pairwise distinct, so K(θ) is not constant."""
    return np.arange(N, dtype=float)[:, None, None] * np.ones((N, m, n))


def synthesis_conditions(model: LPVModel) -> tuple[SynthesisConditions, SynthesisConditions]:
    """(L2 conditions, QS / LQ / region conditions) of the synthesis LMIs.

    The gains are unknown and free, so they are not all equal: the choice is vertex
    (B, D θ-free, multi-affine plant), Bernstein (multi-affine, varying B or D: the
    pairwise terms grouped by coefficient, :func:`as_terms`) or all pairs (rational,
    common denominator).  A choice of kind ``not_applicable`` has no terms.
    """
    N, n, m = model.polytope.n_vertices, len(model.states), len(model.inputs)
    K = _free_gains(N, m, n)
    l2 = _exact(model, K, matrices=ALL_MATRICES, gain_matrices=("B", "D"))
    qs = _exact(model, K, matrices=("A", "B"), gain_matrices=("B",))
    return as_terms(l2, model), as_terms(qs, model)


def _exact(
    model: LPVModel, K: np.ndarray, *, matrices: tuple[str, ...], gain_matrices: tuple[str, ...]
) -> ConditionChoice:
    """The coarsest of vertex, pairwise, all-pairs conditions that is a proof here.

    The synthesis LMIs are written over vertex terms G_ij; the Bernstein relaxation
    that ``check`` may choose by default is not used here (its certificate comes from
    ``check`` anyway).
    """
    choice = choose_conditions(model, K, matrices=matrices, gain_matrices=gain_matrices)
    for kind in ("vertex", "pairwise", "all_pairs"):
        if choice.kind in ("not_applicable", kind):
            return choice
        asked = choose_conditions(
            model, K, matrices=matrices, gain_matrices=gain_matrices, request=kind
        )
        if asked.kind == kind:
            return asked
    return choice.vertex_terms_only()


@dataclass(frozen=True)
class SynthesisConditions:
    """The LMIs of one synthesis family: which conditions, as sums of vertex-pair terms."""

    kind: str
    terms: tuple[Term, ...]
    reason: str
    hypotheses: tuple[Hypothesis, ...]


def as_terms(choice: ConditionChoice, model: LPVModel) -> SynthesisConditions:
    """The conditions the SDP imposes: pairwise ones grouped into Bernstein coefficients.

    Where the pairwise conditions apply (multi-affine plant, B or D depending on θ), the
    synthesis imposes instead one LMI per degree-2 Bernstein coefficient of
    Σ α_i α_j F(Q, Y_j; data_i), the sum of the pair terms of that coefficient
    (:func:`lpvtool.lmi.relaxations.bernstein.coefficient_pairs`): 3^q LMIs instead of
    2^(q−1)(2^q + 1), each implied by the pairwise ones, so never more conservative.
    ``check`` then certifies the gains with its own (Bernstein) conditions.
    """
    if choice.kind != "pairwise":
        return SynthesisConditions(choice.kind, choice.terms, choice.reason, choice.hypotheses)
    box = model.polytope
    groups = coefficient_pairs(box.vertices, box.lower, box.upper)
    reason = (
        f"{choice.reason}; the pairwise terms are grouped by Bernstein coefficient "
        "(degree 2 in each parameter, eq. (B2) of lpvtool.lmi.relaxations.bernstein): "
        f"{len(groups)} LMIs instead of {choice.n_lmis}, implied by the pairwise conditions"
    )
    return SynthesisConditions("bernstein", groups, reason, choice.hypotheses)


def _refuse(choice: SynthesisConditions) -> DesignError:
    return DesignError(
        f"synthesis: no finite LMI test applies to this plant ({choice.reason}). "
        "Declare scheduling variables under `scheduling:` (fictitious parameters that make "
        "the plant multi-affine, Remark 2.1.1) or run with --cover"
    )


# --------------------------------------------------------------------------- PBH


def _region_refuted(
    model: LPVModel,
    region: Region,
    modes: tuple[UncontrollableMode, ...],
    covering: Covering | None,
    plant: LPVModel | None = None,
) -> tuple[str, bool] | None:
    """The uncontrollable modes outside the region, and whether that is proven."""
    bad = [mode for mode in modes if not region.contains(mode.eigenvalue)]
    if not bad:
        return None
    verdicts = [(mode, *mode_proof(model, region, mode, covering, plant)) for mode in bad]
    proven = [(mode, why) for mode, ok, why in verdicts if ok]
    shown = proven or [(mode, why) for mode, _, why in verdicts]
    text = (
        "the uncontrollable vertex mode"
        + ("s " if len(shown) > 1 else " ")
        + "; ".join(mode.describe() for mode, _ in shown)
        + f" lie{'' if len(shown) > 1 else 's'} outside the requested region "
        f"{_region_text(region)}"
    )
    reasons = "; ".join(dict.fromkeys(why for _, why in shown))
    if proven:
        return (
            f"proven infeasible: {text}: no gain moves an uncontrollable mode (PBH; B = 0 "
            "exactly there, and λ is outside the region by more than its eigenvalue error "
            "bound), so it is a pole of the frozen closed loop A(θ) − B(θ)K(θ) there for "
            "every controller, and every synthesis condition contains that vertex's own "
            f"closed loop; {'the model is the plant itself (no covering), and ' * (not covering)}"
            f"{reasons}",
            True,
        )
    return (
        f"{text}, which does not prove that no gain exists (not proven: {reasons}), but "
        "every synthesis condition contains that vertex's own closed loop: no gains are "
        "sought",
        False,
    )


def _region_text(region: Region) -> str:
    parts = []
    if region.decay is not None:
        parts.append(f"Re λ < −{region.decay:g}")
    if region.damping is not None:
        parts.append(f"damping > {region.damping:g}")
    if region.max_speed is not None:
        parts.append(f"|λ| < {region.max_speed:g}")
    return "(" + ", ".join(parts) + ")" if parts else "(none)"


# --------------------------------------------------------------------------- setup


@dataclass(frozen=True)
class _Setup:
    model: LPVModel
    options: SynthesisOptions
    sd: Scaled
    l2: SynthesisConditions
    qs: SynthesisConditions
    Pi: np.ndarray
    R: np.ndarray | None
    modes: tuple[UncontrollableMode, ...]


def _setup(model: LPVModel, options: SynthesisOptions) -> _Setup:
    l2, qs = synthesis_conditions(model)
    uses_l2 = options.objective == "l2_gain" or options.gamma is not None
    for choice in (l2, qs) if uses_l2 else (qs,):
        if choice.kind == "not_applicable":
            raise _refuse(choice)
    mats = {name: model.at_vertices(name) for name in ALL_MATRICES}
    N = mats["A"].shape[0]
    scaling = choose_scaling(
        (LoopData(mats["A"][i], mats["Bw"][i], mats["C"][i], mats["Dw"][i]) for i in range(N)),
        enabled=options.solver.scale,
    )
    n, m = mats["B"].shape[1], mats["B"].shape[2]
    Pi = np.asarray(options.Pi, dtype=float) if options.Pi is not None else np.eye(n)
    R = np.asarray(options.R, dtype=float) if options.R is not None else np.eye(m)
    sd = scale_plant(mats, scaling, Pi, R)
    return _Setup(model, options, sd, l2, qs, Pi, R, uncontrollable_vertex_modes(model))


def _gains(sd: Scaled, res: SdpResult) -> np.ndarray:
    """K_j = Ỹ_j Q̃⁻¹ T⁻¹ (original coordinates)."""
    Tinv = np.linalg.inv(sd.scaling.T)
    return np.stack([np.linalg.solve(res.Q.T, Yj.T).T @ Tinv for Yj in res.Y])


def _Q_original(sd: Scaled, Qs: np.ndarray) -> np.ndarray:
    T, c = sd.scaling.T, sd.scaling.time_scale
    Q = c * T @ Qs @ T
    return 0.5 * (Q + Q.T)


# --------------------------------------------------------------------------- verification


def _enclosures(st: _Setup, K: np.ndarray, lq: bool) -> dict[tuple[int, int], LoopData]:
    """Interval enclosures of every closed-loop term (A_i − B_i K_j …) on the original data."""
    model = st.model
    enc = {name: model.enclose_at_vertices(name) for name in ALL_MATRICES}
    N = model.polytope.n_vertices
    n = len(model.states)
    out = {}
    if lq:
        Cq = np.vstack([np.linalg.cholesky(st.Pi).T, np.zeros((st.sd.Dq.shape[0] - n, n))])
    for i in range(N):
        for j in range(N):
            Kj = IV_OPS.const(K[j])
            A = enc["A"][i] - np.dot(enc["B"][i], Kj)
            if lq:
                C = IV_OPS.const(Cq) - np.dot(IV_OPS.const(st.sd.Dq), Kj)
                out[(i, j)] = LoopData(
                    A, IV_OPS.const(np.zeros((n, 0))), C, IV_OPS.const(np.zeros((C.shape[0], 0)))
                )
            else:
                C = enc["C"][i] - np.dot(enc["D"][i], Kj)
                out[(i, j)] = LoopData(A, enc["Bw"][i], C, enc["Dw"][i])
    return out


def _verify(
    st: _Setup,
    sdp: Sdp,
    K: np.ndarray,
    Q: np.ndarray,
    gamma: float | None,
) -> tuple[tuple[tuple[str, Verification], ...], float | None]:
    """Check every LMI family of ``sdp`` for the returned K, on the original data.

    Returns the verifications and the γ that verified (γ·(1 + bump) at worst).
    """
    out: list[tuple[str, Verification]] = []
    enc = _enclosures(st, K, lq=False)
    if sdp.brl_terms and gamma is not None:
        builder = closed_loop_builder(bounded_real_block)
        Qb = Q / gamma if sdp.brl_form == "symmetric" else Q
        terms, enc_b = sdp.brl_terms, enc  # weighted: each coefficient's own data (refine.py)
        if sdp.brl_weights:
            terms, enc_b = coefficient_enclosures(sdp.brl_terms, sdp.brl_weights, enc)
        v = verify_certificate(builder, Qb, terms, enc_b, g=gamma**2)
        for bump in GAMMA_BUMPS:
            if v.verified:
                break
            trial = gamma * (1 + bump)
            again = verify_certificate(builder, Qb, terms, enc_b, g=trial**2)
            if again.verified:
                v, gamma = again, trial
        out.append(("bounded_real (23)", v))
    if sdp.lq_terms:
        enc_q = _enclosures(st, K, lq=True)
        builder = closed_loop_builder(guaranteed_cost_block)
        out.append(("guaranteed_cost (22)", verify_certificate(builder, Q, sdp.lq_terms, enc_q)))
    decay = sdp.decay if sdp.decay is not None else sdp.region.decay
    regions: list[tuple[str, Callable[..., Any]]] = []
    if decay is not None:
        regions.append((f"decay Re λ ≤ −{decay:g}", closed_loop_builder(decay_block, a=decay)))
    if sdp.region.max_speed is not None:
        r = sdp.region.max_speed
        regions.append((f"disk |λ| ≤ {r:g}", closed_loop_builder(disk_block, r=r)))
    if sdp.region.damping is not None:
        z = sdp.region.damping
        regions.append((f"sector ζ ≥ {z:g}", closed_loop_builder(sector_block, zeta=z)))
    for name, builder in regions:
        out.append((name, verify_certificate(builder, Q, sdp.region_terms, enc)))
    return tuple(out), gamma


# --------------------------------------------------------------------------- rounds


@dataclass(frozen=True)
class _Outcome:
    sdp: Sdp
    res: SdpResult
    rounds: int
    history: tuple[float, ...]


def _first(st: _Setup, sdp: Sdp) -> SdpResult:
    """The first SDP of an objective: infeasible, a solver failure, or a usable answer."""
    res = solve_sdp(st.sd, sdp, st.options.solver)
    if isinstance(res, str):
        raise SynthesisInfeasible(f"synthesis infeasible: {res} ({_describe_sdp(st, sdp)})")
    if not _good(res):
        raise SolverError(
            f"the solver {res.claim.solver} stopped with status {res.claim.status} "
            f"({res.claim.vendor_status}) on the synthesis SDP ({_describe_sdp(st, sdp)}); the "
            "problem may be infeasible or badly conditioned: try a larger max_gain, another "
            "objective or another --solver"
        )
    return res


def _within_bound(st: _Setup, res: SdpResult, kappa: float | None) -> bool:
    """The gain bound checked on the gains themselves (the LMIs only imply it)."""
    return kappa is None or float(max(np.linalg.norm(k, 2) for k in _gains(st.sd, res))) <= kappa


def _rounds(st: _Setup, sdp: Sdp, kappa: float | None, *, maximise: bool = False) -> _Outcome:
    """The SDP, then convex–concave rounds of the gain bound at κ (tangent at the last Q̃)."""
    if kappa is None:
        first = replace(sdp, gain=GainBound("none"))
        return _Outcome(first, _first(st, first), 1, ())
    first = replace(sdp, gain=GainBound("initial", kappa * (1 - 1e-6)))
    res = _first(st, first)
    if not _within_bound(st, res, kappa):
        raise SolverError(
            f"the solver's answer violates the gain bound ‖K_i‖₂ ≤ {kappa:g} that its LMIs "
            "imply: it is inaccurate; try another --solver"
        )
    used = first
    history = [res.value]
    rounds = 1
    sign = -1.0 if maximise else 1.0
    for _ in range(st.options.max_rounds - 1):
        nxt_sdp = replace(sdp, gain=GainBound("tangent", kappa * (1 - 1e-6), M=res.Q))
        try:
            nxt = solve_sdp(st.sd, nxt_sdp, st.options.solver)
        except Exception:  # noqa: BLE001 - a later round failing keeps the last good one
            break
        if isinstance(nxt, str) or not _good(nxt) or not _within_bound(st, nxt, kappa):
            break
        rounds += 1
        gain = sign * (history[-1] - nxt.value)
        if gain < 0 and abs(gain) > 1e-9 * max(abs(history[-1]), 1e-300):
            break  # solver noise: the rounds are monotone in exact arithmetic
        res, used = nxt, nxt_sdp
        history.append(nxt.value)
        if maximise and res.margin is not None and res.margin > 1e-6:
            break
        if abs(gain) <= st.options.rtol * max(abs(history[-2]), 1e-300):
            break
    return _Outcome(used, res, rounds, tuple(history))


def _good(res: SdpResult) -> bool:
    """A round is kept when the solver claims an optimal or feasible point, finite value.

    "feasible" (Clarabel's AlmostSolved) is enough: every answer is verified anyway.
    """
    return res.claim.status in ("optimal", "feasible") and math.isfinite(res.value)


def _describe_sdp(st: _Setup, sdp: Sdp) -> str:
    kind = st.l2.kind if sdp.brl_terms else st.qs.kind
    parts = [f"{kind} conditions"]
    if sdp.gamma is not None:
        parts.append(f"γ = {sdp.gamma:g}")
    if sdp.gain.kappa is not None:
        parts.append(f"‖K_i‖₂ ≤ {sdp.gain.kappa:g}")
    if sdp.decay is not None:
        parts.append(f"decay {sdp.decay:g}")
    if not sdp.region.empty:
        parts.append(f"region {_region_text(sdp.region)}")
    return ", ".join(parts)


# --------------------------------------------------------------------------- objectives


def _base(st: _Setup, *, brl: bool, gamma: float | None, decay: float | None = None) -> Sdp:
    """Terms of every family the options ask for (region terms: the QS choice)."""
    region = st.options.region
    wants_region = not region.empty or decay is not None
    return Sdp(
        mode="min_gamma",
        brl_terms=st.l2.terms if brl else (),
        region_terms=st.qs.terms if wants_region else (),
        gamma=gamma,
        region=region,
        decay=decay,
    )


def _finish(
    st: _Setup,
    out: _Outcome,
    *,
    theorem: str,
    gamma: float | None = None,
    decay: float | None = None,
    message: str = "",
    refinement: SynthRefinement | None = None,
) -> SynthesisResult:
    sdp, res = out.sdp, out.res
    K = _gains(st.sd, res)
    Q = _Q_original(st.sd, res.Q)
    verifications, gamma_ok = _verify(st, sdp, K, Q, gamma)
    cost = None
    meaning = None
    if sdp.lq_terms:
        P = np.linalg.inv(Q)
        x0 = st.options.x0
        cost = float(x0 @ P @ x0) if x0 is not None else float(np.trace(P))
        meaning = LQ_MEANING
    if sdp.brl_terms and sdp.brl_form == "symmetric" and gamma_ok is not None:
        Q = Q / gamma_ok
    opts = st.options
    choice = st.l2 if sdp.brl_terms else st.qs
    hyps: tuple[Hypothesis, ...] = tuple(choice.hypotheses[:2])
    problem = SynthesisProblem(
        theorem=theorem,
        objective=opts.objective,
        conditions=choice.kind,
        reason=choice.reason,
        hypotheses=hyps,
        n_lmis=len(sdp.brl_terms) + len(sdp.lq_terms) + len(sdp.region_terms),
        gamma=opts.gamma,
        max_gain=opts.max_gain,
        region=opts.region,
        gain_bound=_gain_text(sdp, out.rounds),
        cost_meaning=meaning,
        refinement=refinement.as_dict() if refinement is not None else None,
    )
    status = verification_status(verifications)
    text = f"{message}; {status}" if message else status
    return SynthesisResult(
        K=K,
        Q=Q,
        problem=problem,
        claim=res.claim,
        verifications=verifications,
        gamma=gamma_ok,
        cost=cost,
        decay=decay,
        rounds=out.rounds,
        history=out.history,
        message=text,
    )


def _gain_text(sdp: Sdp, rounds: int) -> str:
    g = sdp.gain
    if g.form == "none":
        return "none"
    kappa = f"{g.kappa:.6g}" if g.kappa is not None else "minimised"
    how = (
        "Q ⪰ μI and [[κ²μI, Y_i], [Y_iᵀ, Q]] ⪰ 0"
        if g.form == "initial"
        else f"[[L(Q), Y_iᵀ/κ], [Y_i/κ, I]] ⪰ 0 with L(Q) = QM + MQ − M² (convex–concave, "
        f"{rounds} rounds)"
    )
    return f"‖K_i‖₂ ≤ κ = {kappa}: {how}"


def _runaway(st: _Setup, res: SdpResult) -> float:
    return float(max(np.linalg.norm(k, 2) for k in _gains(st.sd, res)))


def _input_channel(model: LPVModel) -> bool:
    """Whether B_w lies in the range of B at every vertex (the disturbance can be cancelled)."""
    B, Bw = model.at_vertices("B"), model.at_vertices("Bw")
    for Bi, Bwi in zip(B, Bw, strict=True):
        r = np.linalg.matrix_rank(Bi)
        if np.linalg.matrix_rank(np.hstack([Bi, Bwi])) != r or r == 0 and np.any(Bwi):
            return False
    return True


L2_THEOREM = (
    "Theorem 3.2 eq. (23) with Y_i = K_i Q (Gahinet–Apkarian–Chilali 1996; Tanaka–Wang PDC)"
)


def _l2(st: _Setup) -> SynthesisResult:
    opts = st.options
    if opts.gamma is not None:
        return _feasible_gamma(st, opts.gamma)
    base = _base(st, brl=True, gamma=None)
    out = _rounds(st, base, opts.max_gain)
    if opts.max_gain is None:
        size = _runaway(st, out.res)
        if size > RUNAWAY_GAIN:
            why = (
                " (the disturbance enters through the input channel, B_w ∈ range B)"
                if _input_channel(st.model)
                else ""
            )
            raise SynthesisInfeasible(
                f"γ has no minimum under these conditions: the solver drives it to "
                f"{out.res.value:.3g} with gains ‖K_i‖₂ ≈ {size:.3g}{why}. Bound the gains "
                "(design.max_gain) or ask for a γ (design.gamma)"
            )
    ref = _refine(st, out.sdp, out.res, opts.max_gain)
    if ref is not None and ref.improved:
        done = replace(out, sdp=ref.sdp, res=ref.res, rounds=out.rounds + ref.rounds)
        tried = _finish(st, done, theorem=L2_THEOREM, gamma=ref.res.value, refinement=ref)
        if tried.verified:  # else today's (never worse): its own verification stands
            return tried
        ref = replace(ref, path=ref.path[:1], stopped="the refined gains did not verify")
    return _finish(st, out, theorem=L2_THEOREM, gamma=out.res.value, refinement=ref)


def _refine(
    st: _Setup,
    sdp: Sdp,
    start: SdpResult,
    kappa: float | None,
    ref: float | None = None,
    target: float | None = None,
) -> SynthRefinement | None:
    """Refined Bernstein conditions from ``start`` (:mod:`lpvtool.synth.refine`), if any.

    ``ref``: min κ at a fixed γ, ``start.value`` = 1 in units of κ = ``ref``.
    """
    den = vertex_denominators(st.model, ALL_MATRICES) if st.l2.kind == "all_pairs" else None
    if st.l2.kind not in ("bernstein", "all_pairs") or not st.options.refine or den == ():
        return None

    def usable(sdp: Sdp) -> SdpResult | None:
        try:
            res = solve_sdp(st.sd, sdp, st.options.solver)
        except SolverError:
            return None
        if isinstance(res, str) or not _good(res) or not _within_bound(st, res, kappa):
            return None
        return res if _runaway(st, res) <= RUNAWAY_GAIN else None

    o, show = st.options, (lambda s: ref * math.sqrt(s)) if ref else float
    return refine_min_gamma(
        st.sd,
        sdp,
        start,
        solve=usable,
        rtol=o.rtol,
        max_lmis=o.refine_max_lmis,
        shown=show,
        quantity="κ" if ref else "γ",
        denominator=den or None,
        target=target,
    )


def _feasible_gamma(st: _Setup, gamma: float) -> SynthesisResult:
    """Gains reaching γ with ‖K_i‖₂ as small as the convex–concave rounds find."""
    opts = st.options
    base = _base(st, brl=True, gamma=None)
    if opts.max_gain is not None:
        out = _rounds(st, base, opts.max_gain)
        if out.res.value > gamma:
            return _towards(st, out, gamma, opts.max_gain)
        return _finish(
            st, out, theorem=L2_THEOREM, gamma=out.res.value, message=f"γ = {gamma:g} reached"
        )
    start: SdpResult | None = None
    kappa0 = None
    for kappa in KAPPA_LADDER:
        trial = replace(base, gain=GainBound("initial", kappa))
        res = solve_sdp(st.sd, trial, opts.solver)
        if isinstance(res, str):
            continue
        if res.value <= 0.99 * gamma:
            start, kappa0 = res, kappa
            break
    if start is None or kappa0 is None:
        free = _first(st, base)
        return _towards(st, _Outcome(base, free, 1, ()), gamma, None)
    return _least_gains(st, base, gamma, start, kappa0, refine=True)


def _least_gains(
    st: _Setup,
    base: Sdp,
    gamma: float,
    res: SdpResult,
    kappa0: float,
    *,
    refine: bool,
    refined: SynthRefinement | None = None,
) -> SynthesisResult:
    """Smallest κ² = s at 0.99 γ (a margin for the last step) from ``res`` (‖K_i‖₂ ≤ κ0).

    Rounds of min s with the tangent bound, then (``refine``) the refined cells' κ, then a
    last min γ at 1.01 κ (never above ``max_gain``).  ``base``: the terms (maybe refined).
    """
    opts = st.options
    fixed = replace(base, mode="min_gain", gamma=0.99 * gamma)
    k_hist = [kappa0]
    for _ in range(opts.max_rounds):
        bound = GainBound("tangent", None, M=res.Q, ref=k_hist[-1])
        try:
            nxt = solve_sdp(st.sd, replace(fixed, gain=bound), opts.solver)
        except Exception:  # noqa: BLE001 - a later round failing keeps the last good one
            break
        if isinstance(nxt, str) or not _good(nxt) or not 0 < nxt.value <= 1:
            break
        res = nxt
        k_hist.append(k_hist[-1] * math.sqrt(nxt.value))
        if k_hist[-2] - k_hist[-1] <= opts.rtol * k_hist[-2]:
            break
    at = replace(fixed, gain=GainBound("tangent", None, M=res.Q, ref=k_hist[-1]))
    if refine:
        refined = _refine(st, at, replace(res, value=1.0), None, ref=k_hist[-1])
        if refined is not None and refined.improved:  # the refined cells' LMIs, κ = ref·√s
            res, k_hist = refined.res, [*k_hist, refined.path[-1].value]
            base = replace(
                base, brl_terms=refined.sdp.brl_terms, brl_weights=refined.sdp.brl_weights
            )
    kappa = min(1.01 * k_hist[-1], opts.max_gain or math.inf)
    polish = replace(base, gain=GainBound("tangent", kappa, M=res.Q))
    final = solve_sdp(st.sd, polish, opts.solver)
    if isinstance(final, str) or not _good(final) or final.value > gamma:
        said = final if isinstance(final, str) else f"γ = {final.value:.6g}, {final.claim.status}"
        raise SolverError(
            f"the gain-minimising rounds at γ = {gamma:g} found gains ‖K_i‖₂ ≤ {kappa:.4g}, but "
            f"the last SDP did not reach γ ({said}): the solver is inaccurate here"
        )
    out = _Outcome(polish, final, len(k_hist) + 1, tuple(k_hist))
    return _finish(
        st,
        out,
        theorem=L2_THEOREM,
        gamma=final.value,
        message=f"γ = {gamma:g} reached with ‖K_i‖₂ ≤ {kappa:.4g} (history: κ per round)",
        refinement=refined,
    )


def _towards(st: _Setup, out: _Outcome, gamma: float, kappa: float | None) -> SynthesisResult:
    """A requested γ beyond today's conditions (issue 19 item 6): refine towards it.

    The refined min γ stops once it reaches 0.99 γ; then κ is minimised there on the
    refined cells.  Not reached within the budget, or not verified: inconclusive.
    """
    ref = _refine(st, out.sdp, out.res, kappa, target=0.99 * gamma)
    if ref is None or ref.res.value > gamma:
        got = f"{out.res.value:.6g}" if ref is None else f"{ref.res.value:.6g}"
        how = "the refined synthesis LMIs" if ref is not None else f"the {st.l2.kind} LMIs"
        lmis = len((ref or out).sdp.brl_terms)
        why = ref.stopped if ref is not None else "no refinement applies"
        bound = f" with ‖K_i‖₂ ≤ {kappa:g}" if kappa is not None else " (no gain bound)"
        note = "a local optimum of the convex–concave rounds" if kappa else "the solver's word"
        raise SynthesisInfeasible(
            f"no gains{bound} reach γ = {gamma:g}: {how} reached γ = {got} > {gamma:g}"
            f"{' within the budget' if ref else ''} ({lmis} LMIs, {why}; {note} on "
            "sufficient conditions, not a proof)"
        )
    terms = replace(out.sdp, brl_terms=ref.sdp.brl_terms, brl_weights=ref.sdp.brl_weights)
    if ref.res.value <= 0.99 * gamma:
        base = replace(terms, gain=GainBound("none"))
        k0 = kappa if kappa is not None else _runaway(st, ref.res) * (1 + 1e-9)
        done = _least_gains(st, base, gamma, ref.res, k0, refine=False, refined=ref)
    else:
        kept = replace(out, sdp=ref.sdp, res=ref.res, rounds=out.rounds + ref.rounds)
        msg = f"γ = {gamma:g} reached"
        done = _finish(
            st, kept, theorem=L2_THEOREM, gamma=ref.res.value, message=msg, refinement=ref
        )
    if not done.verified:
        raise SynthesisInfeasible(
            f"the refined synthesis LMIs reached γ = {ref.res.value:.6g} ≤ {gamma:g}, but the "
            f"gains did not verify on interval enclosures ({done.message})"
        )
    if done.gamma is not None and done.gamma > gamma:  # the verified γ, after its retries
        raise SynthesisInfeasible(
            f"the refined synthesis LMIs reached γ = {ref.res.value:.6g} ≤ {gamma:g}, but "
            f"the gains verify only γ = {done.gamma:.6g} > {gamma:g} on interval enclosures"
        )
    return done


LQ_THEOREM = (
    "Theorem 3.2 eq. (22), guaranteed-cost form A_cl Q + Q A_clᵀ + QΠQ + YᵀRY ≺ 0 with "
    "Y_i = K_i Q (Boyd et al. 1994 §7.2; Gahinet–Apkarian–Chilali 1996)"
)


def _lq(st: _Setup) -> SynthesisResult:
    opts = st.options
    base = replace(
        _base(st, brl=opts.gamma is not None, gamma=opts.gamma),
        mode="min_cost",
        lq_terms=st.qs.terms,
        brl_form="squared",
        x0=opts.x0,
    )
    out = _rounds(st, base, opts.max_gain)
    return _finish(st, out, theorem=LQ_THEOREM, gamma=opts.gamma)


DECAY_THEOREM = (
    "Lemma 3.1 eq. (11) with the decay region A_cl Q + Q A_clᵀ + 2aQ ≺ 0 and Y_i = K_i Q "
    "(Chilali–Gahinet 1996; Boyd et al. 1994 §7.2.1), bisection on a"
)


def _margin_at(st: _Setup, decay: float | None) -> SynthesisResult | None:
    """A verified solution with the decay rate ``decay``, or None."""
    opts = st.options
    base = replace(
        _base(st, brl=opts.gamma is not None, gamma=opts.gamma, decay=decay), mode="max_margin"
    )
    if not base.region_terms:
        base = replace(base, region_terms=st.qs.terms, decay=0.0)
    try:
        out = _rounds(st, base, opts.max_gain, maximise=True)
    except SynthesisInfeasible:
        return None
    if out.res.margin is None or out.res.margin <= 0:
        return None
    result = _finish(st, out, theorem=DECAY_THEOREM, gamma=opts.gamma, decay=decay)
    return result if result.verified else None


def _decay(st: _Setup) -> SynthesisResult:
    opts = st.options
    lo = opts.region.decay if opts.region.decay is not None else 0.0
    limits = [-m.eigenvalue.real for m in st.modes]
    cap = min(limits) if limits else math.inf
    best = _margin_at(st, lo)
    if best is None:
        raise SynthesisInfeasible(
            f"synthesis infeasible: no verified solution with decay rate {lo:g} "
            f"({st.qs.kind} conditions; the solver's word)"
        )
    c = st.sd.scaling.time_scale
    hi = cap if math.isfinite(cap) else None
    if hi is None:
        trial = max(lo, 1e-3 * c) * 2
        while trial < 1e6 * c:
            found = _margin_at(st, trial)
            if found is None:
                hi = trial
                break
            best, lo = found, trial
            trial *= 4
        if hi is None:
            return replace(
                best,
                message=f"decay rate ≥ {lo:g}: no maximum found below {trial:g} (controllable "
                f"at every vertex and no gain bound); {best.message}",
            )
    while hi - lo > opts.decay_rtol * hi:
        mid = 0.5 * (lo + hi)
        found = _margin_at(st, mid)
        if found is None:
            hi = mid
        else:
            best, lo = found, mid
    why = (
        f"; the rate cannot exceed {cap:.6g}: "
        + "; ".join(m.describe() for m in st.modes if -m.eigenvalue.real == cap)
        + " is uncontrollable"
        if math.isfinite(cap)
        else ""
    )
    return replace(
        best, message=f"decay rate {lo:.6g} (bisection up to {hi:.6g}){why}; {best.message}"
    )


FEASIBLE_THEOREM = "Lemma 3.1 eq. (11) with Y_i = K_i Q (quadratic stabilisation), LMI regions"


def synthesize(
    model: LPVModel,
    options: SynthesisOptions,
    *,
    covering: Covering | None = None,
    plant: LPVModel | None = None,
) -> SynthesisResult:
    """Synthesise vertex gains K_i of K(θ) = Σ α_i(θ) K_i with their certificate Q.

    Parameters
    ----------
    model
        The plant (or its covering) whose vertices the controller interpolates.
    options
        Objective, γ, gain bound, region, weights, solver.
    covering
        The covering (fictitious parameters ξ = f(θ), ``scheduling:`` or ``--cover``)
        when ``model`` is one, None when it is the plant itself.  On a covering no
        impossibility is proven at a corner of its box unless ``plant`` (the true plant)
        reaches it at a vertex (:mod:`lpvtool.synth.mode_proof`).
    plant
        The true plant of a covering, where an impossibility is proven.

    Returns
    -------
    SynthesisResult
        The gains and the synthesis's own (re-verified) values.  Nothing is certified
        here: pass the gains to ``check``.

    Raises
    ------
    DesignError
        No finite LMI test applies (suggests ``scheduling:`` or ``--cover``).
    SynthesisInfeasible
        The synthesis LMIs have no solution, with the reason (``proven`` when an
        uncontrollable mode, B(θ) = 0 at a vertex of the plant itself that lies in the
        declared box, lies outside the requested region).
    SolverError
        The solver could not be run.
    """
    require_no_remainder(model.remainder, what="vertex-gain synthesis")
    if model.domain.kind == "discrete":
        return synthesize_discrete(model, options, synthesis_conditions(model))
    st = _setup(model, options)
    refuted = _region_refuted(model, options.region, st.modes, covering, plant)
    if refuted is not None:
        raise SynthesisInfeasible(refuted[0], proven=refuted[1])
    if options.objective == "l2_gain":
        return _l2(st)
    if options.objective == "lq_cost":
        return _lq(st)
    if options.objective == "decay":
        return _decay(st)
    if options.gamma is not None:
        return _feasible_gamma(st, options.gamma)
    found = _margin_at(st, options.region.decay)
    if found is None:
        raise SynthesisInfeasible(
            f"synthesis infeasible: no verified quadratically stabilising gains "
            f"({st.qs.kind} conditions, region {_region_text(options.region)}; the solver's word)"
        )
    return replace(
        found,
        problem=replace(found.problem, theorem=FEASIBLE_THEOREM),
    )
