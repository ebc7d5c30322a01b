"""The paper's worked examples, the choice of conditions, and known pairs for every LMI."""

from pathlib import Path

import numpy as np
import pytest
from plants import (
    ALL_PAIRS,
    DIFFERENT,
    NON_AFFINE_TRAP,
    PAIRWISE,
    RATIONAL_SAME_K,
    VERTEX,
    conditions_plant,
)

from lpvtool.analysis import CheckOptions, closed_loop_data, run_check
from lpvtool.design import design_at_vertices
from lpvtool.errors import ModelError, SpecError
from lpvtool.lmi import LoopData, SolverOptions, choose_conditions, solve_lmi, terms_for
from lpvtool.pipeline.run import check_options, check_spec, prepare
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec, parse_spec


def _setup(path_or_text, *, text=False):
    spec = parse_spec(path_or_text, file="t.yaml") if text else load_spec(path_or_text)
    model = build_model(spec)
    gains = design_at_vertices(model, spec.design)
    return spec, model, gains


def _by_name(result):
    return {t.name: t for t in result.tests}


# --- Example 1 (mass-spring), eqs. (15)–(19) -------------------------------------------


@pytest.mark.parametrize(("m", "b"), [(2.0, 0.5), (1.0, 0.2), (5.0, 1.5)])
def test_example_1_gains_and_interpolated_gain(m, b):
    text = f"""
name: ms
constants: {{m: {m}, b: {b}}}
parameters: {{theta: [1, 3]}}
states: [z, z_dot]
inputs: [u]
model:
  A: [[0, 1], ["-theta/m", "-b/m"]]
  B: [[0], ["1/m"]]
design: {{method: place, poles: [-1, -1]}}
"""
    _, model, gains = _setup(text, text=True)
    np.testing.assert_allclose(gains.K[0], [[m - 1, 2 * m - b]], atol=1e-9)
    np.testing.assert_allclose(gains.K[1], [[m - 3, 2 * m - b]], atol=1e-9)
    for theta in (1.0, 1.3, 2.0, 2.71, 3.0):
        K = model.polytope.interpolate(gains.K, np.array([theta]))
        np.testing.assert_allclose(K, [[m - theta, 2 * m - b]], atol=1e-9)  # eq. (19)
        Acl = model.evaluate("A", np.array([theta])) - model.evaluate("B", np.array([theta])) @ K
        np.testing.assert_allclose(Acl, [[0, 1], [-1, -2]], atol=1e-9)  # eq. (17): LTI


def test_example_1_is_certified_with_vertex_conditions():
    _, model, gains = _setup("specs/mass_spring.yaml")
    res = run_check(model, gains, CheckOptions())
    t = _by_name(res)
    assert res.verdict == "certified"
    assert t["closed_loop_qs"].conditions == "vertex"  # B is θ-free
    assert t["closed_loop_qs.paper_vertex"].proof is True
    # closed loop is s² + 2s + 1 with B = [0; 1/m], C = I: ‖G‖∞ = 1/m at ω = 0
    assert t["l2_gain"].gamma_min.gamma == pytest.approx(0.5, rel=1e-5)
    assert t["central_point"].status == "certified"


# --- Remark 3.1.2 --------------------------------------------------------------------


def test_remark_3_1_2_counterexample_is_not_certified():
    _, model, gains = _setup("specs/remark_3_1_2.yaml")
    for g in gains.gains:  # both vertex closed loops are Hurwitz
        assert max(p.real for p in g.poles_achieved) < 0
    res = run_check(model, gains, CheckOptions())
    t = _by_name(res)
    assert t["central_point"].central.hurwitz is False
    np.testing.assert_allclose(t["central_point"].central.A_s, [[0, -1], [-0.5, -4]])
    # frozen at the centre the closed loop is unstable, proven on interval enclosures
    assert t["closed_loop_qs"].status == "refuted"
    assert res.frozen_refutation is not None and res.frozen_refutation.proven
    assert res.verdict == "refuted"


# --- the vertex test is not a proof once B depends on θ -------------------------------


def test_vertex_test_passes_but_pairwise_fails_and_plant_is_unstable_inside():
    _, model, gains = _setup("specs/vertex_trap.yaml")
    t = _by_name(run_check(model, gains, CheckOptions(conditions="pairwise")))
    assert t["closed_loop_qs.paper_vertex"].status == "vertex_only"
    assert t["closed_loop_qs.paper_vertex"].proof is False
    assert t["closed_loop_qs"].conditions == "pairwise"
    assert t["closed_loop_qs"].status == "refuted"  # frozen θ = 0.5 is unstable
    # the truth: at θ = 0.5 the closed loop is +1
    th = np.array([0.5])
    K = model.polytope.interpolate(gains.K, th)
    acl = model.evaluate("A", th) - model.evaluate("B", th) @ K
    assert acl[0, 0] == pytest.approx(1.0)


def test_buck_needs_all_pairs_and_the_paper_vertex_test_is_labelled():
    _, model, gains = _setup("specs/buck.yaml")
    res = run_check(model, gains, CheckOptions(gamma=0.01, conditions="all_pairs"))
    t = _by_name(res)
    assert t["closed_loop_qs"].conditions == "all_pairs"
    assert t["closed_loop_qs"].n_lmis == 16
    assert t["closed_loop_qs"].status == "certified"
    assert t["closed_loop_qs.paper_vertex"].status == "vertex_only"
    # known discrepancy with eq. (32): γ = 0.01 is not certified under this reading
    # the frozen H∞ norm is far above 0.01: γ = 0.01 is refuted, not only uncertified
    assert t["l2_gain"].status == "refuted"
    assert t["l2_gain"].message.startswith("refuted: at θ frozen at")
    proven, vertex_only = t["l2_gain"].gamma_min.gamma, t["l2_gain.paper_vertex"].gamma_min.gamma
    assert vertex_only < proven  # the vertex test claims more than is proven
    assert proven == pytest.approx(423.34, rel=2e-3)
    assert vertex_only == pytest.approx(21.964, rel=2e-3)
    assert res.verdict == "refuted"


# --- conditions ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("A", "B", "gains", "expected"),
    [
        (*VERTEX, "vertex"),
        (*PAIRWISE, "pairwise"),
        (*ALL_PAIRS, "all_pairs"),
        (*RATIONAL_SAME_K, "vertex"),
        # a polynomial of degree 2: its exact Bernstein coefficients (degree 3 with K)
        ('[[0, 1], ["-a**2", -1]]', "[[0], [1]]", DIFFERENT, "bernstein"),
        ('[[0, 1], ["-sin(a)", -1]]', "[[0], [1]]", DIFFERENT, "not_applicable"),
    ],
)
def test_choice_of_conditions(A, B, gains, expected):
    _, model, g = _setup(conditions_plant(A, B, gains), text=True)
    request = expected if expected in ("pairwise", "all_pairs") else "auto"  # auto: Bernstein
    choice = choose_conditions(
        model, g.K, matrices=("A", "B"), gain_matrices=("B",), request=request
    )
    assert choice.kind == expected
    if expected == "bernstein":  # degree 2 in a, + 1 for K(θ): Π_k (d_k + 1) coefficients
        assert choice.degree[0] == 3
        assert len(choice.terms) == int(np.prod([d + 1 for d in choice.degree]))
        return
    assert (
        len(choice.terms)
        == {"vertex": 4, "pairwise": 10, "all_pairs": 16, "not_applicable": 0}[expected]
    )


def test_not_applicable_is_reported_with_its_reason():
    text = conditions_plant('[[0, 1], ["-sin(a)", -1]]', "[[0], [1]]", DIFFERENT)
    _, model, g = _setup(text, text=True)
    t = _by_name(run_check(model, g, CheckOptions()))
    assert t["closed_loop_qs"].status == "not_applicable"
    assert "fictitious parameters" in t["closed_loop_qs"].message


# --- known-feasible / known-infeasible pairs for every LMI family ---------------------


def _lti(A, B, C, D):
    arr = [np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, B, C, D)]
    return {(0, 0): LoopData(*arr)}


OPTS = SolverOptions()
ONE = terms_for("vertex", 1)


@pytest.mark.parametrize("solver", ["clarabel", "cvxopt"])
def test_first_order_lag_has_gamma_one(solver):
    data = _lti([[-1]], [[1]], [[1]], [[0]])  # G = 1/(s+1), ‖G‖∞ = 1
    opts = SolverOptions(solver=solver)
    assert solve_lmi("brl", ONE, data, minimise_gamma=True, options=opts).gamma == pytest.approx(
        1.0, rel=1e-5
    )
    assert solve_lmi("brl", ONE, data, gamma=1.1, options=opts).status == "certified"
    assert solve_lmi("brl", ONE, data, gamma=0.9, options=opts).status == "infeasible"


def test_lyapunov_and_lq_pairs():
    stable = _lti([[-1, 2], [0, -3]], [[1], [0]], np.eye(2), [[0], [0]])
    unstable = _lti([[0.1, 2], [0, -3]], [[1], [0]], np.eye(2), [[0], [0]])
    assert solve_lmi("lyapunov", ONE, stable, options=OPTS).status == "certified"
    assert solve_lmi("lyapunov", ONE, unstable, options=OPTS).status == "infeasible"
    assert solve_lmi("lq", ONE, stable, Pi=np.eye(2), options=OPTS).status == "certified"
    assert solve_lmi("lq", ONE, unstable, Pi=np.eye(2), options=OPTS).status != "certified"


def test_certificate_properties_on_buck():
    _, model, gains = _setup("specs/buck.yaml")
    data = closed_loop_data(model, gains.K)
    terms = terms_for("all_pairs", 4)
    res = solve_lmi("lyapunov", terms, data, options=OPTS)
    assert res.status == "certified"
    Q = res.Q
    assert np.all(np.linalg.eigvalsh(Q) > 0)
    for ((i, j),) in terms:
        G = data[(i, j)].A
        assert np.linalg.eigvalsh(G @ Q + Q @ G.T)[-1] < 0
    assert res.verification.q_condition < 1e6


def test_infeasibility_is_proven_by_a_checked_dual_certificate():
    """Remark 3.1.2's vertex pair has no common Q; the duals prove it in float64."""
    data = {
        (0, 0): LoopData(
            np.array([[0.0, 1], [-1, -2]]), np.zeros((2, 1)), np.eye(2), np.zeros((2, 1))
        ),
        (1, 1): LoopData(
            np.array([[0.0, -2], [0.5, -2]]), np.zeros((2, 1)), np.eye(2), np.zeros((2, 1))
        ),
    }
    res = solve_lmi("lyapunov", terms_for("vertex", 2), data, options=OPTS)
    assert res.status == "infeasible"
    assert res.dual is not None and res.dual.proven
    assert res.dual.m_min_eigenvalue > 0


def test_each_lmi_reports_its_worst_eigenvalue():
    _, model, gains = _setup("specs/buck.yaml")
    data = closed_loop_data(model, gains.K)
    res = solve_lmi("lyapunov", terms_for("all_pairs", 4), data, options=OPTS)
    eigs = res.verification.eigenvalues
    assert len(eigs) == 16 and max(eigs) < 0
    assert max(eigs) == pytest.approx(res.verification.worst_eigenvalue)


# --- method: gains with a covering: the count is checked against the scheduled box --------

COVERED_GAINS = """\
name: cov
parameters: {theta: [1, 2]}
states: [x]
inputs: [u]
model: {A: [["-theta**2"]], B: [["theta**3"]]}
design:
  method: gains
  gains: [GAINS]
"""


def test_gains_with_cover_are_counted_on_the_covering_box():
    """theta² and theta³ become ρ_1, ρ_2: 4 vertices where the plant's box has 2."""
    four = parse_spec(COVERED_GAINS.replace("GAINS", "[[1]], [[1]], [[1]], [[1]]"), file="c.yaml")
    prepared = prepare(four, "c.yaml", cover=True)
    assert prepared.model.polytope.n_vertices == 4
    two = parse_spec(COVERED_GAINS.replace("GAINS", "[[1]], [[1]]"), file="c.yaml")
    assert prepare(two, "c.yaml").model.polytope.n_vertices == 2
    with pytest.raises(SpecError) as info:
        prepare(two, "c.yaml", cover=True)
    err = info.value
    assert err.path == "design.gains" and err.line == 8
    assert "the box of the automatic covering (rho_1, rho_2)" in str(err)
    assert "expected 4" in str(err) and "2^q = 4 for q = 2" in str(err)
    with pytest.raises(SpecError, match="the box of the declared parameters"):
        prepare(four, "c.yaml")


# --- issue 13: say exactly what was proven ---------------------------------------------

#: Issue 13's example (A = −1, B = 1 − 2θ, K = ±5): QS holds, the pairwise conditions fail.
TANAKA = Path(__file__).parents[1] / "data" / "bernstein" / "issue13.yaml"
MAIN = ("closed_loop_qs", "lq_cost", "l2_gain")


def test_infeasible_pairwise_conditions_do_not_claim_the_closed_loop_fails():
    """A − B K(θ) = −1 − 5(1 − 2θ)² ≤ −1: Q = 1 proves QS, but G12 + G21 = 8 > 0."""
    _, model, gains = _setup(TANAKA)
    res = run_check(model, gains, CheckOptions(conditions="pairwise"))
    t = _by_name(res)
    assert res.verdict == "conditions_infeasible"
    for name in MAIN:
        assert t[name].conditions == "pairwise"
        assert t[name].status == "conditions_infeasible", t[name].message
        assert t[name].message.startswith("conditions infeasible: the pairwise LMI conditions")
        assert "does not show that the closed loop fails" in t[name].message
        assert "refuted" not in t[name].message
    assert res.frozen is not None and res.frozen.stable


def test_the_docs_state_what_each_status_proves_as_the_code_says_it():
    _, model, gains = _setup(TANAKA)
    options = CheckOptions(conditions="pairwise")
    message = _by_name(run_check(model, gains, options))["closed_loop_qs"].message
    readme = " ".join(open("docs/statuses.md", encoding="utf-8").read().split())
    claim = message.split(" (")[0].replace("the pairwise LMI", "the {kind} LMI")
    assert f'"{claim}"' in readme
    for status in (
        "certified",
        "conditions_infeasible",
        "refuted",
        "inconclusive",
        "not_applicable",
        "vertex_only",
    ):
        assert f"- `{status}`" in readme
    _, model, gains = _setup(NON_AFFINE_TRAP, text=True)
    refuted = _by_name(run_check(model, gains, CheckOptions()))["closed_loop_qs"].message
    assert refuted.startswith("refuted: the frozen closed loop A(θ) − B(θ)K(θ) at (")
    assert "so no LPV certificate can exist" in readme and "the inertia theorem" in readme
    flat = " ".join(refuted.split())
    assert "proven on interval enclosures of the plant and controller" in flat
    assert "(the inertia theorem)" in flat and "so no LPV certificate can exist" in flat


def test_a_frozen_instability_proven_on_intervals_refutes():
    _, model, gains = _setup(NON_AFFINE_TRAP, text=True)
    res = run_check(model, gains, CheckOptions())
    assert res.verdict == "refuted"
    assert res.frozen_refutation is not None and res.frozen_refutation.proven
    assert res.frozen_refutation.at == {"theta": 0.5}
    assert res.frozen_refutation.max_real_part == pytest.approx(1.0)
    assert all(_by_name(res)[n].status == "refuted" for n in MAIN)


CANCELLATION = """\
name: cancellation
parameters: {theta: [0, 1]}
states: [x]
inputs: [u]
model: {A: [["4e20*theta - abs((theta + 1e20)**2 - (theta - 1e20)**2) - 1"]], B: [[0]]}
design: {method: gains, gains: [[[0]], [[0]]]}
"""


def test_a_float64_instability_is_no_refutation_when_intervals_disagree():
    """A is exactly −1; float64 evaluates it as 4e20·θ − 1."""
    _, model, gains = _setup(CANCELLATION, text=True)
    res = run_check(model, gains, CheckOptions())
    assert res.frozen is not None and res.frozen.unstable  # the float64 screen is fooled
    assert res.frozen_refutation is not None and not res.frozen_refutation.proven
    assert res.frozen_refutation.max_real_part == pytest.approx(-1.0)
    assert res.verdict != "refuted"
    for t in res.tests:
        assert t.status != "refuted"
        assert "no LPV certificate can exist" not in t.message
    assert "this is not a refutation" in _by_name(res)["closed_loop_qs"].message


@pytest.mark.parametrize("gamma", [0.50000001, 1e300])
def test_gamma_at_the_edge_and_far_above_it_is_certified(gamma):
    """mass_spring: ‖G‖∞ = 0.5 exactly; a certified γ_min ≤ γ certifies γ."""
    _, model, gains = _setup("specs/mass_spring.yaml")
    res = run_check(model, gains, CheckOptions(gamma=gamma))
    l2 = _by_name(res)["l2_gain"]
    assert l2.status == "certified", l2.message
    assert res.verdict == "certified"
    assert f"at γ = {gamma:.17g}".rstrip("0") in l2.message or f"at γ = {gamma:g}" in l2.message
    assert "solver's word" not in l2.message


def test_gamma_edge_message_tells_gamma_from_gamma_min():
    _, model, gains = _setup("specs/mass_spring.yaml")
    l2 = _by_name(run_check(model, gains, CheckOptions(gamma=0.50000001)))["l2_gain"]
    assert "at γ = 0.50000001:" in l2.message
    shown = l2.message.split("smallest certified γ = ")[1]
    assert shown != "0.5" and float(shown) != 0.50000001
    assert float(shown) == pytest.approx(l2.gamma_min.gamma, rel=1e-6)


def test_gamma_below_the_frozen_norm_is_refuted():
    _, model, gains = _setup("specs/mass_spring.yaml")
    res = run_check(model, gains, CheckOptions(gamma=0.4999))
    l2 = _by_name(res)["l2_gain"]
    assert l2.status == "refuted"
    assert l2.message.startswith("refuted: at θ frozen at (")
    assert "> γ = 0.4999" in l2.message
    assert res.verdict == "refuted"


def test_marginal_wording_names_the_error_bound():
    text = NON_AFFINE_TRAP.replace('"-1 + 8*theta*(1 - theta)"', "0")
    _, model, gains = _setup(text, text=True)
    res = run_check(model, gains, CheckOptions())
    qs = _by_name(res)["closed_loop_qs"]
    assert "zero to within rounding" not in qs.message
    assert "lies within the eigenvalue error bound" in qs.message
    assert res.verdict != "refuted"


def test_model_errors_carry_the_spec_location_of_the_parameter():
    spec = parse_spec(
        "name: pole\nparameters: {theta: [-1, 1]}\nstates: [x]\ninputs: [u]\n"
        'model: {A: [["-1 + sin(1/theta)"]], B: [[1]]}\n'
        "design: {method: lqr, Q: identity, R: identity}\n",
        file="pole.yaml",
    )
    with pytest.raises(ModelError) as info:
        prepared = prepare(spec, "pole.yaml")
        check_spec(prepared, check_options(prepared, grid=3))
    # Located at the entry itself (line 5 is the model), with the text as written.
    assert str(info.value).startswith("pole.yaml:5:")
    assert "model.A[0][0]: A[0][0] = '-1 + sin(1/theta)' is not finite at (theta=0)" in str(
        info.value
    )


def test_a_conservatism_ratio_below_one_says_why():
    """mass_spring: γ_min = 0.5000003 against the frozen 0.5000005 (rtol 1e-6): equal."""
    _, model, gains = _setup("specs/mass_spring.yaml")
    c = _by_name(run_check(model, gains, CheckOptions()))["l2_gain"].conservatism
    assert c is not None and c.ratio < 1
    assert c.note is not None and "within the accuracy of the frozen H∞ norm" in c.note


def test_a_paper_vertex_gamma_below_the_frozen_bound_is_no_bug_report():
    """The paper's vertex test is not a proof with B(θ): its γ below ‖G‖∞ is no contradiction."""
    path = TANAKA
    run = check_spec(prepare(load_spec(path), str(path)))
    paper = next(t for t in run.result.tests if t.name == "l2_gain.paper_vertex")
    assert paper.status == "vertex_only" and not paper.proof
    assert "BUG" not in paper.message and "please report" not in paper.message
    assert "not a proof for this plant" in paper.message
    assert paper.conservatism is not None and paper.conservatism.ratio < 1
    assert "not a proof" in (paper.conservatism.note or "")
