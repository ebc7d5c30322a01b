"""A refutation of a discretised plant holds for the plant, not just for its polynomial.

The zoh discretisation is a polynomial P(θ) plus a remainder (eq. Z1). The true
closed loop exp(a Ts) − Γ(a) K(a) of this scalar plant is Schur stable on the whole box
(ρ ≤ 0.9891), but the degree-2 Chebyshev interpolant P misses it at a = 3.1887 (a box
end, which is no node) by 0.0245, and there P's closed loop has |λ| ≈ 1.006. A frozen
refutation proven on P's enclosure alone would be a wrong "refuted": the proof must
hold for every matrix within the remainder of P, and here it cannot.
"""

from __future__ import annotations

import numpy as np
from typer.testing import CliRunner

from lpvtool.analysis.grid import frozen_closed_loop_enclosure, refute_frozen_stability
from lpvtool.cli import app
from lpvtool.numerics.intervals import lower, upper
from lpvtool.plant.discretize import discretize_zoh
from lpvtool.plant.model import build_model
from lpvtool.spec.load import parse_spec

SPEC = """\
name: wrongref
parameters:
  a: [3.1887, 14.9178]
states: [x]
inputs: [u]
model:
  A: [["a"]]
  B: [["1"]]
design:
  method: gains
  gains: [[[3.2813]], [[16.143]]]
discretize:
  sample_time: 0.1
  degree: 2
  max_remainder: 0.1
"""

_K = np.array([[[3.2813]], [[16.143]]])


def _true_closed_loop(a: float) -> float:
    t = (a - 3.1887) / (14.9178 - 3.1887)
    k = 3.2813 * (1 - t) + 16.143 * t
    return float(np.exp(0.1 * a) - (np.exp(0.1 * a) - 1) / a * k)


def test_the_true_sampled_loop_is_schur_stable_on_the_box() -> None:
    assert max(abs(_true_closed_loop(a)) for a in np.linspace(3.1887, 14.9178, 2001)) < 0.99


def test_the_frozen_enclosure_holds_the_true_closed_loop() -> None:
    plant = build_model(parse_spec(SPEC))
    model = discretize_zoh(plant, 0.1, degree=2).model
    for a in (3.1887, 5.0, 9.0, 14.9178):
        enc = frozen_closed_loop_enclosure(model, np.array([a]), _K, controller=model.polytope)
        iv = enc["A"][0, 0]
        assert lower(iv) <= _true_closed_loop(a) <= upper(iv), (a, iv)


def test_no_frozen_refutation_of_the_polynomial_alone() -> None:
    plant = build_model(parse_spec(SPEC))
    model = discretize_zoh(plant, 0.1, degree=2).model
    ref = refute_frozen_stability(model, np.array([3.1887]), _K, controller=model.polytope)
    assert not ref.proven


def test_check_does_not_refute_a_stable_sampled_loop(tmp_path) -> None:
    spec = tmp_path / "wrongref.yaml"
    spec.write_text(SPEC)
    result = CliRunner().invoke(app, ["check", str(spec), "--grid", "21"])
    assert result.exit_code != 1, result.output
    assert "verdict: refuted" not in result.output
