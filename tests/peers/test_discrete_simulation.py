"""python-control's forced_response as the peer of lpvtool's discrete simulation (issue 20).

A real discrete plant (A_d, B_d: the exact ZOH discretisation of a constant plant) under a
constant gain: the difference equation x[k+1] = (A_d − B_d K)x[k] must match python-control's
discrete-time ``forced_response`` to round-off, and u[k] = −K x[k].
"""

from __future__ import annotations

import dataclasses

import numpy as np
import plants
import pytest
import scipy.linalg

from lpvtool.design import design_at_vertices
from lpvtool.plant.model import build_model
from lpvtool.plant.time import CONTINUOUS, discrete
from lpvtool.simulate import simulate
from lpvtool.spec import parse_spec

TS = 0.05
A_C = np.array([[0.0, 1.0], [-2.0, -0.3]])
B_C = np.array([[0.0], [1.0]])
GAIN = np.array([[1.5, 0.8]])
SIM = """  run:
    t_final: 2.0
    x0: [1, -0.5]
    parameters: {p: 0.5}
"""


def _zoh(A: np.ndarray, B: np.ndarray, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    n, m = B.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = A, B
    E = scipy.linalg.expm(big * Ts)
    return E[:n, :n], E[:n, n:]


def test_a_discrete_lti_plant_matches_python_control_forced_response_to_round_off() -> None:
    control = pytest.importorskip("control")
    A_d, B_d = _zoh(A_C, B_C, TS)
    spec = parse_spec(plants.lti_plant(A_d, B_d, GAIN, SIM), file="lti.yaml")
    model = dataclasses.replace(build_model(spec), domain=discrete(TS))
    gains = design_at_vertices(dataclasses.replace(model, domain=CONTINUOUS), spec.design)
    (sc,) = spec.simulations
    result = simulate(model, gains, sc, design=spec.design)
    (run,) = result.runs
    K = int(round(2.0 / TS))
    assert run.t.size == K + 1
    np.testing.assert_allclose(run.t, np.arange(K + 1) * TS, rtol=0, atol=1e-12)
    peer = control.forced_response(
        control.ss(A_d - B_d @ GAIN, np.zeros((2, 1)), np.eye(2), np.zeros((2, 1)), TS),
        T=np.arange(K + 1) * TS,
        U=0.0,
        X0=[1.0, -0.5],
    )
    x_peer = np.asarray(peer.states).T
    scale = np.abs(x_peer).max()
    assert np.abs(run.x - x_peer).max() <= 1e-12 * scale
    np.testing.assert_allclose(run.u[:, 0], -(x_peer @ GAIN.T)[:, 0], rtol=0, atol=1e-12)
    assert result.hold == TS
    assert result.as_dict()["time"]["sample_time"] == TS
    assert run.stats.method == "difference equation"
    assert any("discrete plant (Ts = 0.05 s)" in n for n in result.notes)
