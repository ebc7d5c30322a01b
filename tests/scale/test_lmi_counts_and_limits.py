"""Scale: LMIs formed only where the conditions need them, limits, and the benchmark smoke test."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from lpvtool.design import design_at_vertices
from lpvtool.lmi import SolverOptions, solve_lmi, terms_for
from lpvtool.lmi.data import closed_loop_enclosures
from lpvtool.plant.model import build_model
from lpvtool.plant.polytope import alpha_from_theta
from lpvtool.spec import load_spec, parse_spec

ROOT = Path(__file__).resolve().parents[2]

THREE_PARAMETERS = """
name: three
parameters: {a: [0, 1], b: [0, 1], c: [0, 1]}
states: [x1, x2]
inputs: [u]
model:
  A: [[0, 1], ["-1 - a - b*c", "-1 - c"]]
  B: [[0], [1]]
design: {method: lqr}
"""


def test_vertex_conditions_form_only_the_diagonal_pairs():
    model = build_model(parse_spec(THREE_PARAMETERS))
    gains = design_at_vertices(model, parse_spec(THREE_PARAMETERS).design)
    pairs = closed_loop_enclosures(model, gains.K)
    data = pairs.midpoints()
    terms = terms_for("vertex", 8)
    result = solve_lmi("lyapunov", terms, data, options=SolverOptions(), enclosure=pairs)
    assert result.status == "certified"
    assert pairs.formed == {(i, i) for i in range(8)}
    assert len(pairs) == 64  # all pairs remain available on demand


def test_ten_parameters_with_constant_b_fit_the_default_limits():
    """q = 10, B constant: 1,024 vertex LMIs and a sampled grid, within the defaults."""
    from lpvtool.pipeline.budget import WorkLimits, check_work, estimate_work

    ten = Path(__file__).parents[1] / "data" / "scale" / "ten_parameters.yaml"
    model = build_model(load_spec(ten))
    estimate = estimate_work(model, grid=11)
    assert estimate.n_lmis == 1024 and estimate.conditions.startswith("vertex")
    assert estimate.grid_points == 4096 + 1024 + 10 * 512
    check_work(estimate, WorkLimits())  # does not raise


def test_alpha_at_many_points_for_many_parameters():
    q = 12
    rng = np.random.default_rng(0)
    theta = rng.uniform(0, 1, size=(50, q))
    alpha = alpha_from_theta(theta, np.zeros(q), np.ones(q))
    assert alpha.shape == (50, 2**q)
    np.testing.assert_allclose(alpha.sum(axis=1), 1.0, rtol=1e-12)
    assert np.all(alpha >= 0)


def test_benchmark_smoke_at_the_smallest_size():
    """Runs the LMI benchmark end to end at N = 2; no time is asserted."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import bench_lmi
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    rows = bench_lmi.run(sizes=(2,), n=2, repeat=1)
    assert {r.family for r in rows} == {"lyapunov", "brl"}
    assert all(r.status == "certified" for r in rows)
    assert all(r.stage > 0 and r.clarabel > 0 for r in rows)


def test_the_command_line_refuses_above_max_lmis_and_says_how_to_raise_it():
    from typer.testing import CliRunner

    from lpvtool.cli import app

    res = CliRunner().invoke(app, ["check", str(ROOT / "specs" / "buck.yaml"), "--max-lmis", "3"])
    assert res.exit_code == 2
    assert (
        res.output.startswith("error: --max-lmis:") and "raise the limit on LMIs to 4" in res.output
    )
