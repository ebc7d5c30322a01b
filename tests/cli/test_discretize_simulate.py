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


def test_the_discretised_buck_agrees_with_the_continuous_run_to_1_percent_per_state(
    tmp_path: Path,
) -> None:
    # issue 20's target on the path a discretised spec takes: dlqr on the zoh model, its
    # gains held at Ts = 1e-5 s on the continuous plant; measured α. Measured: 0.047 % of
    # max|x| over both states, 0.047 % of max|v_C|, 0.60 % of max|i_L|.
    import dataclasses

    import numpy as np

    from lpvtool.design import design_at_vertices
    from lpvtool.pipeline.run import prepare
    from lpvtool.pipeline.simulate import simulate_spec
    from lpvtool.plant.model import build_model
    from lpvtool.simulate import simulate
    from lpvtool.spec import load_spec

    path = _spec(tmp_path)
    prepared = prepare(load_spec(path), str(path))
    (held_result,) = simulate_spec(prepared, names=["regulation"])
    held = next(r for r in held_result.runs if r.scheduling == "measured")
    spec = load_spec(ROOT / "specs" / "buck.yaml")
    model = build_model(spec)
    sc = next(s for s in spec.simulations if s.name == "regulation")
    sc = dataclasses.replace(sc, scheduling=("measured",))
    tight = dataclasses.replace(sc.solver, samples=5001, rtol=1e-9, atol=1e-12)
    gains = design_at_vertices(model, spec.design)
    (cont,) = simulate(model, gains, dataclasses.replace(sc, solver=tight), design=spec.design).runs
    idx = np.searchsorted(held.t, cont.t - 1e-15)
    np.testing.assert_allclose(held.t[idx], cont.t, rtol=0, atol=1e-12)
    diff = np.abs(held.x[idx] - cont.x)
    assert diff.max() <= 0.01 * np.abs(cont.x).max()
    for j in range(2):
        assert diff[:, j].max() <= 0.01 * np.abs(cont.x[:, j]).max()
