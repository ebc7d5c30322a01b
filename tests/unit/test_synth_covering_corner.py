"""Issue 23 §4: a synthesis impossible at a plant vertex is proven on a monotone covering.

On (E, ρ = 1/R) every corner of the covering box is ξ(θ) at a vertex of the plant box, so
"B(θ) = 0 and λ outside the region" is proven at that θ of the plant itself: the decay
that is impossible at (E = 0, R = 0.1) exits 1 on (E, 1/R) as it does on (E, R).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from lpvtool.cli import app
from lpvtool.pipeline.run import prepare
from lpvtool.spec import load_spec
from lpvtool.synth.mode_proof import reaching_theta

ROOT = Path(__file__).resolve().parents[2]
DECAY = "design:\n  method: synthesis\n  objective: feasible\n  region: {decay: 20}\n"


def _spec(tmp_path: Path, name: str) -> Path:
    text = (ROOT / "specs" / name).read_text()
    path = tmp_path / name
    path.write_text(text[: text.index("\ndesign:")] + "\n" + DECAY)
    return path


def test_an_impossible_decay_is_proven_on_the_one_over_r_covering(tmp_path: Path) -> None:
    runner = CliRunner()
    for name in ("buck.yaml", "buck_inv_r.yaml"):
        res = runner.invoke(app, ["design", str(_spec(tmp_path, name))])
        assert res.exit_code == 1, res.output
        out = " ".join(res.output.split())
        assert "proven infeasible" in out
    assert "a corner of the covering box, is ξ(θ) at θ = (E=0, R=0.1" in out


def test_a_covering_corner_no_vertex_reaches_gives_no_theta(tmp_path: Path) -> None:
    p = prepare(load_spec(_spec(tmp_path, "buck_inv_r.yaml")), "s")
    assert p.truth is not None
    plant, cov = p.truth.model, p.truth.covering
    for v in p.model.polytope.vertices:  # E and 1/R: every corner is reached
        theta = reaching_theta(plant, cov, v)
        assert theta is not None
        assert np.allclose(cov.schedule(plant.parameter_names)(theta[None])[0], v)
    assert reaching_theta(plant, cov, np.array([20.0, 10.0])) is None
