"""Grid validation against the true closed loop, and frozen-θ analysis."""

import numpy as np
import pytest
from plants import NON_AFFINE_TRAP

from lpvtool.analysis import CheckOptions, run_check
from lpvtool.analysis.grid import check_on_grid, frozen_analysis, grid_data, theta_grid
from lpvtool.design import design_at_vertices
from lpvtool.lmi.families import LYAPUNOV
from lpvtool.lmi.relaxations.conditions import ConditionChoice
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec, parse_spec


def _setup(spec):
    model = build_model(spec)
    gains = design_at_vertices(model, spec.design)
    return model, gains


def _tests(result):
    return {t.name: t for t in result.tests}


def test_grid_takes_in_vertices_edges_and_interior():
    model, _ = _setup(load_spec("specs/buck.yaml"))
    th = theta_grid(model, 5)
    assert th.shape == (25, 2)
    for v in model.polytope.vertices:
        assert np.any(np.all(np.isclose(th, v), axis=1))
    assert np.any(np.all(np.isclose(th, [20.0, 1.55]), axis=1))  # the centre


def test_non_affine_trap_is_not_certified_and_says_why():
    """a(θ) = −1 + 8θ(1−θ): −1 at both ends, +1 in the middle."""
    model, gains = _setup(parse_spec(NON_AFFINE_TRAP, file="trap.yaml"))
    res = run_check(model, gains, CheckOptions())
    t = _tests(res)
    assert res.verdict == "refuted"
    assert t["closed_loop_qs"].status == "refuted"
    assert "at (theta=0.5) is unstable (max Re λ ≈ 1 in float64" in t["closed_loop_qs"].message
    # the paper's vertex test alone would pass: both vertices are −1
    assert t["closed_loop_qs.paper_vertex"].status == "vertex_only"
    assert t["closed_loop_qs.paper_vertex"].grid.passed is False
    assert res.frozen.at == {"theta": 0.5}
    assert res.frozen.max_real_part == pytest.approx(1.0)


def test_vertex_trap_paper_certificate_is_caught_by_the_grid():
    model, gains = _setup(load_spec("specs/vertex_trap.yaml"))
    t = _tests(run_check(model, gains, CheckOptions()))
    g = t["closed_loop_qs.paper_vertex"].grid
    assert g is not None and g.passed is False and g.at == {"theta": 0.5}


def test_certified_buck_tests_hold_on_the_grid():
    model, gains = _setup(load_spec("specs/buck.yaml"))
    t = _tests(run_check(model, gains, CheckOptions(gamma=500, grid=9)))
    for name in ("closed_loop_qs", "lq_cost", "l2_gain"):
        assert t[name].status == "certified"
        assert t[name].grid.passed is True
        assert t[name].grid.points == 81


def test_a_wrong_certificate_is_withdrawn_loudly(monkeypatch):
    """Pretend lpvtool had the paper's bug (vertex test with θ-dependent B)."""
    from lpvtool.analysis import run as stages  # where run_check looks the conditions up

    real = stages.choose_conditions

    def buggy(model, K, **kw):
        c = real(model, K, **kw)
        return ConditionChoice("vertex", c.coordinates, c.hypotheses, "buggy", c.n_vertices)

    monkeypatch.setattr(stages, "choose_conditions", buggy)
    model, gains = _setup(
        parse_spec(
            NON_AFFINE_TRAP.replace('"-1 + 8*theta*(1 - theta)"', "1")
            .replace("B: [[0]]", 'B: [["1 - 2*theta"]]')
            .replace("[[[0]], [[0]]]", "[[[2]], [[-2]]]"),
            file="t.yaml",
        )
    )
    res = run_check(model, gains, CheckOptions())
    t = _tests(res)
    assert t["closed_loop_qs"].status == "inconclusive"
    assert t["closed_loop_qs"].message.startswith("BUG")
    assert res.verdict == "inconclusive"  # exit 3, never a quiet pass


def test_check_on_grid_matches_pointwise_numpy():
    model, gains = _setup(load_spec("specs/buck.yaml"))
    g = grid_data(model, gains.K, 4)
    Q = np.array([[170.79, 2.881], [2.881, 1.144]])  # eq. (32)
    chk = check_on_grid(model, g, LYAPUNOV, Q)
    assert chk.passed is False  # eq. (32) is not a Lyapunov certificate (docs/examples.md)
    worst = max(np.linalg.eigvalsh(A @ Q + Q @ A.T)[-1] for A in g.A)
    assert worst > 0
    assert frozen_analysis(model, g).stable


def test_frozen_hinf_lower_bound_is_rigorous_and_tight_at_a_resonance():
    """A lightly damped mode peaks at ω ≈ 1: the interval bound sits just below ‖G‖∞."""
    from lpvtool.analysis.grid import frozen_hinf_lower_bound
    from lpvtool.numerics.hinf import hinf_norm

    spec = parse_spec(
        "name: r\nparameters: {theta: [0, 1]}\nstates: [x, v]\ninputs: [u]\n"
        'model: {A: [[0, 1], [-1, "-0.1 - 0.1*theta"]], B: [[0], [1]]}\n'
        "design: {method: gains, gains: [[[0, 0]], [[0, 0]]]}\n",
        file="r.yaml",
    )
    model, gains = _setup(spec)
    th = np.array([0.0])
    A, Bw = model.evaluate("A", th), model.evaluate("Bw", th)
    C, Dw = model.evaluate("C", th), model.evaluate("Dw", th)
    exact = hinf_norm(A, Bw, C, Dw, rtol=1e-12)
    assert exact.peak_frequency == pytest.approx(1.0, rel=0.01)
    lower = frozen_hinf_lower_bound(
        model, th, exact.peak_frequency, gains.K, controller=model.polytope
    )
    assert lower <= exact.upper
    assert lower == pytest.approx(exact.norm, rel=1e-9)


def test_above_the_cap_the_grid_is_a_sobol_sample_plus_vertices_and_edge_midpoints():
    from lpvtool.analysis.grid import theta_points

    model, gains = _setup(load_spec("specs/buck.yaml"))
    th, sampling = theta_points(model, 11, max_points=64)
    assert sampling.kind == "sobol" and sampling.sobol == 64
    assert sampling.vertices == 4 and sampling.edge_midpoints == 4
    assert th.shape == (72, 2) and sampling.points == 72
    p = model.polytope
    assert np.all(th >= p.lower) and np.all(th <= p.upper)
    for v in p.vertices:
        assert np.any(np.all(th == v, axis=1))
    assert np.any(np.all(np.isclose(th, [20.0, p.upper[1]]), axis=1))  # an edge midpoint
    again, _ = theta_points(model, 11, max_points=64)
    np.testing.assert_array_equal(th, again)  # reproducible
    g = grid_data(model, gains.K, 11, max_points=64)
    assert g.A.shape[0] == 72 and g.sampling == sampling
    assert "Sobol'" in sampling.describe()
    small, s2 = theta_points(model, 5, max_points=64)
    assert s2.kind == "tensor" and small.shape == (25, 2)
