"""Property tests of the vertex order and α(θ) of eq. (8)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lpvtool.errors import ModelError
from lpvtool.plant.polytope import Polytope, alpha_from_theta, vertex_coordinates


@st.composite
def boxes(draw, max_q=4):
    q = draw(st.integers(1, max_q))
    lower = np.array(draw(st.lists(st.floats(-100, 100), min_size=q, max_size=q)))
    width = np.array(draw(st.lists(st.floats(1e-3, 100), min_size=q, max_size=q)))
    return lower, lower + width


@given(boxes())
def test_vertices_are_the_2q_corners_in_eq8_order(box):
    lower, upper = box
    V = vertex_coordinates(lower, upper)
    q = lower.size
    assert V.shape == (2**q, q)
    assert np.array_equal(V[0], lower)  # α_1 is the all-lower corner
    assert np.array_equal(V[-1], upper)
    for i, v in enumerate(V):
        for j in range(q):  # θ_1 varies fastest: bit j of i
            assert v[j] == (upper[j] if (i >> j) & 1 else lower[j])
    assert len({tuple(v) for v in V}) == 2**q


@given(boxes(), st.data())
def test_alpha_is_a_partition_of_unity_that_reproduces_theta(box, data):
    lower, upper = box
    s = np.array(data.draw(st.lists(st.floats(0, 1), min_size=lower.size, max_size=lower.size)))
    theta = lower + s * (upper - lower)
    a = alpha_from_theta(theta, lower, upper)
    assert np.all(a >= 0)
    assert a.sum() == pytest.approx(1.0, abs=1e-12)
    V = vertex_coordinates(lower, upper)
    np.testing.assert_allclose(a @ V, theta, rtol=1e-9, atol=1e-9 * np.max(np.abs(V)))


@given(boxes())
def test_alpha_at_a_vertex_is_a_unit_vector(box):
    lower, upper = box
    V = vertex_coordinates(lower, upper)
    A = alpha_from_theta(V, lower, upper)
    np.testing.assert_allclose(A, np.eye(len(V)), atol=1e-12)


@settings(max_examples=30)
@given(boxes(max_q=3), st.data())
def test_alpha_reproduces_multi_affine_functions(box, data):
    """Σ α_i f(θ_i) = f(θ) for f multi-affine (why vertex tests can be exact)."""
    lower, upper = box
    q = lower.size
    coef = np.array(data.draw(st.lists(st.floats(-5, 5), min_size=2**q, max_size=2**q)))

    def f(th):
        th = np.atleast_2d(th)
        bits = (np.arange(2**q)[:, None] >> np.arange(q)[None, :]) & 1
        monomials = np.prod(np.where(bits[None] == 1, th[:, None, :], 1.0), axis=2)
        return monomials @ coef

    s = np.array(data.draw(st.lists(st.floats(0, 1), min_size=q, max_size=q)))
    theta = lower + s * (upper - lower)
    V = vertex_coordinates(lower, upper)
    a = alpha_from_theta(theta, lower, upper)
    scale = max(1.0, float(np.max(np.abs(f(V)))))
    assert a @ f(V) == pytest.approx(f(theta)[0], abs=1e-8 * scale)


def test_alpha_vectorised_matches_pointwise():
    lower, upper = np.array([0.0, 0.1]), np.array([40.0, 3.0])
    rng = np.random.default_rng(0)
    th = lower + rng.random((50, 2)) * (upper - lower)
    A = alpha_from_theta(th, lower, upper)
    for k in range(50):
        np.testing.assert_allclose(A[k], alpha_from_theta(th[k], lower, upper))


def test_theta_outside_the_box_is_an_error():
    p = Polytope(("E", "R"), np.array([0.0, 0.1]), np.array([40.0, 3.0]))
    with pytest.raises(ModelError, match=r"R = 0 is outside the parameter box \[0.1, 3\]"):
        p.alpha(np.array([10.0, 0.0]))
    with pytest.raises(ModelError):
        p.alpha(np.array([np.nan, 1.0]))


def test_buck_vertex_labels_show_coordinates():
    p = Polytope(("E", "R"), np.array([0.0, 0.1]), np.array([40.0, 3.0]))
    assert p.labels == (
        "vertex 1 (E=0, R=0.1)",
        "vertex 2 (E=40, R=0.1)",
        "vertex 3 (E=0, R=3)",
        "vertex 4 (E=40, R=3)",
    )
    np.testing.assert_allclose(p.alpha(p.center), np.full(4, 0.25))
