"""Dependence classes, common coordinates and compiled evaluation."""

import numpy as np
import pytest
import sympy

from lpvtool.errors import ModelError
from lpvtool.model import build_model, classify_entries, common_coordinates
from lpvtool.spec import load_spec, parse_spec

E, R = sympy.symbols("E R", real=True)
V = np.array([[0, 0.1], [40, 0.1], [0, 3], [40, 3]], dtype=float)


@pytest.mark.parametrize(
    ("entries", "kind"),
    [
        ([sympy.Integer(3)], "constant"),
        ([2 * E + R, sympy.Integer(1)], "affine"),
        ([E * R, E], "multi_affine"),
        ([1 / R, E / R], "rational_multi_affine"),
        ([E**2], "other"),
        ([sympy.sin(E)], "other"),
        ([1 / (R**2)], "other"),
    ],
)
def test_classification(entries, kind):
    assert classify_entries(entries, (E, R), V).kind == kind


def test_common_denominator_that_vanishes_at_a_vertex_has_no_sign():
    # d = E·R is multi-affine, but it is 0 at the E = 0 vertices.
    dep = classify_entries([1 / R, 1 / E], (E, R), V)
    assert dep.kind == "rational_multi_affine"
    assert dep.denominator_sign == 0


def test_buck_dependence_and_denominator_signs():
    model = build_model(load_spec("specs/buck.yaml"))
    dep = model.dependence
    assert dep["A"].kind == "rational_multi_affine"
    assert str(dep["A"].denominator) == "R"
    assert dep["A"].denominator_at_vertices == pytest.approx((0.1, 0.1, 3.0, 3.0), abs=1e-16)
    assert dep["A"].denominator_sign == 1
    assert dep["B"].kind == "affine"
    assert dep["C"].kind == "constant"
    coords = common_coordinates(model, ("A", "B"))
    assert coords.kind == "beta"


def test_lambdify_matches_subs_on_many_points():
    model = build_model(load_spec("specs/buck.yaml"))
    rng = np.random.default_rng(1)
    p = model.polytope
    th = p.lower + rng.random((200, 2)) * (p.upper - p.lower)
    A = model.evaluate("A", th)
    assert A.shape == (200, 2, 2)
    for k in (0, 57, 199):
        exact = model.matrices["A"].subs({E: th[k, 0], R: th[k, 1]})
        np.testing.assert_allclose(A[k], np.array(exact, dtype=float), rtol=1e-13)
    # constant entries broadcast
    assert model.evaluate("C", th).shape == (200, 2, 2)


def test_theta_outside_box_is_an_error():
    model = build_model(load_spec("specs/buck.yaml"))
    with pytest.raises(ModelError, match="outside the parameter box"):
        model.evaluate("A", np.array([10.0, 0.0]))


def test_singular_model_is_reported_not_nan():
    text = """
name: s
parameters: {E: [0, 1], R: [0, 1]}
states: [x]
inputs: [u]
model: {A: [["-1/R"]], B: [[1]]}
design: {method: lqr}
"""
    model = build_model(parse_spec(text, file="s.yaml"))
    with pytest.raises(ModelError, match="not finite"):
        model.evaluate("A", np.array([0.5, 0.0]))
    coords = common_coordinates(model, ("A",))
    assert coords.kind == "none"


def test_public_api_is_exported():
    import lpvtool

    for name in lpvtool.__all__:
        assert getattr(lpvtool, name) is not None
    with pytest.raises(AttributeError):
        lpvtool.no_such_name  # noqa: B018
