"""Issue 23 §4: a synthesis "not proven" gives its true reason, not "near the region's edge".

With B_i = 0 exactly and a lightly damped mode far outside a damping cone, the reason is
that the inertia-theorem proof shows Re λ > 0 only; a mode uncontrollable only to within
rounding says so, with its PBH ratio.
"""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from lpvtool.cli import app

DAMPED = """\
name: damp_edge
parameters:
  theta: [0, 1]
states: [x1, x2]
inputs: [u]
model:
  A: [["-0.1", "10"], ["-10", "-0.1"]]
  B: [[0], ["theta"]]
design:
  method: synthesis
  objective: feasible
  region:
    damping: 0.5
"""

NEARLY = """\
name: nearly
parameters: {th: [0, 1]}
states: [x1, x2]
inputs: [u]
model:
  A: [[1, 0], [0, "-1 - th"]]
  B: [[1e-12], [1]]
design:
  method: synthesis
  objective: feasible
  region: {decay: 0.5}
"""


def _design(tmp_path: Path, text: str) -> str:
    path = tmp_path / "s.yaml"
    path.write_text(text)
    res = CliRunner().invoke(app, ["design", str(path)])
    assert res.exit_code == 3, res.output
    return " ".join(res.output.split())


def test_a_stable_mode_outside_the_damping_cone_names_the_damping_cone(tmp_path: Path) -> None:
    out = _design(tmp_path, DAMPED)
    assert "(B_i = 0)" in out and "not proven" in out
    assert "only the damping cone excludes" in out
    assert "region's edge" not in out and "to within rounding" not in out


def test_a_nearly_uncontrollable_mode_names_its_pbh_ratio(tmp_path: Path) -> None:
    out = _design(tmp_path, NEARLY)
    assert "uncontrollable only to within rounding (PBH σ_min/σ_max =" in out
    assert "region's edge" not in out
