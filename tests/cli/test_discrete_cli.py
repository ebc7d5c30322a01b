"""The CLI on a discrete-time spec (issue 20): exit codes, the θ named, the time key."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from lpvtool.cli import app

ROOT = Path(__file__).resolve().parents[2]
TRAP = str(ROOT / "specs" / "discrete_trap.yaml")


def test_check_refutes_the_discrete_trap_naming_theta() -> None:
    result = CliRunner().invoke(app, ["check", TRAP])
    assert result.exit_code == 1, result.output
    assert "discrete time, Ts = 0.1 s, rates per step" in result.stdout
    assert "unstable at frozen (theta=0.5)" in result.stdout


def test_the_report_says_discrete_and_the_spectral_radius() -> None:
    result = CliRunner().invoke(app, ["check", TRAP, "--json"])
    assert result.exit_code == 1
    report = json.loads(result.stdout)
    assert report["time"]["domain"] == "discrete" and report["time"]["sample_time"] == 0.1
    assert "per step" in report["time"]["rates"]
    frozen = report["frozen"]
    assert frozen["spectral_radius"] == pytest.approx(1.5)
    assert frozen["interval_check"]["proven"] and frozen["interval_check"]["at"] == {"theta": 0.5}


@pytest.mark.parametrize(
    ("old", "new", "where"),
    [
        ("sample_time: 0.1", "sample_time: 0", "time.sample_time: expected a sample time Ts > 0"),
        ("sample_time: 0.1", "sample_time: yes", "time.sample_time: expected a number"),
        ("domain: discrete", "domain: hybrid", "time.domain: unknown time domain 'hybrid'"),
        ("theta: [0, 1]", "theta: {range: [0, 1], rate: 2}", "rate_per_step: 0.2"),
    ],
)
def test_a_bad_discrete_spec_exits_2_with_one_located_message(
    tmp_path: Path, old: str, new: str, where: str
) -> None:
    spec = tmp_path / "bad.yaml"
    spec.write_text(Path(TRAP).read_text().replace(old, new))
    result = CliRunner().invoke(app, ["check", str(spec)])
    assert result.exit_code == 2
    assert where in result.output and f"{spec}:" in result.output
    assert "Traceback" not in result.output


def test_design_on_a_discrete_spec_is_dlqr(tmp_path: Path) -> None:
    spec = tmp_path / "dlqr.yaml"
    spec.write_text(
        Path(TRAP)
        .read_text()
        .replace(
            "  method: gains\n  gains:\n    - [[1.5]]    # K_1, at theta = 0\n", "  method: lqr\n"
        )
        .replace("    - [[-1.5]]   # K_2, at theta = 1\n", "")
        .replace('B: [["1 - 2*theta"]]', 'B: [["1 + theta"]]')
    )
    result = CliRunner().invoke(app, ["design", str(spec), "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    for v in report["design"]["vertices"]:
        assert max(abs(complex(p["re"], p["im"])) for p in v["closed_loop_poles"]) < 1
