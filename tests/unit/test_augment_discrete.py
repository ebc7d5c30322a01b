"""Eq. (35) in discrete time: z[k+1] = [[I, −Ts I], [εTs I, A]] z + [[0], [B]] u + B_ref x_d.

The discrete integral action of :mod:`lpvtool.design.augment`: its blocks, its exact reading,
the remainder of a discretised plant carried on the plant blocks only, the fixed point at
x = x_d, and dlqr on it approaching the continuous design as Ts → 0.
"""

from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg

from lpvtool.design.augment import augmented_model, augmented_model_vertices
from lpvtool.plant.discretize import discretize_zoh
from lpvtool.plant.model import LPVModel, build_model
from lpvtool.plant.time import discrete
from lpvtool.spec import load_spec

TS = 0.01
EPS = 0.01


@pytest.fixture(scope="module")
def plant() -> LPVModel:
    return build_model(load_spec("specs/mass_spring.yaml"))


@pytest.fixture(scope="module")
def sampled() -> LPVModel:
    return build_model(load_spec("specs/mass_spring.yaml"), domain=discrete(TS))


def test_the_discrete_blocks_are_the_rectangle_rule_and_the_euler_coupling(
    sampled: LPVModel,
) -> None:
    aug = augmented_model(sampled, EPS)
    assert aug.domain == discrete(TS)
    ts = float(Fraction(TS))
    eye = np.eye(2)
    for A, A_plant in zip(aug.at_vertices("A"), sampled.at_vertices("A"), strict=True):
        np.testing.assert_array_equal(A[:2, :2], eye)
        np.testing.assert_array_equal(A[:2, 2:], -ts * eye)
        np.testing.assert_allclose(A[2:, :2], EPS * ts * eye, rtol=1e-15)
        np.testing.assert_array_equal(A[2:, 2:], A_plant)
    vert = augmented_model_vertices(sampled, EPS)
    np.testing.assert_array_equal(vert.B_ref, np.vstack([ts * eye, np.zeros((2, 2))]))
    np.testing.assert_allclose(vert.A, aug.at_vertices("A"))


def test_the_exact_reading_agrees_with_the_symbolic_matrices(sampled: LPVModel) -> None:
    import dataclasses

    aug = augmented_model(sampled, EPS)
    assert aug.exact is not None
    symbolic = dataclasses.replace(aug, exact=None, _compiled={}, _enclosures={}, _coordinates={})
    theta = np.array([[1.0], [2.5], [3.0]])
    for name in ("A", "B", "C", "D", "Bw", "Dw"):
        np.testing.assert_allclose(
            aug.evaluate(name, theta), symbolic.evaluate(name, theta), rtol=1e-14
        )


def test_the_closed_loop_fixed_point_has_x_at_its_reference(sampled: LPVModel) -> None:
    vert = augmented_model_vertices(sampled, EPS)
    x_d = np.array([1.0, 0.0])
    for A, B, K in zip(vert.A, vert.B, vert.gains.K, strict=True):
        A_cl = A - B @ K
        assert max(abs(np.linalg.eigvals(A_cl))) < 1  # dlqr: Schur stable
        z = np.linalg.solve(np.eye(4) - A_cl, vert.B_ref @ x_d)
        np.testing.assert_allclose(z[2:], x_d, atol=1e-9)


def test_a_remainder_is_carried_on_the_plant_blocks_only(plant: LPVModel) -> None:
    zoh = discretize_zoh(plant, TS, degree=2)
    assert zoh.model.remainder is not None
    aug = augmented_model(zoh.model, EPS)
    assert aug.remainder is not None
    inner = zoh.model.remainder
    A = aug.remainder.bound("A", (4, 4))
    np.testing.assert_array_equal(A[2:, 2:], inner.bound("A", (2, 2)))
    assert not np.any(A[:2, :]) and not np.any(A[2:, :2])
    B = aug.remainder.bound("B", (4, 1))
    np.testing.assert_array_equal(B[2:], inner.bound("B", (2, 1)))
    assert not np.any(B[:2])
    assert "eq. (35)" in aug.remainder.source


def test_dlqr_on_the_discrete_eq_35_approaches_the_continuous_design(plant: LPVModel) -> None:
    """At Ts → 0 A_aug,d = I + Ts·A_aug,c + O(Ts²), and dlqr → the CARE's gain (same Q, R)."""
    continuous = augmented_model_vertices(plant, EPS)
    errors = []
    for Ts in (1e-2, 1e-3):
        A_c, B_c = plant.at_vertices("A"), plant.at_vertices("B")
        A_d = np.array([scipy.linalg.expm(a * Ts) for a in A_c])
        gamma = np.array(
            [
                np.linalg.solve(a, (ad - np.eye(2)) @ b)
                for a, ad, b in zip(A_c, A_d, B_c, strict=True)
            ]
        )
        model = _lti_vertices(plant, A_d, gamma, Ts)
        sampled = augmented_model_vertices(model, EPS)
        A_euler = np.eye(4) + Ts * continuous.A
        assert np.max(np.abs(sampled.A - A_euler)) < 10 * Ts**2
        errors.append(np.max(np.abs(sampled.gains.K - continuous.gains.K)))
    scale = np.max(np.abs(continuous.gains.K))
    assert errors[1] < 0.2 * errors[0] and errors[1] < 0.01 * scale


def _lti_vertices(plant: LPVModel, A: np.ndarray, B: np.ndarray, Ts: float) -> LPVModel:
    """A discrete model affine in θ through the given vertex matrices (one parameter)."""
    import dataclasses

    import sympy

    (theta,) = plant.symbols
    lo, hi = plant.polytope.lower[0], plant.polytope.upper[0]
    t = (theta - sympy.Rational(lo)) / sympy.Rational(hi - lo)

    def affine(M: np.ndarray) -> sympy.ImmutableMatrix:
        a0, a1 = (sympy.Matrix(np.vectorize(sympy.Rational)(m.astype(float))) for m in M)
        return sympy.ImmutableMatrix(a0 + (a1 - a0) * t)

    matrices = {**plant.matrices, "A": affine(A), "B": affine(B)}
    return dataclasses.replace(
        plant,
        matrices=matrices,
        domain=discrete(Ts),
        exact=None,
        _compiled={},
        _enclosures={},
        _coordinates={},
    )


def test_the_discrete_tracking_input_solves_x_equals_a_x_plus_b_u() -> None:
    """x_d = A x_d + B u_d in discrete time, not 0 = A x_d + B u_d."""
    from lpvtool.simulate.closed_loop import least_squares_ud

    A = np.array([[0.9, 0.1], [0.0, 0.8]])
    B = np.array([[0.0], [0.1]])
    x_d = np.array([1.0, 1.0])
    u_d, residual = least_squares_ud(A, B, x_d, domain=discrete(0.1))
    np.testing.assert_allclose(A @ x_d + B @ u_d, x_d)
    assert residual < 1e-12
    u_c, _ = least_squares_ud(A, B, x_d)
    assert not np.allclose(u_c, u_d)  # the continuous equation gives another input


DECLARED = """\
name: dt_track
time: {domain: discrete, sample_time: 0.1}
parameters:
  theta: [0, 1]
states: [x1, x2]
inputs: [u]
model:
  A: [[1, 0.1], ["-0.1*theta", 0.9]]
  B: [[0], [0.1]]
design: {method: lqr, Q: identity, R: 1}
simulations:
  track:
    t_final: 5
    parameters: {theta: "0.5"}
    controller: tracking3
    reference: {x_d: [1, 0]}
    epsilon: 0.1
"""


def test_check_certifies_the_discrete_integral_loop_of_a_declared_discrete_plant() -> None:
    """The discrete families prove the eq. (35) loop; every frozen θ is Schur (a peer check)."""
    from lpvtool.pipeline.run import check_spec, prepare
    from lpvtool.spec import parse_spec

    run = check_spec(prepare(parse_spec(DECLARED, file="dt_track.yaml"), "dt_track.yaml"))
    aug = run.augmented
    assert aug is not None and aug.result is not None and aug.model is not None
    assert aug.model.domain == discrete(0.1)
    statuses = {t.name: t.status for t in aug.result.tests}
    assert statuses["closed_loop_qs"] == "certified"
    K = aug.gains.K
    for theta in np.linspace(0.0, 1.0, 21):
        a = np.array([1.0 - theta, theta])  # α of eq. (8) on [0, 1]
        A = aug.model.evaluate("A", np.array([theta]))
        B = aug.model.evaluate("B", np.array([theta]))
        A_cl = A - B @ np.tensordot(a, K, axes=1)
        assert max(abs(np.linalg.eigvals(A_cl))) < 1
