"""Simulation evaluates the plant with collision-free compiled code (lpvtool.numerics.evaluate).

A parameter named ``e`` (or ``pi``'s neighbours in numpy and math) must not replace
exp(1) in the simulated plant, its denominators or its events, as tests/unit/test_model.py
checks for the model itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from plants import exp1_plant

from lpvtool.pipeline.run import prepare
from lpvtool.pipeline.simulate import simulate_spec
from lpvtool.spec import parse_spec

SIMULATION = """\
simulations:
  decay:
    t_final: 0.5
    parameters: {{{name}: "1.5"}}
    x0: [1]
    samples: 51
"""


@pytest.mark.parametrize("name", ["e", "E", "pi_", "inf", "nan", "exp1"])
def test_simulation_uses_exp_1_not_a_parameter_named_like_it(name: str) -> None:
    text = exp1_plant(name, "parameter") + SIMULATION.format(name=name)
    spec = parse_spec(text, file="r.yaml")
    (result,) = simulate_spec(prepare(spec, "r.yaml"))
    run = result.runs[0]
    # ẋ = a x − K(θ) x with a = −1.5·e and K(θ) = (K_1 + K_2)/2 at θ = 1.5, the
    # vertex LQR gains K_i = a_i + sqrt(a_i² + 1) (Q = R = 1) at a_i = −e, −2e.
    a = -1.5 * math.e
    gain = sum(a_i + math.sqrt(a_i * a_i + 1.0) for a_i in (-math.e, -2 * math.e)) / 2
    expected = np.exp((a - gain) * run.t)
    np.testing.assert_allclose(run.x[:, 0], expected, rtol=1e-4, atol=1e-7)
