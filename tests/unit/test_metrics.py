"""Settling time and overshoot of trajectories that start or end at 0 (issue 23, section 4)."""

from __future__ import annotations

import numpy as np
import pytest

from lpvtool.simulate.metrics import trajectory_metrics


def _metrics(y: np.ndarray, t: np.ndarray):
    x = y.reshape(-1, 1) if y.ndim == 1 else y
    return trajectory_metrics(t, x, np.zeros((t.size, 1)), None, ())


def test_a_state_that_starts_at_0_and_returns_settles_with_its_swing() -> None:
    # x = t e^{-t}: starts at 0, peaks at 1/e, ends at 4.5e-4. The band is 2 % of the
    # swing, so it settles where t e^{-t} < 0.02 · (1/e − x(t_end)) (t ≈ 5.9), not at
    # t_final, and it has no step to overshoot (it was 1.27e9 % on an aircraft spec).
    t = np.linspace(0.0, 10.0, 20001)
    y = t * np.exp(-t)
    m = _metrics(y, t)
    band = 0.02 * (np.max(np.abs(y - y[-1])))
    expected = t[np.flatnonzero(np.abs(y - y[-1]) > band)[-1] + 1]
    assert m.settling_time[0] == pytest.approx(expected)
    assert m.settling_time[0] < 7.0
    assert m.overshoot[0] is None


def test_a_state_regulated_from_its_initial_value_keeps_the_usual_figures() -> None:
    t = np.linspace(0.0, 10.0, 20001)
    y = np.exp(-t)
    m = _metrics(y, t)
    assert m.settling_time[0] == pytest.approx(-np.log(0.02 * (1 - y[-1]) + y[-1]), abs=1e-3)
    assert m.overshoot[0] == pytest.approx(0.0)


def test_a_step_with_overshoot_measures_it_against_the_step() -> None:
    t = np.linspace(0.0, 20.0, 40001)
    y = 1.0 - np.exp(-0.5 * t) * np.cos(2.0 * t)  # 0 → 1, overshoot ≈ e^{-π/4} ≈ 45.6 %
    m = _metrics(y, t)
    assert m.overshoot[0] == pytest.approx(100 * np.max(y - y[-1]) / (y[-1] - y[0]), rel=1e-9)
    assert 0.0 < m.settling_time[0] < 10.0


def test_a_state_at_rest_settles_at_once_and_has_no_overshoot() -> None:
    t = np.linspace(0.0, 1.0, 11)
    y = np.zeros_like(t)
    m = _metrics(y, t)
    assert m.settling_time[0] == 0.0
    assert m.overshoot[0] is None
