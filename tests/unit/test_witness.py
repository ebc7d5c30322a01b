"""Witnesses of refutations (issue 23 §2): the θ(t) a report names, and its replay.

A switching θ(t) between two stable frozen loops (Liberzon, *Switching in Systems and
Control*, §2.1.3) is proven to destabilise the loop by an arb enclosure of its monodromy
matrix; a float64-only finding never refutes; the replay measures what the report claims;
a report of another spec is refused.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from typer.testing import CliRunner

from lpvtool.analysis.witness import (
    Piece,
    Witness,
    Witnesses,
    monodromy_lower_bound,
    switching_search,
    witness_for,
)
from lpvtool.cli import app
from lpvtool.lmi.families import LYAPUNOV
from lpvtool.simulate.witness import replay_growth, replay_l2

A0 = np.array([[-0.1, 1.0], [-10.0, -0.1]])
A1 = np.array([[-0.1, 10.0], [-1.0, -0.1]])

SWITCH = """\
name: switch_unstable
parameters:
  theta: [0, 1]
states: [x1, x2]
inputs: [u]
model:
  A: [["-0.1", "1 + 9*theta"], ["-10 + 9*theta", "-0.1"]]
  B: [[0], [0]]
design:
  method: none
"""


def _arb(m: np.ndarray, tau: float):  # type: ignore[no-untyped-def]
    from flint import arb, arb_mat

    return (arb_mat([[arb(float(x)) for x in row] for row in m]) * arb(tau)).exp()


def test_the_search_finds_the_destabilising_switching_of_two_stable_loops() -> None:
    found = switching_search(np.stack([A0, A1]), [0, 1])
    assert found is not None
    a, b, ta, tb, rho = found
    phi = scipy.linalg.expm(np.stack([A0, A1])[b] * tb) @ scipy.linalg.expm(
        np.stack([A0, A1])[a] * ta
    )
    assert rho == pytest.approx(max(abs(np.linalg.eigvals(phi))))
    assert rho > 1


def _search_one_by_one(A: np.ndarray, cand: list[int]):  # type: ignore[no-untyped-def]
    """switching_search as it was before its batched products: one Φ at a time."""
    from lpvtool.analysis.witness import DWELL_FACTORS, GROWTH_FLOOR

    exps = {}
    for i in cand:
        scale = float(np.max(np.abs(np.linalg.eigvals(A[i]))))
        exps[i] = [(f / scale, scipy.linalg.expm(A[i] * (f / scale))) for f in DWELL_FACTORS]
    best, best_rate = None, 0.0
    for ia, a in enumerate(cand):
        for b in cand[ia + 1 :]:
            for ta, Ea in exps[a]:
                for tb, Eb in exps[b]:
                    rho = float(np.max(np.abs(np.linalg.eigvals(Eb @ Ea))))
                    rate = np.log(rho) / (ta + tb) if rho > 1 + GROWTH_FLOOR else 0.0
                    if rate > best_rate:
                        best_rate, best = rate, (a, b, ta, tb, rho)
    return best


@pytest.mark.parametrize("seed", range(6))
def test_the_batched_search_finds_what_the_one_by_one_search_found(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = 2 + seed % 3
    A = rng.normal(size=(6, n, n)) - 1.5 * np.eye(n)
    A[:2] = np.stack([A0, A1]) if n == 2 else A[:2]
    assert switching_search(A, list(range(6))) == _search_one_by_one(A, list(range(6)))


def test_the_monodromy_bound_is_a_lower_bound_and_proves_only_what_holds() -> None:
    tau = 0.3368
    phi = scipy.linalg.expm(A1 * tau) @ scipy.linalg.expm(A0 * tau)
    rho = max(abs(np.linalg.eigvals(phi)))
    low = monodromy_lower_bound([_arb(A0, tau), _arb(A1, tau)])
    assert 1 < low <= rho
    # a product of contractions: ρ < 1, and the bound never claims more
    stable = monodromy_lower_bound([_arb(A0, 0.01), _arb(np.diag([-1.0, -2.0]), 0.5)])
    rho_s = max(
        abs(
            np.linalg.eigvals(
                scipy.linalg.expm(np.diag([-1.0, -2.0]) * 0.5) @ scipy.linalg.expm(A0 * 0.01)
            )
        )
    )
    assert stable <= rho_s < 1


def test_a_witness_reads_back_from_its_json() -> None:
    w = Witness(
        kind="switching",
        proven=True,
        claim="c",
        how="h",
        pieces=(Piece({"theta": 0.0}, 0.5), Piece({"theta": 1.0}, 0.25)),
        growth_rate=2.0,
        spectral_radius=4.5,
    )
    assert Witness.from_dict(json.loads(json.dumps(w.as_dict()))) == w
    frozen = Witness("frozen_l2", True, "c", "h", (Piece({"E": 1.0}, float("inf")),), 0.0, (1.0,))
    assert Witness.from_dict(json.loads(json.dumps(frozen.as_dict()))) == frozen


class _Plan:
    role = "closed_loop"
    family = LYAPUNOV


class _Solved:
    gamma = None
    fixed_gamma = False


class _Refs:
    def __init__(self, witnesses: Witnesses) -> None:
        self.witnesses = witnesses
        self.frozen = None
        self.hinf_at = self.hinf_lower = self.hinf_omega = None


def _witnesses(found: Witness | None) -> Witnesses:
    from lpvtool.plant.model import build_model
    from lpvtool.spec import parse_spec

    model = build_model(parse_spec(SWITCH))
    w = Witnesses(model, np.zeros((2, 1, 2)), model.polytope)
    w.__dict__["switching"] = found  # the cached search's result
    return w


def test_a_switching_found_only_in_float64_is_named_measured_and_refutes_nothing() -> None:
    measured = Witness("switching", False, "θ(t) periodic …", "float64", (), growth_rate=1.0)
    status, message, w = witness_for(
        _Plan(), _Solved(), "conditions_infeasible", "m", _Refs(_witnesses(measured))
    )
    assert status == "conditions_infeasible" and w is measured
    assert "measured, not a refutation" in message
    proven = Witness("switching", True, "θ(t) periodic …", "arb", (), growth_rate=1.0)
    status, message, w = witness_for(
        _Plan(), _Solved(), "inconclusive", "m", _Refs(_witnesses(proven))
    )
    assert status == "refuted" and message.startswith("refuted: a switching θ(t)")
    status, _, w = witness_for(_Plan(), _Solved(), "certified", "m", _Refs(_witnesses(proven)))
    assert status == "certified" and w is None  # a certificate is never searched against


def test_the_replays_measure_growth_and_amplification() -> None:
    run = replay_growth([np.array([[0.5, 0.0], [0.0, -1.0]])], [float("inf")], predicted=0.5)
    assert run.measured == pytest.approx(0.5, rel=1e-4)
    # ẋ = −x + w, z = x: |G(j1)| = 1/√2, G(0) = 1
    one = np.array([[1.0]])
    assert replay_l2(-one, one, one, 0 * one, omega=1.0, direction=[1.0]).measured == pytest.approx(
        2**-0.5, rel=2e-3
    )
    assert replay_l2(-one, one, one, 0 * one, omega=0.0, direction=[1.0]).measured == pytest.approx(
        1.0, rel=1e-6
    )


def test_check_refutes_by_a_proven_switching_and_simulate_replays_it(tmp_path: Path) -> None:
    spec = tmp_path / "switch.yaml"
    spec.write_text(SWITCH)
    report = tmp_path / "r.json"
    runner = CliRunner()
    res = runner.invoke(app, ["check", str(spec), "-q", "-o", str(report)])
    assert res.exit_code == 1, res.output
    doc = json.loads(report.read_text())
    qs = next(t for t in doc["tests"] if t["name"] == "closed_loop_qs")
    assert qs["status"] == "refuted" and qs["witness"]["kind"] == "switching"
    assert qs["witness"]["proven"] and qs["witness"]["spectral_radius"] > 1
    pieces = qs["witness"]["theta"]
    assert {p["theta"]["theta"] for p in pieces} == {0.0, 1.0}
    res = runner.invoke(
        app,
        [
            "simulate",
            str(spec),
            "--witness",
            str(report),
            "--json",
            "--plot",
            str(tmp_path / "w.png"),
        ],
    )
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout[res.stdout.index("{") :])
    assert out["confirmed"] and all(r["confirms"] for r in out["replays"])
    assert (tmp_path / "w.png").stat().st_size > 0


def test_a_report_of_another_spec_is_refused(tmp_path: Path) -> None:
    spec = tmp_path / "switch.yaml"
    spec.write_text(SWITCH)
    report = tmp_path / "r.json"
    report.write_text(json.dumps({"tests": [], "spec_sha256": "0" * 64, "gains": []}))
    res = CliRunner().invoke(app, ["simulate", str(spec), "--witness", str(report)])
    assert res.exit_code == 2
    assert "the report of another spec" in res.output


def test_a_report_without_witness_is_refused(tmp_path: Path) -> None:
    import hashlib

    spec = tmp_path / "switch.yaml"
    spec.write_text(SWITCH)
    sha = hashlib.sha256(SWITCH.encode()).hexdigest()
    report = tmp_path / "r.json"
    doc = {"tests": [{"name": "closed_loop_qs"}], "spec_sha256": sha, "gains": [[[0, 0]], [[0, 0]]]}
    report.write_text(json.dumps(doc))
    res = CliRunner().invoke(app, ["simulate", str(spec), "--witness", str(report)])
    assert res.exit_code == 2
    assert "no test of this report carries a witness" in res.output


def test_a_frozen_instability_is_replayed_and_confirmed(tmp_path: Path) -> None:
    spec = Path(__file__).resolve().parents[2] / "specs" / "vertex_trap.yaml"
    report = tmp_path / "r.json"
    runner = CliRunner()
    assert runner.invoke(app, ["check", str(spec), "-q", "-o", str(report)]).exit_code == 1
    qs = next(t for t in json.loads(report.read_text())["tests"] if t["name"] == "closed_loop_qs")
    assert qs["witness"]["kind"] == "frozen_unstable"
    assert qs["witness"]["theta"] == [{"theta": {"theta": 0.5}, "duration": "inf"}]
    res = runner.invoke(
        app, ["simulate", str(spec), "--witness", str(report), "-s", "closed_loop_qs"]
    )
    assert res.exit_code == 0, res.output
    assert "the simulation confirms the report's claim" in res.output
    res = runner.invoke(app, ["simulate", str(spec), "--witness", str(report), "-s", "nope"])
    assert res.exit_code == 2 and "test nope has no witness" in res.output


def test_a_ramp_takes_the_time_the_rate_bounds_allow() -> None:
    from lpvtool.analysis.rate_witness import ramp_time
    from lpvtool.lmi.pdlf.types import RateBox

    rates = RateBox(("a", "b"), ((-1.0, 2.0), None))
    assert ramp_time(np.array([0.0, 0.0]), np.array([1.0, 5.0]), rates) == 0.5  # b jumps
    assert ramp_time(np.array([1.0, 0.0]), np.array([0.0, 0.0]), rates) == 1.0
    one_way = RateBox(("a", "b"), ((0.0, 2.0), None))
    assert ramp_time(np.array([1.0, 0.0]), np.array([0.0, 0.0]), one_way) == float("inf")


SWITCH_RATE = SWITCH.replace("  theta: [0, 1]", "  theta: {range: [0, 1], rate: 100}")


def _rate_report(tmp_path: Path) -> tuple[Path, Path, dict]:  # type: ignore[type-arg]
    spec = tmp_path / "switch_rate.yaml"
    spec.write_text(SWITCH_RATE)
    report = tmp_path / "r.json"
    res = CliRunner().invoke(app, ["check", str(spec), "-q", "-o", str(report)])
    # The proven switching jumps in θ, which the declared rate excludes: it refutes
    # arbitrarily fast θ(t) only, not this plant, so nothing is refuted (exit 3).
    assert res.exit_code == 3, res.output
    return spec, report, json.loads(report.read_text())


def test_a_switching_that_jumps_a_rate_limited_parameter_refutes_nothing(tmp_path: Path) -> None:
    """Review finding: with declared rates the arbitrary-rate tests keep their status."""
    spec = tmp_path / "slow.yaml"
    spec.write_text(SWITCH.replace("  theta: [0, 1]", "  theta: {range: [0, 1], rate: 0.01}"))
    report = tmp_path / "r.json"
    res = CliRunner().invoke(app, ["check", str(spec), "-q", "-o", str(report)])
    assert res.exit_code != 1, res.output
    doc = json.loads(report.read_text())
    qs = next(t for t in doc["tests"] if t["name"] == "closed_loop_qs")
    assert qs["status"] != "refuted"
    assert qs["witness"]["kind"] == "switching" and qs["witness"]["proven"]
    assert "whose declared rates exclude jumps: not a refutation of this plant" in qs["message"]


def test_a_rate_bounded_failure_gets_a_measured_witness_within_the_rates(tmp_path: Path) -> None:
    _, _, doc = _rate_report(tmp_path)
    for row in doc["rate_bounded"]["tests"]:
        assert row["status"] != "certified" and row["status"] != "refuted"
        w = row["witness"]
        assert w["kind"] == "rate_switching" and not w["proven"]
        assert "measured, not a refutation" in row["message"]
        for p in w["theta"]:
            if "to" in p:  # a ramp: |Δθ| / duration ≤ the declared rate 100
                assert abs(p["to"]["theta"] - p["theta"]["theta"]) / p["duration"] <= 100 * (
                    1 + 1e-12
                )
        assert w["spectral_radius"] > 1 and w["growth_rate"] > 0


def test_a_rate_bounded_witness_is_replayed_along_its_ramps(tmp_path: Path) -> None:
    spec, report, _ = _rate_report(tmp_path)
    res = CliRunner().invoke(
        app,
        ["simulate", str(spec), "--witness", str(report), "-s", "closed_loop_qs.rate_bounded"],
    )
    assert res.exit_code == 0, res.output
    assert "(measured, not proven)" in res.output
    assert "the simulation confirms the report's claim" in res.output
