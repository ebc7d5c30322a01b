"""tracking1 (eq. 33) and tracking3 (eq. 35) on a discrete controller (issue 20).

The discrete forms (docs/simulation.md, "tracking1 and tracking3 in discrete time"): the
steady-state discrete LQ tracker with its costate run forward, and the accumulator of the
discrete eq. (35) with dlqr gains. On the exact zoh discretisation A_d = exp(A Ts) of a
constant plant with dlqr at Ts, the difference equation approaches the continuous run as
Ts → 0, in the states and in the controller states, with a gap of order Ts.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import plants
import pytest
import scipy.linalg

from lpvtool.design import design_at_vertices
from lpvtool.plant.model import build_model
from lpvtool.plant.time import discrete
from lpvtool.simulate import simulate
from lpvtool.simulate.sampled import SampledData
from lpvtool.spec import parse_spec
from lpvtool.spec.types import Spec

A_C = np.array([[0.0, 1.0], [-2.0, -0.3]])
B_C = np.array([[0.0], [1.0]])
T_FINAL = 12.0


def _zoh(A: np.ndarray, B: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    n, m = B.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = A, B
    E = scipy.linalg.expm(big * Ts)
    return E[:n, :n], E[:n, n:]


def _spec(A: np.ndarray, B: np.ndarray, kind: str, mode: str = "measured") -> Spec:
    sims = f"""  run:
    t_final: {T_FINAL}
    x0: [0.2, 0]
    parameters: {{p: 0.5}}
    controller: {kind}
    scheduling: {mode}
    reference: {{x_d: [0.5, 0]}}
    epsilon: 0.05
"""
    spec = parse_spec(plants.lti_plant(A, B, [[1.0, 1.0]], sims), file="lti.yaml")
    lqr = dataclasses.replace(spec.design, method="lqr", gains=None, Q=np.eye(2), R=np.eye(1))
    return dataclasses.replace(spec, design=lqr)


def _gaps(kind: str, Ts: float, mode: str = "measured") -> tuple[float, float]:
    """Relative gaps (states, controller states) of the discrete run against the continuous."""
    spec_c = _spec(A_C, B_C, kind, mode)
    model_c = build_model(spec_c)
    (sc,) = spec_c.simulations
    tight = dataclasses.replace(sc.solver, samples=round(T_FINAL / Ts) + 1, rtol=1e-10, atol=1e-12)
    gains_c = design_at_vertices(model_c, spec_c.design)
    (cont,) = simulate(
        model_c, gains_c, dataclasses.replace(sc, solver=tight), design=spec_c.design
    ).runs
    spec_d = _spec(*_zoh(A_C, B_C, Ts), kind, mode)
    model_d = dataclasses.replace(build_model(spec_d), domain=discrete(Ts))
    gains_d = design_at_vertices(model_d, spec_d.design)  # dlqr with the same Q, R
    (dis,) = simulate(model_d, gains_d, sc, design=spec_d.design).runs
    assert dis.stopped is None and dis.stats.method == "difference equation"
    k = min(dis.t.size, cont.t.size)
    np.testing.assert_allclose(dis.t[:k], cont.t[:k], atol=1e-9)
    x_gap = np.abs(dis.x[:k] - cont.x[:k]).max() / np.abs(cont.x).max()
    zc = cont.controller_states
    z_gap = np.abs(dis.controller_states[:k] - zc[:k]).max() / np.abs(zc).max()
    return float(x_gap), float(z_gap)


@pytest.mark.parametrize("kind", ["tracking1", "tracking3"])
def test_the_discrete_tracking_run_approaches_the_continuous_one_as_ts_goes_to_0(
    kind: str,
) -> None:
    coarse, fine = _gaps(kind, 0.02), _gaps(kind, 0.005)
    # first order in Ts: a quarter of the step gives about a quarter of the gap
    for c, f in zip(coarse, fine, strict=True):
        assert f < 0.02
        assert 0.2 < f / c < 0.3


def test_discrete_tracking1_settles_at_the_discrete_trackers_steady_state() -> None:
    Ts = 0.05
    A_d, B_d = _zoh(A_C, B_C, Ts)
    spec = _spec(A_d, B_d, "tracking1")
    model = dataclasses.replace(build_model(spec), domain=discrete(Ts))
    gains = design_at_vertices(model, spec.design)
    (sc,) = spec.simulations
    result = simulate(model, gains, dataclasses.replace(sc, t_final=60.0), design=spec.design)
    (run,) = result.runs
    g = gains.gains[0]
    A_cl = A_d - B_d @ g.K
    r = np.array([0.5, 0.0])
    v = np.linalg.solve(np.eye(2) - A_cl.T, r)  # the backward costate's fixed point (Q = I)
    u_ff = np.linalg.solve(np.eye(1) + B_d.T @ g.P @ B_d, B_d.T @ v)
    x_ss = np.linalg.solve(np.eye(2) - A_cl, B_d @ u_ff)
    np.testing.assert_allclose(run.x[-1], x_ss, atol=1e-9)
    # the simulated costate is ξ = −Ts·v, the scaling under which it tends to eq. (33)'s
    # (one ξ_i per vertex; both vertices of this constant plant are the same system)
    np.testing.assert_allclose(run.controller_states[-1], np.tile(-Ts * v, 2), atol=1e-9)
    assert any("tracking1 in discrete time" in note for note in result.notes)


def test_discrete_tracking3_integrates_the_error_at_the_samples() -> None:
    Ts = 0.05
    A_d, B_d = _zoh(A_C, B_C, Ts)
    spec = _spec(A_d, B_d, "tracking3")
    model = dataclasses.replace(build_model(spec), domain=discrete(Ts))
    gains = design_at_vertices(model, spec.design)
    (sc,) = spec.simulations
    (run,) = simulate(model, gains, sc, design=spec.design).runs
    x_o = run.controller_states
    # x_o[k+1] = x_o[k] + Ts (x_d − x[k]), exactly as the processor accumulates it
    np.testing.assert_allclose(x_o[1:], x_o[:-1] + Ts * (np.array([0.5, 0.0]) - run.x[:-1]))


@pytest.mark.parametrize("kind", ["tracking1", "tracking3"])
def test_discrete_tracking_runs_estimated_and_as_sampled_data(kind: str) -> None:
    Ts = 0.02
    spec_d = _spec(*_zoh(A_C, B_C, Ts), kind, "estimated")
    model_d = dataclasses.replace(build_model(spec_d), domain=discrete(Ts))
    gains_d = design_at_vertices(model_d, spec_d.design)
    (sc,) = spec_d.simulations
    (dis,) = simulate(model_d, gains_d, sc, design=spec_d.design).runs
    plant = build_model(_spec(A_C, B_C, kind))
    sampled = SampledData(Ts, plant=plant)
    (held,) = simulate(model_d, gains_d, sc, design=spec_d.design, sampled=sampled).runs
    assert dis.stopped is None and held.stopped is None
    at = np.searchsorted(held.t, dis.t - 1e-12)
    gap = np.abs(held.x[at] - dis.x).max() / np.abs(dis.x).max()
    # tracking1: one and the same loop at the samples; tracking3: εx_o acts continuously
    # on the sampled plant, as εTs·x_o in the difference equation (a gap of order εTs)
    assert gap < (1e-9 if kind == "tracking1" else 0.05 * Ts)
    # the vertex loops of eq. (28) are the controller's own: one vertex for a constant plant
    np.testing.assert_allclose(dis.x, dis.controller_states[:, -2:], atol=1e-9)
