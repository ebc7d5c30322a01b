"""``simulate`` with a scenario disturbance w(t), and ``--against`` a check report (issue 23 §4).

docs/examples/buck_gust.yaml is the buck converter of specs/buck.yaml with two w(t)
scenarios; its check certifies γ_min = 22.11 for l2_gain (Theorem 3.2, arbitrary θ(t)
in the box). The fast tests write the report's γ by hand (the spec's own sha256); the
slow one runs check itself.
"""

from __future__ import annotations

import json
from pathlib import Path

from cli_helpers import flat, run

from lpvtool.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
GUST = ROOT / "docs" / "examples" / "buck_gust.yaml"
#: check's certified γ_min of l2_gain on docs/examples/buck_gust.yaml (as of this version).
GAMMA_MIN = 22.111316906897613


def _report(tmp_path: Path, gamma: float) -> Path:
    """A check report of buck_gust.yaml that certifies ``gamma`` for l2_gain (and no more)."""
    report = {
        "spec_sha256": load_spec(GUST).sha256,
        "tests": [
            {
                "name": "l2_gain",
                "theorem": "Theorem 3.2, eq. (23)",
                "proof": True,
                "status": "refuted",
                "gamma": 0.01,
                "gamma_min_result": {"status": "certified", "gamma": gamma},
            },
            {  # the paper's vertex-only LMIs prove nothing over the box: never compared with
                "name": "l2_gain.paper_vertex",
                "proof": False,
                "status": "refuted",
                "gamma_min_result": {"status": "certified", "gamma": 1e-3},
            },
        ],
    }
    path = tmp_path / "report.json"
    path.write_text(json.dumps(report), encoding="utf-8")
    return path


def test_the_buck_gust_stays_below_the_certified_gamma_min(tmp_path: Path) -> None:
    res = run("simulate", GUST, "-s", "gust", "--against", _report(tmp_path, GAMMA_MIN), "--json")
    assert res.exit_code == 0, res.output
    (scenario,) = json.loads(res.stdout)["scenarios"]
    (r,) = scenario["runs"]
    gain = r["disturbance"]
    assert gain["from_rest"] and 0 < gain["ratio"] < GAMMA_MIN
    assert any("consistent" in n and "l2_gain" in n for n in r["notes"])


def test_a_ratio_above_a_certified_gamma_is_reported_as_a_bug(tmp_path: Path) -> None:
    # a report that (wrongly) certifies γ = 0.5: the measured ratio exceeds it on the
    # certified loop, which must be said loudly, with exit 3
    res = run("simulate", GUST, "-s", "gust", "--against", _report(tmp_path, 0.5))
    assert res.exit_code == 3, res.output
    assert "BUG: measured ‖z‖₂/‖w‖₂" in flat(res.output)


def test_the_table_shows_the_measured_ratio() -> None:
    res = run("simulate", GUST, "-s", "dc_step")
    assert res.exit_code == 0, res.output
    assert "‖z‖₂/‖w‖₂" in res.stdout


def test_against_a_report_of_another_spec_is_refused(tmp_path: Path) -> None:
    path = _report(tmp_path, GAMMA_MIN)
    data = json.loads(path.read_text(encoding="utf-8"))
    data["spec_sha256"] = "0" * 64
    path.write_text(json.dumps(data), encoding="utf-8")
    res = run("simulate", GUST, "-s", "gust", "--against", path)
    assert res.exit_code == 2
    assert "the report of another spec" in flat(res.output)


def test_a_bad_w_exits_2_with_its_location(tmp_path: Path) -> None:
    text = GUST.read_text(encoding="utf-8").replace(
        'w: {w: "0.1*sin(100*pi*t)"}', 'w: {v: "0.1*sin(100*pi*t)"}'
    )
    spec = tmp_path / "bad.yaml"
    spec.write_text(text, encoding="utf-8")
    res = run("simulate", spec, "-s", "gust")
    assert res.exit_code == 2
    out = flat(res.output)
    assert "simulations.gust.w.v: unknown disturbance 'v'" in out
    assert "Traceback" not in res.output


def test_check_then_simulate_against_its_report(tmp_path: Path) -> None:
    report = tmp_path / "gust.json"
    res = run("check", GUST, "-q", "-o", report)
    assert res.exit_code in (0, 1, 3), res.output
    res = run("simulate", GUST, "-s", "gust", "--against", report, "--json")
    assert res.exit_code == 0, res.output
    (r,) = json.loads(res.stdout)["scenarios"][0]["runs"]
    assert any("consistent" in n for n in r["notes"])


SCALAR = """\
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
analysis: {gamma: 0.5}
"""


def test_an_l2_witness_replays_through_the_scenario_path_and_prints_it(tmp_path: Path) -> None:
    # ‖G(0)‖ = 2/(2 + p) + 0.5 ≥ 1.17 > γ = 0.5: check refutes l2_gain with a frozen witness
    spec = tmp_path / "scalar.yaml"
    spec.write_text(SCALAR, encoding="utf-8")
    report = tmp_path / "scalar.json"
    res = run("check", spec, "-q", "-o", report)
    assert res.exit_code == 1, res.output
    res = run("simulate", spec, "--witness", report, "-s", "l2_gain")
    assert res.exit_code == 0, res.output
    out = flat(res.output)
    assert "the simulation confirms the report's claim" in out
    assert "as a scenario (x0 = 0, regulation, measured α, plant: true): {t_final:" in out
    assert 'w: {d: "' in out
