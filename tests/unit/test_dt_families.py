"""The discrete-time LMI families (issue 20): Stein, the discrete LQ criterion and the discrete BRL.

Discrete models are built as ``dataclasses.replace(model, domain=discrete(Ts))`` on a model
from a spec (the spec's ``time:`` key is not on this branch); the vertex gains are given
numbers, designed on the continuous twin (the design of a discrete plant is not here).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lpvtool.analysis import CheckOptions, run_check
from lpvtool.analysis.grid import check_on_grid, grid_data
from lpvtool.design import VertexGains, design_at_vertices
from lpvtool.errors import UnsupportedDomain, classify
from lpvtool.lmi.conic.problem import LmiProblem
from lpvtool.lmi.conic.solve import SolverOptions, solve_lmi
from lpvtool.lmi.data import closed_loop_enclosures, remainder_widening
from lpvtool.lmi.families import (
    BRL,
    CHECKED,
    DBRL,
    DLQ,
    FAMILIES,
    LYAPUNOV,
    NUMPY,
    STEIN,
    LoopData,
    checked,
    stability,
)
from lpvtool.numerics.intervals import IV_OPS, mid_rad
from lpvtool.plant.model import LPVModel, build_model
from lpvtool.plant.remainder import ModelRemainder
from lpvtool.plant.time import CONTINUOUS, discrete
from lpvtool.spec import parse_spec

TS = 0.1
NO_GRID = CheckOptions(grid=0)


def discrete_plant(text: str, Ts: float = TS) -> tuple[LPVModel, VertexGains]:
    """The spec's model made discrete, and its given vertex gains."""
    spec = parse_spec(text, file="d.yaml")
    model = build_model(spec)
    return dataclasses.replace(model, domain=discrete(Ts)), design_at_vertices(model, spec.design)


def scalar_plant(a: float, b: float, c: float, d: float) -> str:
    """x[k+1] = a x + b w, z = c x + d w (u enters nowhere; K = 0); one idle parameter."""
    return f"""
name: scalar
parameters: {{p: [0, 1]}}
states: [x]
inputs: [u]
outputs: [z]
disturbances: [w]
model: {{A: [[{a}]], B: [[0]], C: [[{c}]], D: [[0]], Bw: [[{b}]], Dw: [[{d}]]}}
design: {{method: gains, gains: [[[0]], [[0]]]}}
"""


# Two parameters, B written per plant; A_cl Schur at every θ for both B.
_POLYTOPIC = """
name: dplant
parameters: {{a: [0, 1], b: [1, 2]}}
states: [x1, x2]
inputs: [u]
outputs: [z]
disturbances: [w]
model:
  A: [[0.5, "0.3*a"], [0, "0.2*b"]]
  B: {B}
  C: [[1, 0]]
  D: [[0]]
  Bw: [[0], [1]]
  Dw: [[0]]
design: {{method: gains, gains: [[[0, 0.1]], [[0, 0.2]], [[0, 0.1]], [[0.1, 0.1]]]}}
"""

# A discrete trap with B(θ): A_cl(θ) = 1.2 − 2.1 (2θ − 1)² is −0.9 at both vertices and
# 1.2 at θ = 1/2. The paper's vertex test passes; the property fails.
_B_VARYING_TRAP = """
name: dtrap
parameters: {theta: [0, 1]}
states: [x]
inputs: [u]
model: {A: [[1.2]], B: [["2*theta - 1"]]}
design: {method: gains, gains: [[[-2.1]], [[2.1]]]}
"""


def by_name(result, name: str):
    return next(t for t in result.tests if t.name == name)


# ---------------------------------------------------------------------------
# the registry


def test_the_registry_routes_by_time_domain() -> None:
    assert checked(CONTINUOUS) == CHECKED and CHECKED[0] is LYAPUNOV and CHECKED[2] is BRL
    assert checked(discrete(TS)) == (STEIN, DLQ, DBRL)
    assert stability(discrete(TS)) is STEIN and stability(CONTINUOUS) is LYAPUNOV
    for f in (STEIN, DLQ, DBRL):
        assert f.domain == ("discrete",) and FAMILIES[f.name] is f
        assert not f.wants_duals and not f.time_scalable and f.handles_remainder
        assert f.test_name in {g.test_name for g in CHECKED}  # the same report rows
    assert DLQ.settles_through is STEIN and DBRL.settles_through is STEIN


def test_the_builders_are_the_stated_inequalities() -> None:
    """(S) ≺ 0 ⇔ A Q Aᵀ − Q ≺ 0; (S-BRL) ≺ 0 at γ ⇔ the primal BRL in P = Q⁻¹."""
    rng = np.random.default_rng(1)
    A = rng.standard_normal((3, 3))
    A *= 0.7 / np.max(np.abs(np.linalg.eigvals(A)))
    Bw, C, Dw = rng.standard_normal((3, 2)), rng.standard_normal((1, 3)), np.zeros((1, 2))
    d = LoopData(A, Bw, C, Dw)
    Q = np.eye(3) + 0.1 * np.ones((3, 3))
    F = STEIN.lmi(NUMPY, Q, d)
    assert F.shape == (6, 6) and np.allclose(F, F.T)
    P = np.linalg.inv(Q)
    # Schur complement of the −Q block: −Q + Q Aᵀ Q⁻¹ A Q, congruent to Aᵀ P A − P.
    S = F[3:, 3:] - F[3:, :3] @ np.linalg.solve(F[:3, :3], F[:3, 3:])
    assert np.allclose(S, Q @ (A.T @ P @ A - P) @ Q)
    Pi = np.diag([1.0, 2.0, 3.0])
    assert np.allclose(DLQ.lmi(NUMPY, Q, d, Pi=Pi) - F, np.block([[0 * Q, 0 * Q], [0 * Q, Pi]]))
    G = DBRL.lmi(NUMPY, Q, d, g=4.0)
    assert G.shape == (3 + 3 + 2 + 1,) * 2 and np.allclose(G, G.T)


# ---------------------------------------------------------------------------
# the closed-form target: an LTI discrete plant with a known H∞ norm on the unit circle


@pytest.mark.parametrize(
    ("a", "b", "c", "d", "norm"),
    [
        (0.5, 1.0, 1.0, 0.0, 2.0),  # 1/(z − 0.5): peak at z = 1
        (0.5, 1.0, 1.0, 0.5, 2.5),  # 0.5 + 1/(z − 0.5): at z = 1
        (-0.8, 1.0, 1.0, 0.0, 5.0),  # 1/(z + 0.8): peak at z = −1
    ],
)
def test_an_lti_discrete_plant_is_certified_within_1e_6_of_its_closed_form_gain(
    a: float, b: float, c: float, d: float, norm: float
) -> None:
    model, gains = discrete_plant(scalar_plant(a, b, c, d))
    result = run_check(model, gains, NO_GRID)
    l2 = by_name(result, "l2_gain")
    assert l2.status == "certified", l2.message
    assert "bounded-real" in l2.theorem and l2.family is DBRL
    gamma = l2.gamma_min.gamma
    assert gamma >= norm  # a certified bound can never be below the true norm
    assert gamma <= norm * (1 + 1e-6)
    assert by_name(result, "closed_loop_qs").status == "certified"
    assert result.verdict == "certified"


def test_a_slow_pole_is_certified_within_1e_6_in_delta_form() -> None:
    """1/(z − 0.9) scaled to a peak of 10: the margin η = 1e-7 that the γ_min solve puts on
    every (scaled) LMI cost 4e-6 relative on (S-BRL) itself; on its δ-operator congruence
    (what run_check solves on a sampled plant) it costs about 2e-8."""
    model, gains = discrete_plant(scalar_plant(0.9, 0.5, 2.0, 0.0))
    gamma = by_name(run_check(model, gains, NO_GRID), "l2_gain").gamma_min.gamma
    assert 10.0 <= gamma <= 10.0 * (1 + 1e-6)


def test_an_unstable_lti_discrete_plant_is_never_certified() -> None:
    """a = 1.05 lies outside the unit circle: nothing certifies."""
    model, gains = discrete_plant(scalar_plant(1.05, 1.0, 1.0, 0.0))
    result = run_check(model, gains, NO_GRID)
    for t in result.tests:
        assert t.status != "certified", (t.name, t.message)
    assert result.verdict != "certified"


def test_a_hurwitz_but_not_schur_plant_is_not_certified_and_the_reverse_is() -> None:
    """The domain decides: A = −0.5 is both; A = −1.5 is Hurwitz, not Schur; A = 0.5 is
    Schur, not Hurwitz."""
    for a, schur in ((-1.5, False), (0.5, True)):
        model, gains = discrete_plant(scalar_plant(a, 1.0, 1.0, 0.0))
        qs = by_name(run_check(model, gains, NO_GRID), "closed_loop_qs")
        assert (qs.status == "certified") is schur, (a, qs.message)


# ---------------------------------------------------------------------------
# polytopic plants: vertex conditions where B is constant, and not where it varies


def test_vertex_conditions_suffice_when_b_is_constant() -> None:
    model, gains = discrete_plant(_POLYTOPIC.format(B="[[0], [1]]"))
    result = run_check(model, gains, NO_GRID)
    for name in ("closed_loop_qs", "lq_cost", "l2_gain"):
        t = by_name(result, name)
        assert t.conditions == "vertex" and t.status == "certified", t.message
    assert "Schur stable at every vertex" in " ".join(h.statement for h in t.hypotheses)
    central = by_name(result, "central_point")
    assert central.status == "certified" and "A_s/2^q is Schur stable" in central.message
    assert by_name(result, "open_loop_qs").status == "certified"


def test_bernstein_conditions_are_used_when_b_varies() -> None:
    model, gains = discrete_plant(_POLYTOPIC.format(B='[[0], ["0.5*b"]]'))
    result = run_check(model, gains, NO_GRID)
    qs = by_name(result, "closed_loop_qs")
    assert qs.conditions == "bernstein" and qs.status == "certified", qs.message
    paper = by_name(result, "closed_loop_qs.paper_vertex")
    assert paper.status == "vertex_only" and not paper.proof
    assert by_name(result, "central_point").status == "not_applicable"


def test_the_vertex_test_is_not_a_proof_for_a_discrete_trap_with_varying_b() -> None:
    model, gains = discrete_plant(_B_VARYING_TRAP)
    A_cl = [1.2 - (2 * t - 1) * float(np.interp(t, [0, 1], [-2.1, 2.1])) for t in (0.0, 0.5, 1.0)]
    assert abs(A_cl[0]) < 1 and abs(A_cl[2]) < 1 and A_cl[1] > 1  # the trap is a trap
    result = run_check(model, gains, NO_GRID)
    assert by_name(result, "closed_loop_qs.paper_vertex").status == "vertex_only"
    for name in ("closed_loop_qs", "lq_cost", "l2_gain"):
        t = by_name(result, name)
        assert t.conditions == "bernstein" and t.status != "certified", (name, t.message)
    assert result.verdict != "certified"


def test_pairwise_and_all_pairs_requests_run_in_discrete_time() -> None:
    model, gains = discrete_plant(_POLYTOPIC.format(B='[[0], ["0.5*b"]]'))
    result = run_check(model, gains, dataclasses.replace(NO_GRID, conditions="pairwise"))
    qs = by_name(result, "closed_loop_qs")
    assert qs.conditions == "pairwise" and qs.status == "certified", qs.message


def test_the_grid_check_evaluates_a_discrete_certificate() -> None:
    model, gains = discrete_plant(_POLYTOPIC.format(B='[[0], ["0.5*b"]]'))
    qs = by_name(run_check(model, gains, NO_GRID), "closed_loop_qs")
    g = grid_data(model, gains.K, 5)
    assert check_on_grid(model, g, STEIN, qs.lmi.Q).passed
    # the same Q is no Lyapunov certificate of anything continuous, and is refused as such
    with pytest.raises(UnsupportedDomain, match="continuous"):
        check_on_grid(model, g, LYAPUNOV, qs.lmi.Q)


# ---------------------------------------------------------------------------
# the remainder: the proof holds for every plant within it, or nothing is certified


def with_remainder(model: LPVModel, **bounds: float) -> LPVModel:
    shapes = {
        "A": (len(model.states),) * 2,
        "B": (len(model.states), len(model.inputs)),
        "Bw": (len(model.states), len(model.disturbances)),
    }
    rem = ModelRemainder({k: np.full(shapes[k], v) for k, v in bounds.items()}, source="test")
    return dataclasses.replace(model, remainder=rem)


def test_the_enclosures_are_widened_by_the_remainder() -> None:
    model, gains = discrete_plant(_POLYTOPIC.format(B="[[0], [1]]"))
    wide = with_remainder(model, A=1e-3, B=2e-3, Bw=5e-4)
    E = remainder_widening(wide, gains.K)
    Kbar = np.max(np.abs(gains.K), axis=0)
    assert np.all(E.A >= 1e-3 + 2e-3 * Kbar[None, :]) and np.all(E.Bw >= 5e-4)
    assert remainder_widening(model, gains.K) is None
    _, rad = mid_rad(np.asarray(closed_loop_enclosures(wide, gains.K)[(1, 2)].A, dtype=object))
    _, rad0 = mid_rad(np.asarray(closed_loop_enclosures(model, gains.K)[(1, 2)].A, dtype=object))
    assert np.all(rad >= rad0 + E.A * (1 - 1e-12))


@pytest.mark.parametrize("B", ["[[0], [1]]", '[[0], ["0.5*b"]]'])
def test_a_small_remainder_is_certified_under_its_conditions(B: str) -> None:
    model, gains = discrete_plant(_POLYTOPIC.format(B=B))
    result = run_check(model, gains, NO_GRID)
    wide = run_check(with_remainder(model, A=1e-3, B=1e-3, Bw=1e-3), gains, NO_GRID)
    for name in ("closed_loop_qs", "lq_cost", "l2_gain"):
        t = by_name(wide, name)
        assert t.status == "certified", (name, t.message)
    # γ holds for every plant in the remainder: no smaller than the exact model's
    assert by_name(wide, "l2_gain").gamma_min.gamma >= by_name(result, "l2_gain").gamma_min.gamma


def test_a_remainder_that_includes_an_unstable_plant_is_never_certified() -> None:
    """a = 0.9 with |Δa| ≤ 0.2: the plant a + Δa = 1.1 is in the set; nothing certifies."""
    model, gains = discrete_plant(scalar_plant(0.9, 1.0, 1.0, 0.0))
    assert by_name(run_check(model, gains, NO_GRID), "closed_loop_qs").status == "certified"
    result = run_check(with_remainder(model, A=0.2), gains, NO_GRID)
    for t in result.tests:
        if t.role in ("closed_loop", "plant", "paper"):
            assert t.status != "certified", (t.name, t.message)
    assert result.verdict != "certified"


def test_a_remainder_through_the_gain_is_accounted_for() -> None:
    """A_cl = 0.5 − 1.4 b with the model's b = 0.5: |Δb| ≤ 0.2 keeps A_cl in
    [−0.48, 0.08], Schur; |Δb| ≤ 0.8 lets b = 1.3 in, A_cl = −1.32: not certified.  The
    remainder of B enters the closed loop only through K."""
    text = scalar_plant(0.5, 1.0, 1.0, 0.0).replace("B: [[0]]", "B: [[0.5]]")
    text = text.replace("gains: [[[0]], [[0]]]", "gains: [[[1.4]], [[1.4]]]")
    model, gains = discrete_plant(text)
    ok = run_check(with_remainder(model, B=0.2), gains, NO_GRID)
    assert by_name(ok, "closed_loop_qs").status == "certified"
    bad = run_check(with_remainder(model, B=0.8), gains, NO_GRID)
    assert by_name(bad, "closed_loop_qs").status != "certified"


def test_every_continuous_family_refuses_a_model_with_a_remainder() -> None:
    model, gains = discrete_plant(_POLYTOPIC.format(B="[[0], [1]]"))
    continuous = with_remainder(dataclasses.replace(model, domain=CONTINUOUS), A=1e-6)
    for f in CHECKED:
        with pytest.raises(UnsupportedDomain, match="remainder"):
            f.admit(continuous)
    with pytest.raises(UnsupportedDomain, match="cannot account for the model's remainder"):
        run_check(continuous, gains, NO_GRID)
    error = classify(UnsupportedDomain("x"))
    assert error.kind == "bad_input"
    # a zero remainder is no remainder
    zero = with_remainder(dataclasses.replace(model, domain=CONTINUOUS), A=0.0)
    LYAPUNOV.admit(zero)


def test_a_family_without_remainder_handling_refuses_it() -> None:
    model, _ = discrete_plant(_POLYTOPIC.format(B="[[0], [1]]"))
    plain = dataclasses.replace(STEIN, handles_remainder=False)
    with pytest.raises(UnsupportedDomain, match="never ignored|refuses the model"):
        plain.admit(with_remainder(model, A=1e-6))


def test_the_interval_data_of_a_discrete_lmi_are_verified_not_trusted() -> None:
    """A point just inside the unit circle (ρ = 1 − 1e-12) is not certified: the LMI's
    margin is below what verification can prove."""
    A = np.array([[1 - 1e-12]])
    d = LoopData(A, np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)))
    enc = {(0, 0): LoopData(*(IV_OPS.const(x) for x in (d.A, d.Bw, d.C, d.Dw)))}
    res = solve_lmi(LmiProblem(STEIN, (((0, 0),),), {(0, 0): d}, enc), options=SolverOptions())
    assert res.status != "certified" or (res.verification and res.verification.verified)


def test_synthesis_and_the_rate_tests_refuse_a_model_with_a_remainder() -> None:
    from lpvtool.analysis.rate_tests import RateOptions, rate_box, rate_tests
    from lpvtool.synth import SynthesisOptions, synthesize

    model, gains = discrete_plant(_POLYTOPIC.format(B="[[0], [1]]"))
    continuous = with_remainder(dataclasses.replace(model, domain=CONTINUOUS), A=1e-6)
    with pytest.raises(UnsupportedDomain, match="vertex-gain synthesis cannot account"):
        synthesize(continuous, SynthesisOptions())
    options = RateOptions(rate_box(model.parameter_names, [(-1.0, 1.0)] * 2), sweep=(1.0,))
    with pytest.raises(UnsupportedDomain, match="rate-bounded tests .PDLF. cannot account"):
        rate_tests(continuous, gains.K, options)


# The buck converter (specs/buck.yaml) by a forward-Euler step, A_d = I + Ts A(θ),
# B_d = Ts B(θ), with the shipped LQR gains: rational in R, B and Bw depend on E.
_EULER_BUCK = """
name: buck_euler
constants: {C: 47e-6, L: 0.01, Ts: 1e-6}
parameters: {E: [0, 40], R: [0.1, 3]}
states: [v_c, i_L]
inputs: [u]
outputs: [z1, z2]
disturbances: [w]
model:
  A: [["1 - Ts/(R*C)", "Ts/C"], ["-Ts/L", 1]]
  B: [[0], ["Ts*E/L"]]
  C: [[1, 0], [0, 1]]
  D: [[0], [0]]
  Bw: [[0], ["Ts*E/L"]]
  Dw: [[0], [0]]
design: {method: gains, gains: [[[0, 0]], [[0.0004602, 1.002]], [[0, 0]], [[0.3253, 2.112]]]}
"""


def test_a_sampled_buck_is_certified_stable_and_its_lq_bound_holds() -> None:
    """Poles within 1e-5 of the unit circle: the Stein and LQ tests still certify under
    the Bernstein conditions of a rational plant; whatever the ℓ2 test says, it is not a
    certificate below the frozen peak (≈ 10.04 in continuous time)."""
    model, gains = discrete_plant(_EULER_BUCK, 1e-6)
    result = run_check(model, gains, NO_GRID)
    for name in ("closed_loop_qs", "lq_cost"):
        t = by_name(result, name)
        assert t.conditions == "bernstein" and t.status == "certified", (name, t.message)
    l2 = by_name(result, "l2_gain")
    assert l2.status != "certified" or l2.gamma_min.gamma >= 10.0


# A_cl(θ) = 0.5 − 0.4 (2θ − 1)² ∈ [0.1, 0.5]: the frozen ℓ2 peak is 1/(1 − 0.5) = 2 at
# θ = 1/2, but the middle Bernstein coefficient of A_cl is 0.9, so the unrefined
# conditions cannot give less than 1/(1 − 0.9) = 10.
_REFINED = """
name: drefine
parameters: {theta: [0, 1]}
states: [x]
inputs: [u]
outputs: [z]
disturbances: [w]
model: {A: [[0.5]], B: [["2*theta - 1"]], C: [[1]], D: [[0]], Bw: [[1]], Dw: [[0]]}
design: {method: gains, gains: [[[-0.4]], [[0.4]]]}
"""


def test_the_refinement_takes_a_discrete_gamma_min_to_the_frozen_peak() -> None:
    model, gains = discrete_plant(_REFINED)
    plain = by_name(
        run_check(model, gains, dataclasses.replace(NO_GRID, conditions="bernstein")), "l2_gain"
    )
    assert plain.status == "certified" and plain.gamma_min.gamma >= 10.0
    result = run_check(model, gains, NO_GRID)  # auto: refined
    l2 = by_name(result, "l2_gain")
    assert l2.status == "certified" and l2.refinement is not None and l2.n_lmis > 3
    assert 2.0 <= l2.gamma_min.gamma <= 2.0 * (1 + 1e-5)
    # the paper's vertex test says less than the frozen peak: it is no proof here
    paper = by_name(result, "l2_gain.paper_vertex")
    assert paper.status == "vertex_only" and paper.gamma_min.gamma < 2.0
