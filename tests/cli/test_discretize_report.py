"""A ``discretize:`` spec end to end: eq. (35) in discrete time, the continuous check beside
the discretised one (``continuous``, ``sampling_cost``), and output that says what happened
(issue 20)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from cli_helpers import flat, run, strict_json

from lpvtool.errors import UsageError
from lpvtool.pipeline.budget import WorkLimits, check_work
from lpvtool.pipeline.run import prepare, work_estimate
from lpvtool.spec.load import parse_spec

SPEC = """\
name: mass_spring
constants: {m: 2, b: 0.5}
parameters:
  theta: [1, 3]
states: [z, z_dot]
inputs: [u]
model:
  A: [[0, 1], ["-theta/m", "-b/m"]]
  B: [[0], ["1/m"]]
design: {method: lqr, Q: identity, R: 1}
discretize: {sample_time: 0.01, method: zoh, degree: 2, cells: 4}
simulations:
  track:
    t_final: 5
    parameters: {theta: "2"}
    controller: tracking3
    reference: {x_d: [1, 0]}
    epsilon: 0.01
"""


@pytest.fixture(scope="module")
def spec_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("dt") / "ms.yaml"
    path.write_text(SPEC, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def report(spec_path: Path) -> dict:
    result = run("check", spec_path, "--json")
    assert result.exit_code in (0, 1, 3), result.output  # never a refusal of eq. (35)
    return strict_json(result.stdout)


def test_the_integral_action_runs_on_the_discretised_plant(report: dict) -> None:
    aug = report["augmented"]
    assert "failure" not in aug or not aug["failure"]
    assert len(aug["gains"][0][0]) == 4  # [K_o,i K_i] on the 2n = 4 augmented states
    assert aug["counts_toward_verdict"] is False


def test_the_continuous_check_is_reported_beside_the_discretised_one(report: dict) -> None:
    cont = report["continuous"]
    assert cont["verdict"] == "certified"  # the continuous mass-spring loop is certified
    assert {"closed_loop_qs", "lq_cost", "l2_gain"} <= {t["name"] for t in cont["tests"]}
    assert cont["frozen_peak"] > 0
    cost = report["sampling_cost"]
    assert cost["verdict"] == {"discrete": report["verdict"], "continuous": "certified"}
    peak = cost["frozen_peak"]
    assert peak["discrete"] == report["frozen"]["hinf"]["max_norm"]
    assert peak["ratio"] == pytest.approx(peak["discrete"] / peak["continuous"])
    rows = {r["name"]: r for r in cost["tests"]}
    assert rows["l2_gain"]["status"]["continuous"] == "certified"
    assert rows["l2_gain"]["gamma_min"]["continuous"] > 0
    assert report["remainder"]["method"] == "zoh" and report["remainder"]["cells"] == 4


def test_the_output_names_the_discretisation_and_the_sampling_cost(spec_path: Path) -> None:
    result = run("check", spec_path)
    text = flat(result.stdout)
    assert "discrete time, Ts = 0.01 s, rates per step" in text
    assert "zoh of the continuous plant, degree 2 in theta, 4 cells, remainder ≤" in text
    assert "on every cell" in text and "on the whole box" in text
    assert "sampling cost discrete continuous" in text
    assert "frozen ℓ2 / L2 peak" in text
    for command in ("vertices", "design"):
        out = flat(run(command, spec_path).stdout)
        assert "discrete time, Ts = 0.01 s (x[k+1] = A x[k] + B u[k])" in out
        assert "polynomial A_d, B_d, B_w,d; zoh of the continuous plant" in out


def test_the_work_estimate_counts_both_checks_and_the_cells(spec_path: Path) -> None:
    prepared = prepare(parse_spec(SPEC, file=str(spec_path)), str(spec_path))
    estimate = work_estimate(prepared)
    assert estimate.checks == 2 and estimate.zoh_cells == 4
    assert estimate.companion is not None and estimate.companion.companion is None
    companion = estimate.companion
    small = replace(estimate, n_lmis=1, companion=replace(companion, n_lmis=10))
    check_work(replace(small, companion=replace(companion, n_lmis=1)), WorkLimits(max_lmis=5))
    with pytest.raises(UsageError, match="10 LMIs"):  # the continuous check counts too
        check_work(small, WorkLimits(max_lmis=5))


def test_no_next_step_suggests_what_a_discretised_plant_refuses(report: dict) -> None:
    """--cover and synthesis both refuse a model with a remainder: never the hint."""
    hint = report.get("next_step") or {}
    assert hint.get("hint") not in ("cover", "synthesis")


def test_the_cost_line_names_the_cells_and_the_continuous_check(spec_path: Path) -> None:
    from lpvtool.cli.progress import work_line
    from lpvtool.pipeline.run import check_options

    prepared = prepare(parse_spec(SPEC, file=str(spec_path)), str(spec_path))
    line, _ = work_line(prepared, check_options(prepared))
    assert "zoh on 4 cells, then the continuous check beside it" in line


@pytest.mark.parametrize(
    ("poles", "continuous"),
    [("[0.9, 0.95]", "certified"), ("[0, 0.5]", None)],
)
def test_placement_compares_with_the_poles_the_zoh_samples_to(
    tmp_path: Path, poles: str, continuous: str | None
) -> None:
    """place: the continuous check uses s = ln(p)/Ts; a deadbeat p = 0 has none (a note)."""
    text = SPEC.replace(
        "design: {method: lqr, Q: identity, R: 1}", f"design: {{method: place, poles: {poles}}}"
    )
    path = tmp_path / "place.yaml"
    path.write_text(text, encoding="utf-8")
    result = run("check", path, "--json")
    assert result.exit_code in (0, 1, 3), result.output
    block = strict_json(result.stdout)["continuous"]
    if continuous is None:
        assert "p = 0 (deadbeat)" in block["failure"]
    else:
        assert block["verdict"] == continuous
