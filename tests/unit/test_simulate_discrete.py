"""Discrete and sampled-data simulation (issue 20): difference equations and a ZOH.

A discrete plant is built as ``dataclasses.replace(model, domain=discrete(Ts))``; a real
discrete plant (A_d = exp(A Ts) of a constant plant) is written into a spec's text with
its floats in full. python-control's ``forced_response`` on the discrete LTI closed loop
is the peer of the difference equation (tests/peers/test_discrete_simulation.py); the exact
ZOH discretisation of a constant plant is the peer of the sampled-data integration.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import plants
import pytest
import scipy.linalg

from lpvtool.design import design_at_vertices
from lpvtool.errors import UnsupportedDomain, UsageError
from lpvtool.plant.model import LPVModel, build_model
from lpvtool.plant.time import CONTINUOUS, discrete
from lpvtool.simulate import simulate
from lpvtool.simulate.sampled import SampledData, batched_expm
from lpvtool.spec import load_spec, parse_spec
from lpvtool.spec.types import Spec

ROOT = Path(__file__).resolve().parents[2]
TS = 0.05
A_C = np.array([[0.0, 1.0], [-2.0, -0.3]])
B_C = np.array([[0.0], [1.0]])
GAIN = np.array([[1.5, 0.8]])


def _constant_spec(A: np.ndarray, B: np.ndarray, sims: str) -> Spec:
    """A constant plant over a dummy parameter p (its two vertices share A, B and K)."""
    return parse_spec(plants.lti_plant(A, B, GAIN, sims), file="lti.yaml")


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


def _run(spec: Spec, model: LPVModel, **kw: object):
    # the given gains, read on the continuous twin (the design refuses discrete today)
    gains = design_at_vertices(dataclasses.replace(model, domain=CONTINUOUS), spec.design)
    (sc,) = spec.simulations
    return simulate(model, gains, sc, design=spec.design, **kw)  # type: ignore[arg-type]


def test_sampled_data_of_a_constant_plant_is_its_exact_zoh_discretisation() -> None:
    spec = _constant_spec(A_C, B_C, SIM)
    model = build_model(spec)
    (run,) = _run(spec, model, sampled=SampledData(TS)).runs
    A_d, B_d = _zoh(A_C, B_C, TS)
    x = np.array([1.0, -0.5])
    on_samples = np.isclose(np.mod(run.t + 1e-12, TS), 0.0, atol=1e-9)
    xs = run.x[on_samples]
    assert xs.shape[0] == 41
    for k in range(40):
        np.testing.assert_allclose(xs[k], x, rtol=0, atol=1e-9)
        x = A_d @ x - B_d @ (GAIN @ x)
    # u is held between samples: constant on each interval, as the plot's stairs draw it
    k_of = np.floor(run.t / TS + 1e-9).astype(int)
    for k in range(40):
        u_k = run.u[k_of == k, 0]
        assert np.ptp(u_k) == 0.0
    assert run.t.size > 41  # intersample points show the ripple


def _buck_gaps(Ts: float, design: str) -> tuple[float, float, float]:
    """The buck regulation (measured α), sampled at Ts, against the continuous run.

    ``design``: ``held`` holds the continuous LQR gains (emulation); ``dlqr`` designs the
    vertex gains by dlqr on the exact zoh of each vertex, with the spec's Q and R (what a
    discretised spec runs, up to its polynomial cover). Returns the largest gaps at the
    samples relative to max|x| over both states, to max|v_C| and to max|i_L|.
    """
    from lpvtool.design import VertexGains
    from lpvtool.design.discrete import dlqr_gain

    spec = load_spec(ROOT / "specs" / "buck.yaml")
    model = build_model(spec)
    gains = design_at_vertices(model, spec.design)
    sc = next(s for s in spec.simulations if s.name == "regulation")
    sc = dataclasses.replace(sc, scheduling=("measured",))
    K = int(round(sc.t_final / Ts))
    tight = dataclasses.replace(sc.solver, samples=K + 1, rtol=1e-9, atol=1e-12)
    (cont,) = simulate(model, gains, dataclasses.replace(sc, solver=tight), design=spec.design).runs
    if design == "held":
        sampled = SampledData(Ts)
        controller, held_gains = model, gains
    else:
        Av, Bv = model.at_vertices("A"), model.at_vertices("B")
        assert spec.design.Q is not None and spec.design.R is not None
        results = tuple(
            dlqr_gain(*_zoh(Av[i], Bv[i], Ts), spec.design.Q, spec.design.R, label=f"vertex {i}")
            for i in range(Av.shape[0])
        )
        held_gains = VertexGains("lqr", results, gains.labels, domain=discrete(Ts))
        controller = dataclasses.replace(model, domain=discrete(Ts))  # only K(α) is used
        sampled = SampledData(Ts, plant=model)
    (held,) = simulate(controller, held_gains, sc, design=spec.design, sampled=sampled).runs
    idx = np.searchsorted(held.t, cont.t - 1e-15)
    np.testing.assert_allclose(held.t[idx], cont.t, rtol=0, atol=1e-12)
    diff = np.abs(held.x[idx] - cont.x)
    whole = float(diff.max() / np.abs(cont.x).max())
    v_c, i_l = (float(diff[:, j].max() / np.abs(cont.x[:, j]).max()) for j in (0, 1))
    return whole, v_c, i_l


def test_the_buck_sampled_at_10_us_with_its_discrete_design_agrees_to_1_percent() -> None:
    # the target, in the vector measure and per state; measured: 0.047 % of
    # max|x|, 0.047 % of max|v_C|, 0.60 % of max|i_L| (the emulated continuous gains:
    # 0.11 %, 0.11 %, 1.54 %: the hold's delay on the fast current loop, uncompensated)
    whole, v_c, i_l = _buck_gaps(1e-5, "dlqr")
    assert whole <= 0.01 and v_c <= 0.01 and i_l <= 0.01


@pytest.mark.parametrize("design", ["held", "dlqr"])
def test_the_buck_sampling_gap_is_first_order_in_ts(design: str) -> None:
    # what is left is the zero-order hold itself: half of Ts, half of the gap, per state
    coarse, fine = _buck_gaps(2e-5, design), _buck_gaps(1e-5, design)
    for c, f in zip(coarse, fine, strict=True):
        assert 0.4 < f / c < 0.6
    if design == "dlqr":  # the discrete design compensates part of the hold's delay
        assert fine[2] < 0.5 * _buck_gaps(1e-5, "held")[2]


def test_discrete_tracking2_settles_at_the_discrete_equilibrium() -> None:
    A_d, B_d = _zoh(A_C, B_C, TS)
    sims = """  track:
    t_final: 40.0
    x0: [0, 0]
    parameters: {p: 0.5}
    controller: tracking2
    reference: {x_d: [0.5, 0]}
"""
    spec = _constant_spec(A_d, B_d, sims)
    model = dataclasses.replace(build_model(spec), domain=discrete(TS))
    (run,) = _run(spec, model).runs
    x_end = run.x[-1]
    np.testing.assert_allclose(x_end, [0.5, 0.0], atol=1e-6)
    # x_d = A x_d + B u_d, not 0 = A x_d + B u_d
    u_d = run.u_d[-1]
    np.testing.assert_allclose(A_d @ x_end + B_d @ u_d, x_end, atol=1e-6)


@pytest.mark.parametrize("mode", ["estimated", "nearest"])
def test_estimated_and_nearest_run_discrete_and_sampled(mode: str) -> None:
    sims = SIM.replace("t_final: 2.0", "t_final: 12.0") + f"    scheduling: {mode}\n"
    spec = _constant_spec(*_zoh(A_C, B_C, TS), sims)
    model = dataclasses.replace(build_model(spec), domain=discrete(TS))
    (run,) = _run(spec, model).runs
    assert run.stopped is None and run.alpha_estimate is not None
    assert np.abs(run.x[-1]).max() < 0.1 * np.abs(run.x[0]).max()
    spec_c = _constant_spec(A_C, B_C, sims)
    (run_c,) = _run(spec_c, build_model(spec_c), sampled=SampledData(TS)).runs
    assert run_c.stopped is None
    assert np.abs(run_c.x[-1]).max() < 0.1 * np.abs(run_c.x[0]).max()


def test_the_refusals_name_what_does_not_fit() -> None:
    spec = _constant_spec(A_C, B_C, SIM)
    model = build_model(spec)
    sampled = dataclasses.replace(model, domain=discrete(TS))
    with pytest.raises(UsageError, match="sample time must be > 0"):
        SampledData(0.0)
    with pytest.raises(UsageError, match="must be a number"):
        SampledData(float("nan"))
    with pytest.raises(UnsupportedDomain, match="already sampled"):
        _run(spec, sampled, sampled=SampledData(TS))
    with pytest.raises(UnsupportedDomain, match="designed at Ts = 0.05 s"):
        _run(spec, sampled, sampled=SampledData(TS / 2, plant=model))


def test_batched_expm_matches_scipy() -> None:
    rng = np.random.default_rng(3)
    omega = rng.normal(size=(50, 4, 4)) * rng.uniform(0.01, 5, size=(50, 1, 1))
    got = batched_expm(omega)
    for k in range(50):
        want = scipy.linalg.expm(omega[k])
        assert np.abs(got[k] - want).max() <= 1e-11 * np.abs(want).max()


def test_the_plot_draws_a_held_u_as_stairs() -> None:
    from lpvtool.render.plots import simulation_figure

    spec = _constant_spec(A_C, B_C, SIM)
    model = build_model(spec)
    held = _run(spec, model, sampled=SampledData(TS))
    smooth = _run(spec, model)
    styles = []
    for result in (held, smooth):
        fig = simulation_figure(result)
        u_axis = fig.axes[2]  # x1, x2, then u
        styles.append(
            {line.get_drawstyle() for line in u_axis.get_lines() if line.get_xdata().size > 2}
        )
    assert styles[0] == {"steps-post"}
    assert styles[1] == {"default"}


def test_the_cli_runs_sampled_data_and_refuses_a_bad_sample_time(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from lpvtool.cli import app

    spec = tmp_path / "lti.yaml"
    spec.write_text(
        (ROOT / "specs" / "mass_spring.yaml").read_text()
        + "\nsimulations:\n  short:\n    t_final: 1.0\n    x0: [1, 0]\n    parameters: {theta: 2}\n"
    )
    runner = CliRunner()
    ok = runner.invoke(app, ["simulate", str(spec), "--sample-time", "0.01", "--json"])
    assert ok.exit_code == 0, ok.output
    assert '"sample_time": 0.01' in ok.output
    bad = runner.invoke(app, ["simulate", str(spec), "--sample-time", "0"])
    assert bad.exit_code == 2
    assert "--sample-time" in bad.output


POLE = """
name: pole
parameters: {p: [1, 2]}
states: [x]
inputs: [u]
model: {A: [["-1/p"]], B: [[1]]}
design: {method: gains, gains: [[[0.5]], [[0.5]]]}
simulations:
  through:
    t_final: 2.0
    x0: [1]
    parameters: {p: "1 - t"}
"""


@pytest.mark.parametrize("held", ["discrete", "sampled"])
def test_a_held_run_stops_before_a_pole_of_the_plant_with_a_reason(held: str) -> None:
    spec = parse_spec(POLE, file="pole.yaml")
    model = build_model(spec)
    if held == "discrete":
        result = _run(spec, dataclasses.replace(model, domain=discrete(0.1)))
    else:
        result = _run(spec, model, sampled=SampledData(0.1))
    (run,) = result.runs
    assert run.stopped is not None and "singular" in run.stopped
    assert run.t[-1] < 1.0
    assert np.all(np.isfinite(run.x))
    assert any("leaves the parameter box" in w for w in run.warnings)


def test_a_held_run_writes_its_csv() -> None:
    from lpvtool.report.build import trajectory_csv

    spec = _constant_spec(A_C, B_C, SIM)
    result = _run(spec, build_model(spec), sampled=SampledData(TS))
    text = trajectory_csv(result, result.runs[0])
    rows = text.strip().splitlines()
    assert rows[0].startswith("t") and len(rows) > 41


@pytest.mark.parametrize("mode", ["measured", "estimated"])
def test_discrete_gains_held_on_the_continuous_plant_match_the_difference_equation(
    mode: str,
) -> None:
    # the seam of a discretised spec: the controller's model is the exact ZOH discretisation,
    # the plant the continuous one; at the samples the two runs are one and the same loop
    sims = SIM + f"    scheduling: {mode}\n"
    A_d, B_d = _zoh(A_C, B_C, TS)
    spec_d = _constant_spec(A_d, B_d, sims)
    controller = dataclasses.replace(build_model(spec_d), domain=discrete(TS))
    plant = build_model(_constant_spec(A_C, B_C, sims))
    (sampled,) = _run(spec_d, controller, sampled=SampledData(TS, plant=plant)).runs
    (recursion,) = _run(spec_d, controller).runs
    at = np.searchsorted(sampled.t, recursion.t - 1e-12)
    np.testing.assert_allclose(sampled.t[at], recursion.t, atol=1e-12)
    np.testing.assert_allclose(sampled.x[at], recursion.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sampled.u[at], recursion.u, rtol=0, atol=1e-9)
    if mode == "estimated":  # the vertex loops update at the samples, held in between
        np.testing.assert_allclose(
            sampled.controller_states[at], recursion.controller_states, rtol=0, atol=1e-9
        )


@pytest.mark.parametrize("held", ["discrete", "sampled"])
def test_a_diverging_held_run_stops_at_its_scale(held: str) -> None:
    A_d, B_d = _zoh(A_C, B_C, TS)
    spec = parse_spec(
        plants.lti_plant(
            A_d if held == "discrete" else A_C,
            B_d if held == "discrete" else B_C,
            -5 * GAIN,
            SIM.replace("t_final: 2.0", "t_final: 400.0"),
        ),
        file="lti.yaml",
    )
    model = build_model(spec)
    if held == "discrete":
        (run,) = _run(spec, dataclasses.replace(model, domain=discrete(TS))).runs
    else:
        (run,) = _run(spec, model, sampled=SampledData(TS)).runs
    assert run.stopped is not None and "grew beyond" in run.stopped
    assert np.all(np.isfinite(run.x)) and run.t[-1] < 400.0
    assert np.abs(run.x).max() <= 1e12 * 1.0


def test_a_polytopic_plant_under_a_discrete_controller_is_the_continuous_plants_polytope() -> None:
    # plant: polytopic interpolates the simulated plant's vertices: with a discrete controller
    # on the continuous plant it was sampled from, those of the continuous plant (not A_d)
    sims = SIM + "    plant: polytopic\n"
    A_d, B_d = _zoh(A_C, B_C, TS)
    spec_d = _constant_spec(A_d, B_d, sims)
    controller = dataclasses.replace(build_model(spec_d), domain=discrete(TS))
    plant = build_model(_constant_spec(A_C, B_C, sims))
    (poly,) = _run(spec_d, controller, sampled=SampledData(TS, plant=plant)).runs
    (sc,) = spec_d.simulations
    true_plant = dataclasses.replace(sc, plant="true")
    gains = design_at_vertices(dataclasses.replace(controller, domain=CONTINUOUS), spec_d.design)
    (true,) = simulate(
        controller, gains, true_plant, design=spec_d.design, sampled=SampledData(TS, plant=plant)
    ).runs
    np.testing.assert_allclose(poly.x, true.x, rtol=0, atol=1e-12)  # a constant plant
