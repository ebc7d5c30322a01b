"""H∞ norm (Bruinsma–Steinbuch): closed forms, python-control as a peer, invariants."""

import math
import warnings

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lpvtool.errors import ModelError, SolverError
from lpvtool.numerics.hinf import HinfResult, hinf_norm, hinf_norm_batch, sigma_max

PEER_RTOL = 1e-6


def _random_stable(rng, n, m, p, *, with_d):
    M = rng.standard_normal((n, n))
    shift = max(np.linalg.eigvals(M).real) + rng.uniform(0.05, 2.0)
    A = M - shift * np.eye(n)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) if with_d else np.zeros((p, m))
    return A, B, C, D


def _peer_norm(A, B, C, D):
    """control.norm(·, 'inf') on G padded to square with zero inputs/outputs.

    python-control 0.10 without slycot builds R = γ²I − DᵀD with I of size p (rows of D),
    which fails or is wrong when m ≠ p; zero columns/rows leave σ_max(G(jω)) unchanged.
    """
    n, m = B.shape
    p = C.shape[0]
    k = max(m, p)
    Bp = np.hstack([B, np.zeros((n, k - m))])
    Cp = np.vstack([C, np.zeros((k - p, n))])
    Dp = np.zeros((k, k))
    Dp[:p, :m] = D
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(control.norm(control.ss(A, Bp, Cp, Dp), p="inf", tol=1e-10))


def _random_cases():
    rng = np.random.default_rng(20240611)
    cases = []
    for i in range(30):
        n = int(rng.integers(1, 7))
        m = int(rng.integers(1, 4))
        p = int(rng.integers(1, 4))
        cases.append(_random_stable(rng, n, m, p, with_d=i % 3 == 0))
    return cases


RANDOM_CASES = _random_cases()


def _buck(R):
    Cap, L = 47e-6, 0.01
    B = np.array([[0.0], [40.0 / L]])
    K = np.array([[0.33, 2.1]])
    A = np.array([[-1.0 / (R * Cap), 1.0 / Cap], [-1.0 / L, 0.0]]) - B @ K
    return A, B, np.eye(2), np.zeros((2, 1))


def _assert_bracket(r: HinfResult, rtol=1e-8):
    assert r.stable
    assert r.lower <= r.norm <= r.upper
    assert r.upper <= (1 + 2 * rtol) * r.lower * (1 + 1e-14) or r.lower == 0.0


# --- python-control as a peer -------------------------------------------------------------


@pytest.mark.parametrize("case", range(len(RANDOM_CASES)))
def test_random_systems_agree_with_python_control(case):
    A, B, C, D = RANDOM_CASES[case]
    r = hinf_norm(A, B, C, D)
    _assert_bracket(r)
    assert r.norm == pytest.approx(_peer_norm(A, B, C, D), rel=PEER_RTOL)


@pytest.mark.parametrize("case", range(len(RANDOM_CASES)))
def test_random_systems_lower_bound_is_attained_and_beats_a_sweep(case):
    A, B, C, D = RANDOM_CASES[case]
    r = hinf_norm(A, B, C, D)
    # lower is σ_max at the reported frequency: a certified value, not an estimate.
    assert sigma_max(A, B, C, D, [r.peak_frequency])[0] == pytest.approx(r.lower, rel=1e-12)
    grid = np.concatenate([[0.0], np.logspace(-4, 4, 4001), [np.inf]])
    assert sigma_max(A, B, C, D, grid).max() <= r.upper * (1 + 1e-12)
    assert r.norm >= sigma_max(A, B, C, D, grid).max() * (1 - 2e-8)


@pytest.mark.parametrize("R", [0.1, 3.0])
def test_stiff_buck_like_systems_agree_with_python_control(R):
    A, B, C, D = _buck(R)
    assert max(np.linalg.eigvals(A).real) < 0
    r = hinf_norm(A, B, C, D)
    _assert_bracket(r)
    assert r.norm == pytest.approx(_peer_norm(A, B, C, D), rel=PEER_RTOL)
    grid = np.logspace(0, 8, 8001)
    assert sigma_max(A, B, C, D, grid).max() <= r.upper * (1 + 1e-12)


def test_stiff_system_with_poles_from_minus_10_to_minus_2e5():
    rng = np.random.default_rng(7)
    V = rng.standard_normal((3, 3))
    A = V @ np.diag([-10.0, -3e3, -2e5]) @ np.linalg.inv(V)
    B = rng.standard_normal((3, 2)) * 1e3
    C = rng.standard_normal((2, 3))
    D = np.array([[0.1, 0.0], [0.0, -0.2]])
    r = hinf_norm(A, B, C, D)
    _assert_bracket(r)
    assert r.norm == pytest.approx(_peer_norm(A, B, C, D), rel=PEER_RTOL)


# --- closed forms -------------------------------------------------------------------------


def test_first_order_lag_peaks_at_dc():
    r = hinf_norm([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    assert r.norm == pytest.approx(1.0, rel=1e-8)
    assert r.lower == pytest.approx(1.0, rel=1e-14)
    assert r.peak_frequency == 0.0


@pytest.mark.parametrize(("zeta", "wn"), [(0.05, 1.0), (0.05, 3.0), (1e-4, 50.0), (1e-6, 2e3)])
def test_lightly_damped_second_order_resonance(zeta, wn):
    A = np.array([[0.0, 1.0], [-(wn**2), -2 * zeta * wn]])
    B = np.array([[0.0], [wn**2]])
    C = np.array([[1.0, 0.0]])
    r = hinf_norm(A, B, C, [[0.0]])
    peak = 1 / (2 * zeta * math.sqrt(1 - zeta**2))
    assert r.norm == pytest.approx(peak, rel=1e-8)
    assert r.lower <= peak * (1 + 1e-12) <= r.upper * (1 + 1e-12)
    assert r.peak_frequency == pytest.approx(wn * math.sqrt(1 - 2 * zeta**2), rel=1e-3)


def test_pure_feedthrough_gives_sigma_max_of_d():
    D = np.array([[1.0, 2.0, 0.0], [0.5, -1.0, 3.0]])
    r = hinf_norm([[-2.0]], np.zeros((1, 3)), np.zeros((2, 1)), D)
    assert r.norm == pytest.approx(np.linalg.norm(D, 2), rel=1e-8)
    assert r.lower == pytest.approx(np.linalg.norm(D, 2), rel=1e-14)


def test_peak_at_infinity_is_reported_as_infinite_frequency():
    # (s + 0.5)/(s + 1): |G| rises from 0.5 at DC to 1 as ω → ∞.
    r = hinf_norm([[-1.0]], [[1.0]], [[-0.5]], [[1.0]])
    assert r.norm == pytest.approx(1.0, rel=1e-8)
    assert math.isinf(r.peak_frequency)


def test_zero_system_has_zero_norm():
    r = hinf_norm([[-1.0]], [[0.0]], [[1.0]], [[0.0]])
    assert (r.norm, r.lower, r.upper) == (0.0, 0.0, 0.0)


# --- instability --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "A",
    [
        [[1.0]],
        [[0.0]],
        [[0.0, 1.0], [-1.0, 0.0]],  # poles ±j on the axis
        [[-1.0, 0.0], [0.0, 1e-3]],  # one slow unstable mode
    ],
)
def test_not_hurwitz_gives_infinite_norm(A):
    n = len(A)
    r = hinf_norm(A, np.ones((n, 1)), np.ones((1, n)), [[0.0]])
    assert math.isinf(r.norm)
    assert not r.stable
    assert r.iterations == 0


# --- helpers, batch, validation -----------------------------------------------------------


def test_sigma_max_matches_pointwise_svd():
    A, B, C, D = RANDOM_CASES[4]
    w = np.array([[0.0, 0.3], [2.0, np.inf]])
    got = sigma_max(A, B, C, D, w)
    assert got.shape == w.shape
    for wi, gi in zip(w.ravel(), got.ravel(), strict=True):
        G = D if np.isinf(wi) else C @ np.linalg.solve(1j * wi * np.eye(len(A)) - A, B) + D
        assert gi == pytest.approx(np.linalg.svd(G, compute_uv=False)[0], rel=1e-12)


def test_sigma_max_at_a_pole_is_infinite():
    assert math.isinf(
        sigma_max([[0.0, 1.0], [-1.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]], [1.0])[0]
    )


def test_batch_matches_single_calls_and_broadcasts_shared_matrices():
    A = np.stack([_buck(R)[0] for R in (0.1, 3.0)] + [np.array([[1.0, 0.0], [0.0, -1.0]])])
    _, B, C, D = _buck(1.0)
    results = hinf_norm_batch(A, B, C, D)
    assert len(results) == 3
    for Ai, r in zip(A, results, strict=True):
        single = hinf_norm(Ai, B, C, D)
        assert (r.norm, r.lower, r.upper, r.stable) == (
            single.norm,
            single.lower,
            single.upper,
            single.stable,
        )
        assert r.peak_frequency == single.peak_frequency or math.isnan(single.peak_frequency)
    assert not results[2].stable


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (([[-1.0, 0.0]], [[1.0]], [[1.0]], [[0.0]]), "expected A square"),
        (([[-1.0]], [[1.0], [1.0]], [[1.0]], [[0.0]]), "expected B of shape (1, m)"),
        (([[-1.0]], [[1.0]], [[1.0, 2.0]], [[0.0]]), "expected C of shape (p, 1)"),
        (([[-1.0]], [[1.0]], [[1.0]], [[0.0, 1.0]]), "expected D of shape (1, 1)"),
        (([[np.nan]], [[1.0]], [[1.0]], [[0.0]]), "expected A to be finite"),
    ],
)
def test_malformed_input_says_expected_and_found(args, fragment):
    with pytest.raises(ModelError, match="found") as info:
        hinf_norm(*args)
    assert fragment in str(info.value)


def test_bad_options_are_rejected():
    with pytest.raises(ModelError, match="rtol"):
        hinf_norm([[-1.0]], [[1.0]], [[1.0]], [[0.0]], rtol=0.0)
    with pytest.raises(ModelError, match="max_iterations"):
        hinf_norm([[-1.0]], [[1.0]], [[1.0]], [[0.0]], max_iterations=0)
    with pytest.raises(ModelError, match=r"\(2, ·, ·\)"):
        hinf_norm_batch(np.stack([-np.eye(1)] * 2), np.ones((3, 1, 1)), [[1.0]], [[0.0]])


# --- invariants ---------------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 4),
    m=st.integers(1, 3),
    p=st.integers(1, 3),
    scale=st.floats(1e-3, 1e3),
)
def test_norm_invariants(seed, n, m, p, scale):
    rng = np.random.default_rng(seed)
    A, B, C, D = _random_stable(rng, n, m, p, with_d=bool(seed % 2))
    r = hinf_norm(A, B, C, D)
    # ‖Gᵀ‖∞ = ‖G‖∞ (dual realization), ‖cG‖∞ = c‖G‖∞, and a state similarity changes nothing.
    assert hinf_norm(A.T, C.T, B.T, D.T).norm == pytest.approx(r.norm, rel=1e-7)
    assert hinf_norm(A, scale * B, C, scale * D).norm == pytest.approx(scale * r.norm, rel=1e-7)
    T = rng.standard_normal((n, n)) + 3 * np.eye(n)
    Ti = np.linalg.inv(T)
    assert hinf_norm(Ti @ A @ T, Ti @ B, C @ T, D).norm == pytest.approx(r.norm, rel=1e-6)
    # Time scaling s → s/c: G(s/c) has the same peak value at c times the frequency.
    rc = hinf_norm(scale * A, scale * B, C, D)
    assert rc.norm == pytest.approx(r.norm, rel=1e-7)


def test_iteration_budget_exhausted_raises_with_advice():
    A = np.array([[0.0, 1.0], [-1.0, -0.1]])
    with pytest.raises(SolverError, match="max_iterations=1.*try a larger"):
        hinf_norm(A, [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]], max_iterations=1)


def _first_max(results):
    best, best_k = -np.inf, 0
    for k, r in enumerate(results):
        if r.norm > best:
            best, best_k = r.norm, k
        if not np.isfinite(best):
            break
    return best_k


@pytest.mark.parametrize("seed", range(6))
def test_hinf_max_over_equals_the_first_maximum_of_the_batch(seed):
    from lpvtool.numerics.hinf import hinf_max_over

    rng = np.random.default_rng(seed)
    M, n = 40, int(rng.integers(1, 5))
    A = rng.normal(size=(M, n, n)) - 3 * np.eye(n)
    A[5] = A[3]  # a tie: the first of equal systems is reported
    B = rng.normal(size=(n, 2))
    C = rng.normal(size=(M, 1, n))
    C[5] = C[3]
    D = np.zeros((1, 2))
    stable = np.array([np.max(np.linalg.eigvals(a).real) < 0 for a in A])
    A, C = A[stable], C[stable]
    results = hinf_norm_batch(A, B, C, D, rtol=1e-6)
    k, r = hinf_max_over(A, B, C, D, rtol=1e-6)
    ref = _first_max(results)
    assert r.norm == pytest.approx(results[ref].norm, rel=2e-6)
    assert results[k].norm == pytest.approx(results[ref].norm, rel=2e-6)


def test_hinf_max_over_reports_the_first_unstable_system():
    from lpvtool.numerics.hinf import hinf_max_over

    A = np.stack([-np.eye(2), np.diag([-1.0, 0.5]), np.diag([2.0, -1.0])])
    k, r = hinf_max_over(A, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)))
    assert k == 1 and not r.stable and math.isinf(r.norm)


def test_the_frozen_peak_searches_find_a_smooth_minimum() -> None:
    """The two local searches of lpvtool.analysis.frozen_peak, on functions with a known minimum."""
    from lpvtool.analysis.frozen_peak import golden_section, nelder_mead

    seen: list[float] = []

    def f1(x: float) -> float:
        seen.append(x)
        return (x - 0.3) ** 2

    golden_section(f1, 0.0, 1.0, xatol=1e-8, maxiter=200)
    assert len(seen) <= 202
    assert abs(min(seen, key=lambda x: (x - 0.3) ** 2) - 0.3) < 1e-7

    best: list[tuple[float, np.ndarray]] = []

    def f2(x: np.ndarray) -> float:
        assert np.all((x >= 0) & (x <= 1))  # the points stay in the box
        value = float((x[0] - 0.2) ** 2 + 3 * (x[1] - 0.7) ** 2 + (x[0] - 0.2) * (x[1] - 0.7))
        best.append((value, x.copy()))
        return value

    start = np.array([[0.9, 0.1], [1.0, 0.1], [0.9, 0.2]])
    nelder_mead(f2, start, xatol=1e-9, fatol=1e-14, maxfev=2000)
    value, x = min(best, key=lambda b: b[0])
    assert np.allclose(x, [0.2, 0.7], atol=1e-5) and value < 1e-9
    # a minimum outside the box ends on its corner
    edge: list[tuple[float, np.ndarray]] = []

    def f3(x: np.ndarray) -> float:
        value = float((x[0] - 2) ** 2 + (x[1] + 1) ** 2)
        edge.append((value, x.copy()))
        return value

    nelder_mead(f3, start, xatol=1e-9, fatol=1e-14, maxfev=2000)
    assert np.allclose(min(edge, key=lambda b: b[0])[1], [1.0, 0.0], atol=1e-6)
