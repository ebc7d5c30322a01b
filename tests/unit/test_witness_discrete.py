"""Witnesses of discrete plants (issue 20): products of the steps A_cl(θ[k]), proven in arb.

Checked independently of the code under test: the witness's θ[k] sequence is rebuilt from
its pieces, each step is compared with the declared per-step bound, and Φ is multiplied
out in float64 from the plant's own matrices; its spectral radius must exceed the proven
lower bound the report claims. The replay (``simulate --witness``) runs the difference
equation and must confirm the claim.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lpvtool.analysis.witness_discrete import admissible_cycle, dwell_steps, rate_walk
from lpvtool.cli import app
from lpvtool.lmi.pdlf.types import RateBox
from lpvtool.plant.model import build_model
from lpvtool.spec import parse_spec

ROOT = Path(__file__).resolve().parents[2]

# every frozen loop is Schur stable (|λ|² = 0.25 + 6.25 θ²(1 − θ)² ≤ 0.64), but switching
# θ = 0, 1, 0, 1, … gives Φ = A(1)A(0) with ρ(Φ) ≈ 5.74
SWITCHING = """
name: dswitch
time: {domain: discrete, sample_time: 0.1}
parameters:
  theta: [0, 1]
states: [x1, x2]
inputs: [u]
model:
  A: [[0.5, "2.5*(1 - theta)**2"], ["-2.5*theta**2", 0.5]]
  B: [[0], [0]]
design: {method: none}
"""

# the slowly switching plant of tests/unit/test_dt_pdlf.py, at a per-step rate
WALK = """
name: walk
time: {{domain: discrete, sample_time: 1}}
parameters:
  theta: {{range: [0, 1], rate_per_step: {rate}}}
states: [x1, x2]
inputs: [u]
model:
  A: [[0.5, "1.6*(1 - theta)"], ["-1.6*theta", 0.5]]
  B: [[0], [0]]
design: {{method: gains, gains: [[[0, 0]], [[0, 0]]]}}
"""


def _A_switch(theta: float) -> np.ndarray:
    return np.array([[0.5, 2.5 * (1 - theta) ** 2], [-2.5 * theta**2, 0.5]])


def _A_walk(theta: float) -> np.ndarray:
    return np.array([[0.5, 1.6 * (1 - theta)], [-1.6 * theta, 0.5]])


def _check(tmp_path: Path, text: str, name: str) -> tuple[Path, Path, dict]:
    spec = tmp_path / f"{name}.yaml"
    spec.write_text(text)
    out = tmp_path / f"{name}.json"
    res = CliRunner().invoke(app, ["check", str(spec), "-q", "-o", str(out)])
    assert res.exit_code in (1, 3), res.output
    return spec, out, json.loads(out.read_text())


def _sequence(witness: dict, Ts: float) -> list[float]:
    """θ[k] over one period, rebuilt from the pieces (each held for duration/Ts steps)."""
    seq: list[float] = []
    for p in witness["theta"]:
        steps = round(p["duration"] / Ts)
        assert steps >= 1 and abs(steps * Ts - p["duration"]) < 1e-9 * Ts
        seq += [p["theta"]["theta"]] * steps
    return seq


def _rho(seq: list[float], A_of) -> float:
    phi = np.eye(2)
    for th in seq:
        phi = A_of(th) @ phi
    return float(np.max(np.abs(np.linalg.eigvals(phi))))


def test_a_discrete_switching_is_proven_and_refutes_the_tests_of_arbitrary_theta(
    tmp_path: Path,
) -> None:
    spec, out, report = _check(tmp_path, SWITCHING, "dswitch")
    assert report["verdict"] == "refuted"
    row = next(t for t in report["tests"] if t["name"] == "closed_loop_qs")
    w = row["witness"]
    assert row["status"] == "refuted" and w["kind"] == "switching" and w["proven"]
    seq = _sequence(w, 0.1)
    assert _rho(seq, _A_switch) >= w["spectral_radius"] > 1  # the proven bound holds
    # its growth rate is per second of k·Ts: log ρ(Φ) / (p·Ts)
    assert w["growth_rate"] == pytest.approx(np.log(w["spectral_radius"]) / (len(seq) * 0.1))
    assert all(abs(np.linalg.eigvals(_A_switch(t))).max() < 1 for t in np.linspace(0, 1, 101))
    replay = CliRunner().invoke(app, ["simulate", str(spec), "--witness", str(out), "--json"])
    assert replay.exit_code == 0, replay.output
    runs = json.loads(replay.stdout)["replays"]
    assert all(r["confirms"] for r in runs)


def test_a_frozen_discrete_witness_grows_per_step_and_is_replayed_as_a_difference_equation(
    tmp_path: Path,
) -> None:
    text = (ROOT / "specs" / "discrete_trap.yaml").read_text()
    spec, out, report = _check(tmp_path, text, "trap")
    w = next(t for t in report["tests"] if t["name"] == "closed_loop_qs")["witness"]
    assert w["kind"] == "frozen_unstable"
    # ρ = 1.5 per step at Ts = 0.1 s: x[k] = 1.5^k = e^(k·Ts·log(1.5)/Ts)
    assert w["growth_rate"] == pytest.approx(np.log(1.5) / 0.1, rel=1e-9)
    replay = CliRunner().invoke(
        app, ["simulate", str(spec), "--witness", str(out), "-s", "closed_loop_qs", "--json"]
    )
    assert replay.exit_code == 0, replay.output
    (run,) = json.loads(replay.stdout)["replays"]
    assert run["confirms"] and run["measured"] == pytest.approx(np.log(1.5) / 0.1, rel=1e-6)


def test_a_walk_within_the_per_step_rates_is_proven_and_refutes_the_rate_rows(
    tmp_path: Path,
) -> None:
    spec, out, report = _check(tmp_path, WALK.format(rate=0.3), "walk")
    rows = report["rate_bounded"]["tests"]
    for row in rows:
        assert row["status"] == "refuted", row["message"]
        w = row["witness"]
        assert w["kind"] == "rate_switching" and w["proven"]
        seq = _sequence(w, 1.0)
        steps = np.diff(np.array([*seq, seq[0]]))  # the period wraps around
        assert np.abs(steps).max() <= 0.3
        assert min(seq) >= 0 and max(seq) <= 1
        assert _rho(seq, _A_walk) >= w["spectral_radius"] > 1
    replay = CliRunner().invoke(
        app,
        ["simulate", str(spec), "--witness", str(out), "-s", "closed_loop_qs.rate_bounded"],
    )
    assert replay.exit_code == 0, replay.output
    assert "confirms the report's claim" in replay.output


def test_slow_per_step_rates_are_certified_and_get_no_witness(tmp_path: Path) -> None:
    _, _, report = _check(tmp_path, WALK.format(rate=0.05), "slow")
    for row in report["rate_bounded"]["tests"]:
        assert row["status"] == "certified" and row["witness"] is None


def test_the_walk_and_its_admissibility_are_exact() -> None:
    model = build_model(parse_spec(WALK.format(rate=0.3), file="w.yaml"))
    rates = RateBox(("theta",), ((-0.3, 0.3),), per_step=True)
    walk = rate_walk(model, np.array([0.0]), np.array([1.0]), rates)
    assert walk is not None and len(walk) == 3  # 4 steps of 0.25
    cycle = [np.array([0.0]), *walk, np.array([1.0])]
    assert admissible_cycle(model, cycle + cycle[-2:0:-1], rates)
    assert not admissible_cycle(model, [np.array([0.0]), np.array([1.0])], rates)  # a jump
    rising = RateBox(("theta",), ((0.1, 0.3),), per_step=True)  # θ must rise every step
    assert rate_walk(model, np.array([1.0]), np.array([0.0]), rising) is None
    assert not admissible_cycle(model, [np.array([0.5]), np.array([0.5])], rising)  # a hold
    outside = [np.array([0.0]), np.array([-0.1])]
    assert not admissible_cycle(model, outside, rates)


def test_dwell_steps_start_at_one_step_and_reach_the_decay_time() -> None:
    A = np.diag([0.99, 0.5])
    steps = dwell_steps(A)
    assert steps[:3] == [1, 2, 3]
    assert max(steps) >= 25 / -np.log(0.99)  # 30 decay times of the slow mode


def test_the_rate_sweep_runs_on_a_discrete_plant(tmp_path: Path) -> None:
    text = WALK.format(rate=0.05).replace("states: [x1, x2]", "states: [x1, x2]\noutputs: [z]")
    text = text.replace("inputs: [u]", "inputs: [u]\ndisturbances: [w]")
    text = text.replace("  B: [[0], [0]]", "  B: [[0], [0]]\n  C: [[1, 0]]\n  Bw: [[0], [1]]")
    spec = tmp_path / "sweep.yaml"
    spec.write_text(text)
    res = CliRunner().invoke(app, ["check", str(spec), "--rates", "0,1", "--json"])
    assert res.exit_code in (1, 3), res.output
    points = json.loads(res.stdout)["rate_sweep"]["points"]
    by_scale = {p["scale"]: p for p in points}
    assert by_scale[0.0]["status"] == by_scale[1.0]["status"] == "certified"
    assert by_scale[0.0]["gamma"] <= by_scale[1.0]["gamma"]  # faster θ, larger γ
    assert by_scale["inf"]["status"] != "certified"  # the switching θ = 0, 1 is unstable
    assert "per step" in by_scale[1.0]["rates_text"]


def test_a_discrete_l2_witness_takes_its_direction_on_the_unit_circle(tmp_path: Path) -> None:
    # G(z) = (zI − A)⁻¹ at z = e^(jωTs) = 1: diag(10, 1.25), so v = e1; the continuous
    # formula (jωI − A)⁻¹ would give diag(−1.1, −5) and v = e2, an input 8× too weak
    text = """
name: dl2
time: {domain: discrete, sample_time: 0.1}
parameters:
  theta: [0, 1]
states: [x1, x2]
inputs: [u]
outputs: [z1, z2]
disturbances: [w1, w2]
model:
  A: [[0.9, 0], [0, 0.2]]
  B: [[0], [0]]
  C: [[1, 0], [0, 1]]
  Bw: [[1, 0], [0, 1]]
design: {method: none}
analysis: {gamma: 2}
"""
    spec, out, report = _check(tmp_path, text, "dl2")
    w = next(t for t in report["tests"] if t["name"] == "l2_gain")["witness"]
    assert w["kind"] == "frozen_l2" and w["omega"] == pytest.approx(0.0, abs=1e-9)
    assert abs(w["direction"][0]) == pytest.approx(1.0) and w["gain_lower"] > 9.99
    replay = CliRunner().invoke(
        app, ["simulate", str(spec), "--witness", str(out), "-s", "l2_gain", "--json"]
    )
    assert replay.exit_code == 0, replay.output
    (run,) = json.loads(replay.stdout)["replays"]
    assert run["confirms"] and run["measured"] == pytest.approx(10.0, rel=1e-3)


def test_a_step_on_the_outward_rounded_rate_refutes_nothing() -> None:
    """The review's case: a declared rate 1/4 − 1e-20 is the float 0.25 rounded outward.

    A refutation must stay within the declared rates, so a cycle whose steps are exactly
    0.25 is not admissible; the walk the search builds stays inside.
    """
    model = build_model(parse_spec(WALK.format(rate=0.3), file="w.yaml"))
    outward = RateBox(("theta",), ((-0.25, 0.25),), per_step=True)
    on_the_bound = [np.array([0.0]), np.array([0.25]), np.array([0.5]), np.array([0.25])]
    assert not admissible_cycle(model, on_the_bound, outward)
    walk = rate_walk(model, np.array([0.0]), np.array([0.5]), outward)
    assert walk is not None
    cycle = [np.array([0.0]), *walk, np.array([0.5]), *walk[::-1]]
    assert admissible_cycle(model, cycle, outward)
