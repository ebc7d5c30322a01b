"""Tests of lpvtool.design: LQR, pole placement and given gains at the vertices."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from lpvtool.cli import app
from lpvtool.design import (
    DesignOptions,
    GainResult,
    VertexGains,
    closed_loop_poles,
    design_gains,
    lqr_gain,
    place_gain,
)
from lpvtool.errors import DesignError, SolverError
from lpvtool.pipeline.run import design_for, prepare
from lpvtool.spec import parse_spec
from lpvtool.spec.types import DesignSpec

# --- plants -----------------------------------------------------------------

BUCK_C = 47e-6
BUCK_L = 0.01
BUCK_VERTICES = ((0.0, 0.1), (40.0, 0.1), (0.0, 3.0), (40.0, 3.0))  # (E, R), vertex order
BUCK_LABELS = tuple(f"vertex {i + 1} (E={e:g}, R={r:g})" for i, (e, r) in enumerate(BUCK_VERTICES))


def buck(E: float, R: float) -> tuple[np.ndarray, np.ndarray]:
    A = np.array([[-1 / (R * BUCK_C), 1 / BUCK_C], [-1 / BUCK_L, 0.0]])
    B = np.array([[0.0], [E / BUCK_L]])
    return A, B


def buck_vertices() -> tuple[np.ndarray, np.ndarray]:
    pairs = [buck(E, R) for E, R in BUCK_VERTICES]
    return np.stack([a for a, _ in pairs]), np.stack([b for _, b in pairs])


def mass_spring(theta: float, mass: float, damping: float) -> tuple[np.ndarray, np.ndarray]:
    """Paper Example 1: A(θ) = [[0, 1], [−θ/m, −b/m]], B = [[0], [1/m]]."""
    A = np.array([[0.0, 1.0], [-theta / mass, -damping / mass]])
    B = np.array([[0.0], [1.0 / mass]])
    return A, B


def random_system(seed: int, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.standard_normal((n, n)), rng.standard_normal((n, m))


def as_multiset_close(achieved, requested, tol):
    remaining = list(requested)
    for p in achieved:
        k = int(np.argmin([abs(p - q) for q in remaining]))
        assert abs(p - remaining[k]) <= tol * max(1.0, abs(remaining[k])), (achieved, requested)
        remaining.pop(k)


# --- LQR --------------------------------------------------------------------


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 4),
    m=st.integers(1, 2),
)
def test_lqr_matches_python_control_on_random_systems(seed, n, m):
    A, B = random_system(seed, n, m)
    rng = np.random.default_rng(seed + 1)
    M = rng.standard_normal((n, n))
    Q = M @ M.T + 0.1 * np.eye(n)
    N = rng.standard_normal((m, m))
    R = N @ N.T + 0.5 * np.eye(m)
    result = lqr_gain(A, B, Q, R, label="random")
    K_ref, S_ref, _ = control.lqr(A, B, Q, R)
    scale = max(1.0, float(np.max(np.abs(K_ref))))
    np.testing.assert_allclose(result.K, K_ref, rtol=1e-8, atol=1e-8 * scale)
    np.testing.assert_allclose(result.P, S_ref, rtol=1e-8, atol=1e-8 * np.max(np.abs(S_ref)))
    assert result.P is not None and np.allclose(result.P, result.P.T)
    assert all(p.real < 0 for p in result.poles_achieved)
    assert result.poles_achieved == closed_loop_poles(A, B, result.K)
    assert result.note is None


def test_lqr_seeded_loop_against_python_control():
    for seed in range(40):
        n, m = 1 + seed % 4, 1 + seed % 2
        A, B = random_system(1000 + seed, n, m)
        Q, R = np.eye(n), np.eye(m)
        K_ref, _, _ = control.lqr(A, B, Q, R)
        K = lqr_gain(A, B, Q, R, label=f"system {seed}").K
        np.testing.assert_allclose(K, K_ref, rtol=1e-8, atol=1e-10)


def test_lqr_buck_converter_vertices():
    A, B = buck_vertices()
    spec = DesignSpec(method="lqr", Q=np.eye(2), R=np.eye(1))
    gains = design_gains(A, B, spec, vertex_labels=BUCK_LABELS)
    assert gains.method == "lqr"
    assert gains.K.shape == (4, 1, 2)
    assert gains.labels == BUCK_LABELS
    for i, (E, _) in enumerate(BUCK_VERTICES):
        g = gains.gains[i]
        if E == 0:
            np.testing.assert_array_equal(g.K, np.zeros((1, 2)))
            assert g.note is not None
            assert BUCK_LABELS[i] in g.note and "B_i = 0" in g.note and "K_i = 0" in g.note
            # P is the Lyapunov solution A'P + PA + Q = 0
            assert g.P is not None
            residual = A[i].T @ g.P + g.P @ A[i] + np.eye(2)
            assert np.max(np.abs(residual)) < 1e-9 * np.linalg.norm(A[i]) * np.max(np.abs(g.P))
        else:
            K_ref, S_ref, _ = control.lqr(A[i], B[i], np.eye(2), np.eye(1))
            np.testing.assert_allclose(g.K, K_ref, rtol=1e-8)
            assert g.note is None
        assert g.poles_achieved == closed_loop_poles(A[i], B[i], g.K)
        assert all(p.real < 0 for p in g.poles_achieved)
    assert len(gains.notes) == 2


def test_lqr_numerically_zero_b_is_treated_as_zero():
    A, _ = buck(0.0, 0.1)
    B = np.array([[0.0], [1e-300]])
    g = lqr_gain(A, B, np.eye(2), np.eye(1), label="vertex 1 (E=0, R=0.1)")
    np.testing.assert_array_equal(g.K, 0.0)
    assert g.note is not None and g.note.startswith("vertex 1 (E=0, R=0.1)")


def test_lqr_tiny_b_next_to_a_tiny_a_is_not_zero_and_designs():
    # A = 1e-300·θ, B = 1e-300 is controllable at every θ: B is at the plant's own
    # scale, so no absolute floor may call it zero (issue 13).
    text = """
name: tiny
parameters: {th: [0, 1]}
states: [x]
inputs: [u]
model:
  A: [["1e-300*th"]]
  B: [[1e-300]]
design: {method: lqr}
"""
    gains = design_for(prepare(parse_spec(text, file="tiny.yaml"), "tiny.yaml"))
    K = [float(g.K[0, 0]) for g in gains.gains]
    assert K == pytest.approx([1.0, 1.0 + np.sqrt(2.0)], rel=1e-9)
    assert all(p.real < 0 for g in gains.gains for p in g.poles_achieved)


def test_zero_b_message_says_which_tolerance_decided():
    A = np.array([[0.2, 1.0], [0.0, -1.0]])
    with pytest.raises(DesignError, match=r"B_i = 0 \(B_i is exactly zero\)"):
        lqr_gain(A, np.zeros((2, 1)), np.eye(2), np.eye(1), label="v")
    with pytest.raises(DesignError, match=r"max \|B_i\| = 1e-300 is not above 1e-200.*zero_b_atol"):
        lqr_gain(A, np.array([[0.0], [1e-300]]), np.eye(2), np.eye(1), label="v")


def test_lqr_zero_b_with_unstable_a_is_an_error():
    A = np.array([[0.2, 1.0], [0.0, -1.0]])
    with pytest.raises(DesignError, match=r"vertex 2 \(E=0, R=3\).*B_i = 0.*not Hurwitz"):
        lqr_gain(A, np.zeros((2, 1)), np.eye(2), np.eye(1), label="vertex 2 (E=0, R=3)")


def test_lqr_pbh_failure_names_vertex_and_mode():
    A = np.array([[0.5, 0.0], [1.0, -1.0]])
    B = np.array([[0.0], [1.0]])
    label = "vertex 1 (E=0, R=0.1)"
    with pytest.raises(DesignError) as info:
        lqr_gain(A, B, np.eye(2), np.eye(1), label=label)
    text = str(info.value)
    assert text.startswith(label)
    assert "not stabilisable" in text
    assert "λ = 0.5" in text
    assert "[1, 0]" in text
    assert "Try" in text


def test_lqr_pbh_failure_complex_mode():
    A = np.zeros((3, 3))
    A[:2, :2] = [[0.1, 1.0], [-1.0, 0.1]]
    A[2, 2] = -1.0
    B = np.array([[0.0], [0.0], [1.0]])
    with pytest.raises(DesignError, match=r"λ = 0\.1\+1j \(and its conjugate\)"):
        lqr_gain(A, B, np.eye(3), np.eye(1), label="v")


def test_lqr_pbh_detects_defective_unreachable_mode_after_rotation():
    # Jordan block at λ = 1, unreachable; a rotation splits its computed eigenvalues
    # by about √ε, the PBH test at their mean still sees the rank drop.
    J = np.array([[1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])
    b = np.array([[0.0], [0.0], [1.0]])
    Qr, _ = np.linalg.qr(np.random.default_rng(3).standard_normal((3, 3)))
    A = Qr.T @ J @ Qr
    B = Qr.T @ b
    with pytest.raises(DesignError, match=r"not stabilisable.*λ = 1"):
        lqr_gain(A, B, np.eye(3), np.eye(1), label="v")


def test_lqr_stable_unreachable_mode_is_fine():
    A = np.array([[-0.5, 0.0], [1.0, 1.0]])
    B = np.array([[0.0], [1.0]])
    g = lqr_gain(A, B, np.eye(2), np.eye(1), label="v")
    K_ref, _, _ = control.lqr(A, B, np.eye(2), np.eye(1))
    np.testing.assert_allclose(g.K, K_ref, rtol=1e-8, atol=1e-12)


def test_lqr_imaginary_axis_mode_not_seen_by_q_is_an_error():
    A = np.array([[0.0, 1.0], [0.0, 0.0]])  # double integrator
    B = np.array([[0.0], [1.0]])
    with pytest.raises(DesignError, match=r"vertex 4.*no stabilising solution.*λ = 0"):
        lqr_gain(A, B, np.diag([0.0, 1.0]), np.eye(1), label="vertex 4")


def test_lqr_unstable_mode_not_seen_by_q_still_stabilised():
    # (Q^{1/2}, A) not detectable but no unobservable mode on the axis: the
    # stabilising CARE solution exists (it mirrors the pole).
    A = np.array([[1.0]])
    B = np.array([[1.0]])
    g = lqr_gain(A, B, np.zeros((1, 1)), np.eye(1), label="v")
    np.testing.assert_allclose(g.K, [[2.0]])
    np.testing.assert_allclose(g.poles_achieved, [-1.0])


@pytest.mark.parametrize(
    ("Q", "R", "pattern"),
    [
        (np.eye(3), np.eye(1), r"expected Q of shape \(2, 2\)"),
        (np.eye(2), np.eye(2), r"expected R of shape \(1, 1\)"),
        (np.array([[1.0, 1.0], [0.0, 1.0]]), np.eye(1), "symmetric"),
        (-np.eye(2), np.eye(1), "Q ⪰ 0"),
        (np.eye(2), np.zeros((1, 1)), "R ≻ 0"),
    ],
)
def test_lqr_bad_weights(Q, R, pattern):
    A, B = mass_spring(1.0, 2.0, 0.5)
    with pytest.raises(DesignError, match=pattern):
        lqr_gain(A, B, Q, R, label="vertex 1")


def test_lqr_solver_failure_is_a_design_error(monkeypatch):
    import scipy.linalg

    def boom(*args, **kwargs):
        raise np.linalg.LinAlgError("Failed to find a finite solution.")

    monkeypatch.setattr(scipy.linalg, "solve_continuous_are", boom)
    A, B = mass_spring(1.0, 2.0, 0.5)
    with pytest.raises(SolverError, match=r"vertex 7: the CARE solver failed"):
        lqr_gain(A, B, np.eye(2), np.eye(1), label="vertex 7")


def test_lqr_non_stabilising_care_solution_is_caught(monkeypatch):
    import scipy.linalg

    monkeypatch.setattr(scipy.linalg, "solve_continuous_are", lambda *a, **k: np.zeros((2, 2)))
    A = np.array([[0.3, 1.0], [0.0, -1.0]])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(SolverError, match=r"vertex 2: .*not stabilising.*0\.3"):
        lqr_gain(A, B, np.eye(2), np.eye(1), label="vertex 2")


def test_lqr_missing_weights():
    A, B = buck_vertices()
    with pytest.raises(DesignError, match="needs Q"):
        design_gains(A, B, DesignSpec(method="lqr", R=np.eye(1)), vertex_labels=BUCK_LABELS)


# --- pole placement ---------------------------------------------------------


@pytest.mark.parametrize(("mass", "damping"), [(2.0, 0.5), (1.0, 0.0), (5.0, 1.5), (0.3, 0.1)])
def test_place_paper_example_1_repeated_pole(mass, damping):
    pairs = [mass_spring(theta, mass, damping) for theta in (1.0, 3.0)]
    A = np.stack([a for a, _ in pairs])
    B = np.stack([b for _, b in pairs])
    spec = DesignSpec(method="place", poles=(-1.0, -1.0))
    gains = design_gains(A, B, spec, vertex_labels=("vertex 1 (θ=1)", "vertex 2 (θ=3)"))
    np.testing.assert_allclose(gains.K[0], [[mass - 1, 2 * mass - damping]], rtol=0, atol=1e-9)
    np.testing.assert_allclose(gains.K[1], [[mass - 3, 2 * mass - damping]], rtol=0, atol=1e-9)
    for g, label in zip(gains.gains, ("vertex 1 (θ=1)", "vertex 2 (θ=3)"), strict=True):
        assert g.poles_requested == (-1.0, -1.0)
        as_multiset_close(g.poles_achieved, [-1.0, -1.0], 1e-6)
        assert g.note is not None and label in g.note and "Ackermann" in g.note


def test_place_single_input_distinct_poles_uses_scipy():
    A, B = mass_spring(3.0, 2.0, 0.5)
    g = place_gain(A, B, (-1.0, -2.0), label="v")
    # s² + (b + k2)/m s + (θ + k1)/m = (s + 1)(s + 2)
    np.testing.assert_allclose(g.K, [[2 * 2.0 - 3.0, 3 * 2.0 - 0.5]], atol=1e-9)
    assert g.note is None


def test_place_buck_converter_energised_vertices():
    A, B = buck(40.0, 3.0)
    for poles in [(-2000.0, -5000.0), (-3000.0, -3000.0), (-3000 + 2000j, -3000 - 2000j)]:
        g = place_gain(A, B, poles, label="vertex 4 (E=40, R=3)")
        as_multiset_close(g.poles_achieved, poles, 1e-6)


@pytest.mark.parametrize("seed", range(10))
def test_place_two_inputs_distinct_poles(seed):
    A, B = random_system(200 + seed, 4, 2)
    poles = (-1.0, -2.0, -3.0 + 1.0j, -3.0 - 1.0j)
    g = place_gain(A, B, poles, label=f"vertex {seed}")
    as_multiset_close(g.poles_achieved, poles, 1e-8)
    assert g.poles_achieved == closed_loop_poles(A, B, g.K)
    assert g.note is None
    assert g.K.shape == (2, 4)


def test_place_two_inputs_double_pole_within_rank_b():
    A, B = random_system(7, 3, 2)
    g = place_gain(A, B, (-2.0, -2.0, -1.0), label="v")
    as_multiset_close(g.poles_achieved, (-2.0, -2.0, -1.0), 1e-8)


@pytest.mark.parametrize("seed", range(5))
def test_place_two_inputs_pole_repeated_more_than_rank_b(seed):
    A, B = random_system(300 + seed, 3, 2)
    g = place_gain(A, B, (-1.0, -1.0, -1.0), label="vertex 3")
    as_multiset_close(g.poles_achieved, (-1.0, -1.0, -1.0), 1e-3)
    assert g.note is not None and "single-input projection" in g.note


def test_place_repeated_pole_non_cyclic_a_needs_preliminary_feedback():
    # A = diag(1, 1, 2) is not cyclic: no single column B v makes (A, Bv)
    # controllable, so the projection needs a preliminary feedback F.
    A = np.diag([1.0, 1.0, 2.0])
    B = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    g = place_gain(A, B, (-1.0, -1.0, -1.0), label="v")
    as_multiset_close(g.poles_achieved, (-1.0, -1.0, -1.0), 1e-3)
    assert g.note is not None and "single-input projection" in g.note


def test_place_ackermann_condition_note():
    A, B = mass_spring(1.0, 2.0, 0.5)
    g = place_gain(A, B, (-1.0, -1.0), label="v", options=DesignOptions(ackermann_cond_warn=1.0))
    assert g.note is not None and "cond(𝒞)" in g.note and "numerically poor" in g.note


def test_place_uncontrollable_vertex_is_an_error():
    A = np.array([[-0.5, 0.0], [1.0, -1.0]])  # stable but the first mode is unreachable
    B = np.array([[0.0], [1.0]])
    with pytest.raises(DesignError) as info:
        place_gain(A, B, (-1.0, -2.0), label="vertex 3 (E=40, R=0.1)")
    text = str(info.value)
    assert text.startswith("vertex 3 (E=40, R=0.1)")
    assert "not controllable" in text and "λ = -0.5" in text and "[1, 0]" in text


def test_place_zero_b_vertex_is_an_error():
    A, B = buck_vertices()
    spec = DesignSpec(method="place", poles=(-3000.0, -4000.0))
    with pytest.raises(DesignError, match=r"vertex 1 \(E=0, R=0\.1\).*B_i = 0.*lqr"):
        design_gains(A, B, spec, vertex_labels=BUCK_LABELS)


def test_place_complex_pole_without_conjugate_is_an_error():
    A, B = mass_spring(1.0, 2.0, 0.5)
    with pytest.raises(DesignError, match=r"vertex 1.*conjugate pairs.*-1\+2j without -1-2j"):
        place_gain(A, B, (-1 + 2j, -1 + 2j), label="vertex 1")


@pytest.mark.parametrize("poles", [(-1.0,), (-1.0, -2.0, -3.0)])
def test_place_wrong_number_of_poles_is_an_error(poles):
    A, B = mass_spring(1.0, 2.0, 0.5)
    with pytest.raises(DesignError, match=rf"vertex 2: expected n = 2 poles.*found {len(poles)}"):
        place_gain(A, B, poles, label="vertex 2")


def test_place_unstable_requested_poles_give_a_note():
    A, B = mass_spring(1.0, 2.0, 0.5)
    g = place_gain(A, B, (1.0, -2.0), label="vertex 1")
    assert g.note is not None and "not Hurwitz" in g.note


def test_place_mismatch_is_reported(monkeypatch):
    import scipy.signal

    class Fake:
        gain_matrix = np.zeros((1, 2))

    monkeypatch.setattr(scipy.signal, "place_poles", lambda *a, **k: Fake())
    A, B = mass_spring(1.0, 2.0, 0.5)
    with pytest.raises(DesignError, match=r"vertex 5: the achieved poles are not the requested"):
        place_gain(A, B, (-1.0, -2.0), label="vertex 5")


# --- given gains ------------------------------------------------------------


def test_given_gains_non_hurwitz_vertex_is_a_note():
    pairs = [mass_spring(theta, 2.0, 0.5) for theta in (1.0, 3.0)]
    A = np.stack([a for a, _ in pairs])
    B = np.stack([b for _, b in pairs])
    good = np.array([[1.0, 3.5]])
    bad = np.array([[-4.0, 0.0]])  # θ + k1 < 0: a pole in the right half-plane
    spec = DesignSpec(method="gains", gains=(good, bad))
    gains = design_gains(A, B, spec, vertex_labels=("vertex 1 (θ=1)", "vertex 2 (θ=3)"))
    assert gains.gains[0].note is None
    as_multiset_close(gains.gains[0].poles_achieved, (-1.0, -1.0), 1e-6)
    note = gains.gains[1].note
    assert note is not None and note.startswith("vertex 2 (θ=3)") and "not Hurwitz" in note
    assert max(p.real for p in gains.gains[1].poles_achieved) > 0
    np.testing.assert_array_equal(gains.K, np.stack([good, bad]))


def test_given_gains_wrong_count_and_shape():
    pairs = [mass_spring(theta, 2.0, 0.5) for theta in (1.0, 3.0)]
    A = np.stack([a for a, _ in pairs])
    B = np.stack([b for _, b in pairs])
    labels = ("vertex 1", "vertex 2")
    with pytest.raises(DesignError, match="expected 2 matrices K_i.*found 1"):
        design_gains(A, B, DesignSpec("gains", gains=(np.zeros((1, 2)),)), vertex_labels=labels)
    with pytest.raises(
        DesignError, match=r"vertex 2: expected the given gain K_i of shape \(1, 2\)"
    ):
        design_gains(
            A,
            B,
            DesignSpec("gains", gains=(np.zeros((1, 2)), np.zeros((2, 1)))),
            vertex_labels=labels,
        )


# --- shapes and result objects ---------------------------------------------


def test_design_gains_shape_checks():
    A, B = buck_vertices()
    spec = DesignSpec(method="lqr", Q=np.eye(2), R=np.eye(1))
    with pytest.raises(DesignError, match="expected 4 vertex labels"):
        design_gains(A, B, spec, vertex_labels=BUCK_LABELS[:3])
    with pytest.raises(DesignError, match=r"expected B of shape \(4, 2, m\)"):
        design_gains(A, B[:3], spec, vertex_labels=BUCK_LABELS)
    with pytest.raises(DesignError, match=r"expected A of shape \(N, n, n\)"):
        design_gains(A[0], B, spec, vertex_labels=BUCK_LABELS)


def test_results_are_frozen_and_read_only():
    A, B = mass_spring(1.0, 2.0, 0.5)
    g = lqr_gain(A, B, np.eye(2), np.eye(1), label="v")
    with pytest.raises(dataclasses.FrozenInstanceError):
        g.K = np.zeros((1, 2))  # type: ignore[misc]
    with pytest.raises(ValueError):
        g.K[0, 0] = 1.0
    vg = VertexGains(method="lqr", gains=(g, g))
    assert vg.K.shape == (2, 1, 2)
    with pytest.raises(ValueError, match="poles_achieved"):
        GainResult(K=np.zeros((1, 2)), P=None, poles_requested=None, poles_achieved=(-1.0,))


def test_closed_loop_poles_sorted():
    A = np.diag([-3.0, -1.0, -2.0])
    B = np.zeros((3, 1))
    K = np.zeros((1, 3))
    assert closed_loop_poles(A, B, K) == (-3.0, -2.0, -1.0)
    A = np.array([[0.0, 1.0], [-5.0, -2.0]])
    poles = closed_loop_poles(A, np.zeros((2, 1)), np.zeros((1, 2)))
    assert poles[0].imag < 0 < poles[1].imag and poles[0] == poles[1].conjugate()


# --- issue 13, item 5: tolerances both scale-aware and absolute ---------------------------


def test_a_slow_stable_mode_of_a_large_plant_is_stable_not_unstable():
    """λ = −1e-9 next to λ = −1e3: unreachable, but stable, so no gain is needed for it."""
    A = np.diag([-1e-9, -1e3])
    B = np.array([[0.0], [1.0]])
    g = lqr_gain(A, B, np.eye(2), np.eye(1), label="vertex 1")
    assert max(p.real for p in g.poles_achieved) < 0


def test_zero_input_with_a_slow_stable_mode_gives_k_zero():
    A = np.diag([-1e-9, -1e3])
    g = lqr_gain(A, np.zeros((2, 1)), np.eye(2), np.eye(1), label="vertex 1")
    assert np.all(g.K == 0)
    assert g.note is not None and "A_i is Hurwitz" in g.note


def test_a_small_input_on_a_large_plant_is_an_input():
    """B = 1e-11 against A = 1e4 is not "zero": the plant is controllable and stabilisable."""
    g = lqr_gain(np.array([[1e4]]), np.array([[1e-11]]), np.eye(1), np.eye(1), label="v")
    assert g.poles_achieved[0].real < 0


def test_a_zero_input_unstable_vertex_says_which_tolerance_decided():
    with pytest.raises(DesignError, match="set by the"):
        lqr_gain(np.array([[1.0]]), np.zeros((1, 1)), np.eye(1), np.eye(1), label="vertex 1")


def test_design_errors_carry_the_spec_location():
    spec = parse_spec(
        "name: t\nparameters: {theta: [0, 1]}\nstates: [x]\ninputs: [u]\n"
        'model: {A: [[1]], B: [["theta"]]}\n'
        "design:\n  method: lqr\n  Q: identity\n  R: identity\n",
        file="t.yaml",
    )
    with pytest.raises(DesignError) as info:
        design_for(prepare(spec, "t.yaml"))
    assert str(info.value).startswith("t.yaml:7:")  # the design section
    assert ": design: vertex 1" in str(info.value)


NEAR_OVERFLOW = """
name: near_overflow
parameters: {th: [0, 1]}
states: [x]
inputs: [u]
model:
  A: [["1e308*th - 1e308"]]
  B: [[1]]
design: {method: lqr}
"""


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_check_near_overflow_warns_nothing_and_claims_nothing_unproven(tmp_path):
    # Entries at the float64 limit overflow in the balancing, the LMI matrices and
    # the eigenvalue bounds: lpvtool handles the non-finite values itself, so numpy's
    # warnings (with source paths) must not reach the user, nor an internal error (issue 13).
    file = tmp_path / "near_overflow.yaml"
    file.write_text(NEAR_OVERFLOW, encoding="utf-8")
    result = CliRunner().invoke(app, ["check", str(file)])
    out = result.output
    assert result.exit_code in (0, 1, 3), out
    assert result.exception is None or isinstance(result.exception, SystemExit), out
    assert "Warning" not in out and "internal error" not in out and ".py" not in out, out
    assert "verdict:" in out, out
