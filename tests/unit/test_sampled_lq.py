"""The exact sampled-data LQ weights (Van Loan) and dlqr with their cross term (issue 20).

The peer is an independent integration: the continuous cost ∫ xᵀQx + uᵀRu dt of the held
loop is accumulated by ``solve_ivp`` over each sample interval, with u held, and must equal
x0ᵀPx0 of the dlqr design on the exact weights; that design's continuous cost is the least
among sampled controllers (below the plain dlqr's and the emulated continuous gain's).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from lpvtool.design.discrete import dlqr_gain, sampled_lq_weights
from lpvtool.design.lqr import lqr_gain

A = np.array([[0.0, 1.0], [-2.0, -0.3]])
B = np.array([[0.0], [1.0]])
Q, R = np.diag([1.0, 0.5]), np.array([[0.2]])
X0 = np.array([1.0, -0.5])


def _continuous_cost(K: np.ndarray, Ts: float, steps: int = 400) -> float:
    """∫ xᵀQx + uᵀRu dt of ẋ = Ax + Bu, u = −K x(t_k) held on [t_k, t_k+1), integrated."""
    x, total = X0.copy(), 0.0
    for _ in range(steps):
        u = -K @ x

        def rhs(_t: float, s: np.ndarray, u: np.ndarray = u) -> np.ndarray:
            xx = s[:2]
            return np.concatenate([A @ xx + B @ u, [xx @ Q @ xx + u @ R @ u]])

        sol = solve_ivp(rhs, (0.0, Ts), np.concatenate([x, [0.0]]), rtol=1e-11, atol=1e-13)
        x, total = sol.y[:2, -1], total + float(sol.y[2, -1])
    return total


@pytest.mark.parametrize("Ts", [0.1, 0.3])
def test_dlqr_on_the_exact_weights_is_the_sampled_data_optimum(Ts: float) -> None:
    A_d, B_d, Q_d, R_d, N = sampled_lq_weights(A, B, Q, R, Ts)
    np.testing.assert_allclose(A_d, scipy.linalg.expm(A * Ts), rtol=1e-12)
    exact = dlqr_gain(A_d, B_d, Q_d, R_d, label="v", N=N)
    cost = _continuous_cost(exact.K, Ts)
    assert exact.P is not None
    assert cost == pytest.approx(float(X0 @ exact.P @ X0), rel=1e-6)
    plain = dlqr_gain(A_d, B_d, Q, R, label="v")
    emulated = lqr_gain(A, B, Q, R, label="v")
    assert cost <= _continuous_cost(plain.K, Ts) * (1 + 1e-9)
    assert cost <= _continuous_cost(emulated.K, Ts) * (1 + 1e-9)


def test_the_exact_weights_tend_to_the_continuous_design_as_ts_goes_to_0() -> None:
    K_c = lqr_gain(A, B, Q, R, label="v").K
    gaps = []
    for Ts in (1e-2, 1e-3):
        A_d, B_d, Q_d, R_d, N = sampled_lq_weights(A, B, Q, R, Ts)
        np.testing.assert_allclose(Q_d / Ts, Q, atol=5 * Ts)
        np.testing.assert_allclose(R_d / Ts, R, atol=5 * Ts)
        assert np.abs(N / Ts).max() <= 5 * Ts
        gaps.append(np.abs(dlqr_gain(A_d, B_d, Q_d, R_d, label="v", N=N).K - K_c).max())
    assert gaps[1] < 0.2 * gaps[0] and gaps[1] < 1e-2
