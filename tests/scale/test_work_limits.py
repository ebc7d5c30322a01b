"""Work limits (issue 13, item 7): the cost is estimated and refused before any work."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from lpvtool.cli import app
from lpvtool.errors import UsageError
from lpvtool.pipeline.budget import DEFAULT_MAX_LMIS, WorkLimits, estimate_work
from lpvtool.pipeline.run import check_options, check_spec, prepare
from lpvtool.spec import parse_spec


def _spec_text(q: int, *, rational: bool = False, varying_b: bool = False) -> str:
    params = "\n".join(f"  t{k}: [1, 2]" for k in range(q))
    total = "+".join(f"t{k}" for k in range(q))
    a = f"-1/({total})" if rational else f"-({total})"
    b = '"t0"' if varying_b else "1"
    return f"""
name: q{q}
parameters:
{params}
states: [x1, x2]
inputs: [u]
model:
  A: [[0, 1], ["{a}", "-1"]]
  B: [[0], [{b}]]
design: {{method: lqr}}
"""


def test_thirty_parameters_are_refused_before_any_vertex_is_built():
    # Before issue 13 this built 2^30 vertices (7.9 GB).
    spec = parse_spec(_spec_text(30), file="q30.yaml")
    with pytest.raises(UsageError) as info:
        prepare(spec, "q30.yaml")
    message = str(info.value)
    assert "q30.yaml" in message and "2^30" in message and "WorkLimits.max_lmis" in message
    assert "--" not in message and info.value.option == "max_lmis"  # the CLI names its flag


def test_the_vertex_limit_can_be_raised():
    spec = parse_spec(_spec_text(11), file="q11.yaml")
    with pytest.raises(UsageError, match="limit on LMIs to 2048"):
        prepare(spec, "q11.yaml")
    prepared = prepare(spec, "q11.yaml", limits=WorkLimits(max_lmis=2048))
    assert prepared.model.polytope.n_vertices == 2048


def test_lmis_per_test_are_estimated_from_the_conditions():
    vertex = prepare(parse_spec(_spec_text(6), file="q6.yaml"), "q6.yaml")
    assert estimate_work(vertex.model, grid=0).n_lmis == 64  # B free of θ: vertex conditions
    text = _spec_text(6, varying_b=True)
    pairwise = prepare(parse_spec(text, file="q6.yaml"), "q6.yaml")
    estimate = estimate_work(pairwise.model, grid=0)
    assert estimate.n_vertices == 64 and estimate.n_lmis == 64 * 65 // 2
    rational = prepare(parse_spec(_spec_text(2, rational=True), file="r.yaml"), "r.yaml")
    assert estimate_work(rational.model, grid=3).n_lmis == 16
    assert estimate_work(rational.model, grid=3).grid_points == 9
    with pytest.raises(UsageError, match=r"2,080 LMIs per test .*limit on LMIs to 2080"):
        check_spec(pairwise, check_options(pairwise, grid=0, conditions="pairwise"))
    # the default Bernstein relaxation needs 3^6 = 729 LMIs per test (Π (3 + k) elevated)
    assert estimate_work(pairwise.model, grid=0, conditions="auto").n_lmis == 729
    assert (
        estimate_work(pairwise.model, grid=0, conditions="auto", elevation=(1,) * 6).n_lmis == 4096
    )
    with pytest.raises(UsageError, match=r"4,096 LMIs per test .*Bernstein"):
        check_spec(pairwise, check_options(pairwise, grid=0, elevate=1))


def test_the_grid_is_refused_with_a_smaller_grid_suggested():
    # Before issue 13, q = 5 with two states ran for 20 minutes. Above 4,096 points the
    # grid is now a Sobol' sample plus vertices and edge midpoints (issue 10).
    prepared = prepare(parse_spec(_spec_text(5), file="q5.yaml"), "q5.yaml")
    assert estimate_work(prepared.model, grid=11).grid_points == 4096 + 32 + 80
    with pytest.raises(UsageError, match=r"4,208 \(a Sobol' sample.*use 3 points per axis"):
        check_spec(prepared, check_options(prepared), limits=WorkLimits(max_grid_points=1000))
    with pytest.raises(UsageError, match=r"4\^5 = 1,024 points.*use 3 points per axis"):
        check_spec(
            prepared, check_options(prepared, grid=4), limits=WorkLimits(max_grid_points=1000)
        )


@pytest.mark.parametrize("bad", [0, -1, True, 2.5])
def test_limits_validate_themselves(bad):
    with pytest.raises(UsageError, match="positive integer"):
        WorkLimits(max_lmis=bad)
    assert WorkLimits().max_lmis == DEFAULT_MAX_LMIS


def test_cli_exits_2_and_accepts_max_lmis(tmp_path: Path):
    path = tmp_path / "q11.yaml"
    path.write_text(_spec_text(11), encoding="utf-8")
    refused = CliRunner().invoke(app, ["design", str(path)])
    assert refused.exit_code == 2 and "--max-lmis" in refused.output and "2048" in refused.output
    listed = CliRunner().invoke(app, ["vertices", "--json", "--max-lmis", "2048", str(path)])
    assert listed.exit_code == 0, listed.output
