"""``check`` under actuator limits on a discrete plant, and ``objective: actuator_region``."""

from __future__ import annotations

from pathlib import Path

import pytest
from cli_helpers import flat, run, strict_json

DISCRETE = """
name: d1
time: {domain: discrete, sample_time: 0.1}
parameters: {a: [0.2, 1.3]}
states: [x]
inputs: [u]
input_bounds: {u: [-3, 3]}
model: {A: [["a"]], B: [[0.5]]}
design: {method: gains, gains: [[[1.5]], [[1.5]]]}
"""


def test_discrete_check_reports_the_stein_region(tmp_path: Path) -> None:
    spec = tmp_path / "d1.yaml"
    spec.write_text(DISCRETE)
    out = tmp_path / "r.json"
    result = run("check", spec, "-o", out)
    assert result.exit_code == 0, result.output
    assert "actuator limits, regulation (x_eq = 0): certified" in flat(result.stdout)
    part = strict_json(out.read_text())["actuator_limits"]
    assert "Stein" in part["theorem"]
    (region,) = part["regions"]
    assert region["size"]["semi_axes"][0] == pytest.approx(2.0, rel=1e-6)  # ū / |K|
    assert 2.0 < region["saturated_size"]["semi_axes"][0] < 5.0  # 5: an equilibrium at a = 1.3


def test_actuator_region_without_input_bounds_is_exit_2(tmp_path: Path) -> None:
    spec = tmp_path / "s.yaml"
    spec.write_text(
        DISCRETE.replace("input_bounds: {u: [-3, 3]}\n", "").replace(
            "design: {method: gains, gains: [[[1.5]], [[1.5]]]}",
            "design: {method: synthesis, objective: actuator_region, initial_states: {x: [-1, 1]}}",
        )
    )
    result = run("design", spec)
    assert result.exit_code == 2, result.output
    text = flat(result.output)
    assert "design.objective" in text and "input_bounds" in text
    assert "Traceback" not in text
