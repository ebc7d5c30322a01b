"""Issue 23 §4: synthesised gains of about 10⁶, with poles near −4·10⁹, get a warning."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from lpvtool.cli import app
from lpvtool.pipeline.run import prepare
from lpvtool.spec import load_spec
from lpvtool.synth.realism import implementation_warnings

ROOT = Path(__file__).resolve().parents[2]


def test_the_buck_synthesis_warns_with_its_numbers() -> None:
    res = CliRunner().invoke(app, ["design", str(ROOT / "specs" / "buck_synth.yaml"), "--json"])
    assert res.exit_code == 0, res.output
    warnings = json.loads(res.stdout)["synthesis"]["warnings"]
    assert len(warnings) == 1
    assert "‖K_i‖₂ up to 1.04e+06" in warnings[0] and "-4.16e+09" in warnings[0]


def test_gains_as_fast_as_the_plant_get_no_warning() -> None:
    p = prepare(load_spec(ROOT / "specs" / "buck_synth.yaml"), "s")
    n_vertices, (m, n) = p.model.polytope.n_vertices, (len(p.model.inputs), len(p.model.states))
    assert implementation_warnings(p.model, np.zeros((n_vertices, m, n))) == ()
    small = np.tile(np.array([[0.0, 1.0]]), (n_vertices, 1, 1))  # LQR-sized gains
    assert implementation_warnings(p.model, small) == ()
    huge = np.tile(np.array([[0.0, 1e7]]), (n_vertices, 1, 1))
    assert implementation_warnings(p.model, huge)
