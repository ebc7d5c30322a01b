"""``simulate`` of a ``discretize:`` spec runs what runs on the processor (issue 20).

The discrete gains (designed by dlqr on the zoh model) are held at Ts and drive the
continuous plant the spec was sampled from: sampled data, never the polynomial model.
"""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from lpvtool.cli import app

ROOT = Path(__file__).resolve().parents[2]


def _spec(tmp_path: Path) -> Path:
    spec = tmp_path / "buck_zoh_regulation.yaml"
    text = (ROOT / "specs" / "buck.yaml").read_text()
    spec.write_text(
        text + "\ndiscretize: {sample_time: 1.0e-5, method: zoh, degree: 3, cells: 16}\n"
    )
    return spec


def test_a_discretised_spec_simulates_sampled_data_on_the_continuous_plant(
    tmp_path: Path,
) -> None:
    res = CliRunner().invoke(app, ["simulate", str(_spec(tmp_path)), "-s", "regulation", "--json"])
    assert res.exit_code == 0, res.output
    (scenario,) = json.loads(res.stdout)["scenarios"]
    assert scenario["time"]["plant"] == "continuous"
    assert scenario["time"]["sample_time"] == 1e-5


def test_another_sample_time_on_a_discretised_spec_is_a_usage_error(tmp_path: Path) -> None:
    res = CliRunner().invoke(
        app, ["simulate", str(_spec(tmp_path)), "-s", "regulation", "--sample-time", "1e-4"]
    )
    assert res.exit_code == 2, res.output
    assert "discretised at Ts = 1e-05 s" in res.output
    assert "Traceback" not in res.output
