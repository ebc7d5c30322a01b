"""A scenario's disturbance w(t): reading it, simulating Bw(θ)w, measuring ‖z‖₂/‖w‖₂ (issue 23).

The plant is scalar, ẋ = −(1 + p)x + u + 2w, z = x + 0.5w, with K = 1: at p = 0 the
closed loop is ẋ = −2x + 2w, so a constant w = 1 gives x(t) = 1 − e^(−2t) from x(0) = 0,
and G(s) = 2/(s + 2) + 0.5 (|G(j)| = |1.3 − 0.4j|).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from lpvtool.analysis.witness import Piece, Witness
from lpvtool.errors import SpecError
from lpvtool.pipeline.run import prepare
from lpvtool.pipeline.simulate import simulate_spec
from lpvtool.pipeline.witness_l2 import l2_scenario_data, replay_l2_scenario
from lpvtool.simulate.disturbance import compare_gain
from lpvtool.simulate.results import DisturbanceGain
from lpvtool.simulate.witness import replay_l2
from lpvtool.spec import parse_spec

PLANT = """\
name: scalar
parameters: {p: [0, 1]}
states: [x]
inputs: [u]
disturbances: [d]
model:
  A: [["-1 - p"]]
  B: [[1]]
  Bw: [[2]]
  C: [[1]]
  D: [[0]]
  Dw: [[0.5]]
design: {method: gains, gains: [[[1]], [[1]]]}
"""


def _spec(scenarios: str, plant: str = PLANT) -> object:
    return parse_spec(plant + "simulations:\n" + scenarios, file="scalar.yaml")


def _run(scenarios: str, name: str, **kw: object) -> object:
    spec = _spec(scenarios)
    (result,) = simulate_spec(prepare(spec, "scalar.yaml"), names=[name], **kw)  # type: ignore[arg-type]
    return result


def test_w_is_read_in_each_form_and_echoed_in_the_settings() -> None:
    spec = _spec(
        "  a: {t_final: 1, parameters: {p: 0}, w: {d: '0.1*sin(t)'}}\n"
        "  b: {t_final: 1, parameters: {p: 0}, w: ['step(t - 0.5)']}\n"
        "  c: {t_final: 1, parameters: {p: 0}, w: 1}\n"
        "  none: {t_final: 1, parameters: {p: 0}}\n"
        "  zero: {t_final: 1, parameters: {p: 0}, w: {d: 0}}\n"
    )
    a, b, c, none, zero = spec.simulations  # type: ignore[attr-defined]
    assert a.w.texts == ("0.1*sin(t)",) and a.settings()["w"] == {"d": "0.1*sin(t)"}
    assert b.w.texts == ("step(t - 0.5)",) and b.w.switch_times(1.0) == (0.5,)
    assert c.w.at(0.3).tolist() == [1.0]
    assert none.w is None and "w" not in none.settings()  # reports without w are unchanged
    assert zero.w is None  # w ≡ 0: the fast path, as without w


@pytest.mark.parametrize(
    ("w", "path", "says"),
    [
        ("{e: 'sin(t)'}", "simulations.a.w.e", "unknown disturbance 'e'"),
        ("['sin(t)', 1]", "simulations.a.w", "expected 1 expression of t, one per disturbance"),
        ("['1/(t - 0.5)']", "simulations.a.w[0]", "is not finite at t = 0.5"),
        ("{d: '__import__(\"os\")'}", "simulations.a.w.d", "unknown function '__import__'"),
        ("{d: 'x + t'}", "simulations.a.w.d", "x"),
        ("{d: [1]}", "simulations.a.w.d", "expected a number or an expression of t"),
    ],
)
def test_a_bad_w_is_a_located_error(w: str, path: str, says: str) -> None:
    with pytest.raises(SpecError) as err:
        _spec(f"  a:\n    t_final: 1\n    parameters: {{p: 0}}\n    w: {w}\n")
    assert err.value.path == path
    assert says in err.value.message
    assert err.value.line == PLANT.count("\n") + 5  # the line of w (or of its entry)


def test_a_constant_w_drives_the_continuous_loop_to_its_steady_state() -> None:
    result = _run("  a: {t_final: 3, parameters: {p: 0}, w: 1, rtol: 1e-10, atol: 1e-12}\n", "a")
    (run,) = result.runs  # type: ignore[attr-defined]
    assert run.x[-1, 0] == pytest.approx(1 - math.exp(-6), abs=1e-8)
    T = 3.0
    exact = 2.25 * T - 1.5 * (1 - math.exp(-2 * T)) + 0.25 * (1 - math.exp(-4 * T))
    assert run.gain.ratio == pytest.approx(math.sqrt(exact / T), rel=1e-4)
    assert run.gain.from_rest


def test_a_step_in_w_restarts_the_integration_there() -> None:
    result = _run(
        "  a: {t_final: 3, parameters: {p: 0}, w: 'step(t - 1)', rtol: 1e-10, atol: 1e-12}\n", "a"
    )
    (run,) = result.runs  # type: ignore[attr-defined]
    assert run.stats.segments == 2
    assert run.x[-1, 0] == pytest.approx(1 - math.exp(-4), abs=1e-8)
    before = run.t < 1.0
    assert np.all(run.x[before, 0] == 0.0)


def test_w_drives_the_sampled_data_loop_too() -> None:
    result = _run("  a: {t_final: 8, parameters: {p: 0}, w: 1}\n", "a", sample_time=0.01)
    (run,) = result.runs  # type: ignore[attr-defined]
    assert run.x[-1, 0] == pytest.approx(1.0, abs=1e-5)  # the held loop's equilibrium is 1
    assert run.gain is not None and run.gain.ratio is not None


def test_w_drives_a_discrete_plant() -> None:
    plant = PLANT.replace(
        "name: scalar\n", "name: scalar\ntime: {domain: discrete, sample_time: 0.1}\n"
    )
    plant = plant.replace('A: [["-1 - p"]]', 'A: [["0.5 - 0.1*p"]]').replace(
        "gains: [[[1]], [[1]]]", "gains: [[[0.25]], [[0.25]]]"
    )
    spec = _spec("  a: {t_final: 5, parameters: {p: 0}, w: 1}\n", plant)
    (result,) = simulate_spec(prepare(spec, "scalar.yaml"), names=["a"])  # type: ignore[arg-type]
    (run,) = result.runs
    # x[k+1] = 0.25 x[k] + 2: x[k] = (8/3)(1 − 0.25^k)
    k = np.arange(run.t.size)
    assert run.x[:, 0] == pytest.approx(8 / 3 * (1 - 0.25**k), abs=1e-12)
    assert run.gain.quadrature == "sums over the samples k"


def test_the_l2_witness_replays_as_a_scenario_and_matches_the_direct_replay() -> None:
    prepared = prepare(_spec("  a: {t_final: 1, parameters: {p: 0}}\n"), "scalar.yaml")  # type: ignore[arg-type]
    K = np.ones((2, 1, 1))
    w = Witness(
        "frozen_l2", True, "c", "h", (Piece({"p": 0.0}, math.inf),), 1.0, (1.0,),
        gain_lower=1.36, gamma=1.0,
    )  # fmt: skip
    run, data = replay_l2_scenario(prepared, K, "l2_gain", w, np.array([[-2.0]]))
    assert run.measured == pytest.approx(abs(1.3 - 0.4j), rel=1e-4)
    direct = replay_l2(
        np.array([[-2.0]]), np.array([[2.0]]), np.eye(1), np.array([[0.5]]), omega=1.0,
        direction=[1.0],
    )  # fmt: skip
    assert run.measured == pytest.approx(direct.measured, rel=1e-4)
    assert data["w"] == {"d": "1.0*cos(1.0*t)"} and data["parameters"] == {"p": 0.0}
    # the same data is a scenario a user can write by hand
    again = l2_scenario_data(w, ("d",), t_final=data["t_final"], samples=data["samples"])
    assert again == data


def test_a_ratio_above_a_certified_gamma_is_a_bug_only_on_the_certified_loop() -> None:
    gain = DisturbanceGain(2.0, 2.0, 1.0, True, "trapezoid")
    text, bug = compare_gain(gain, 1.0, what="l2_gain (Theorem 3.2)")
    assert bug and text.startswith("BUG:")
    text, bug = compare_gain(gain, 1.0, what="l2_gain", unmet=["θ(t) leaves the box"])
    assert not bug and "does not bound this run: θ(t) leaves the box" in text
    text, bug = compare_gain(gain, 2.5, what="l2_gain")
    assert not bug and text.endswith("consistent")
    text, bug = compare_gain(gain, 1.999, what="l2_gain")  # within the quadrature's slack
    assert not bug


def test_scenarios_with_another_disturbance_are_not_overlaid() -> None:
    from lpvtool.simulate.compare import overlays

    spec = _spec(
        "  a: {t_final: 1, parameters: {p: 0}, x0: [1]}\n"
        "  b: {t_final: 1, parameters: {p: 0}, x0: [1], w: 1}\n"
        "  c: {t_final: 1, parameters: {p: 0}, x0: [1], w: 1, controller: regulation}\n"
    )
    results = simulate_spec(prepare(spec, "scalar.yaml"))  # type: ignore[arg-type]
    (group,) = overlays(results)
    assert [results[i].scenario.name for i, _ in group.members] == ["b", "c"]
