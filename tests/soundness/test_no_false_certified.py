"""Regression tests from the independent soundness review: no false 'certified'."""

import functools
import json
import tempfile
from pathlib import Path

import pytest
from typer.testing import CliRunner

from lpvtool.cli import app

# ẋ = ((2^53 + 2) − (2^53 + 1)) x = +x exactly; float64 forms A − BK as −1 or 0.
CANCELLATION = """
name: bk4
parameters: {theta: [0, 1]}
states: [x]
inputs: [u1, u2, u3, u4]
model:
  A: [[9007199254740994]]
  B: [[1, 1, 1, 1]]
design:
  method: gains
  gains:
    - [[1], [9007199254740994], [-1], [-1]]
    - [[1], [9007199254740994], [-1], [-1]]
"""

# A = +1/2 exactly, but float64 evaluates the expression as −2.
EXPRESSION = """
name: trig
constants: {s: "cos(17)**2 + sin(17)**2"}
parameters: {theta: [0, 1]}
states: [x]
inputs: [u]
model:
  A: [["10**16*s - 10**16 + 1/2"]]
  B: [[1]]
design: {method: gains, gains: [[[0]], [[0]]]}
"""

# K(θ) = [1e6, 1e-9(θ − 0.55)] varies; the closed loop is +1 at θ = 0.55.
NEARLY_EQUAL_GAINS = """
name: keq
parameters: {theta: [0, 1]}
states: [x]
inputs: [u1, u2]
model:
  A: [[1]]
  B: [[0, "10**12*(theta - 11/20)"]]
design:
  method: gains
  gains:
    - [[1000000], [-5.5e-10]]
    - [[1000000], [4.5e-10]]
"""


@functools.cache
def _check_text(text: str, grid: str) -> tuple[int, str, str]:
    """``check --json --grid GRID`` of the spec ``text``: exit code, stdout and output.

    Cached: the NEARLY_EQUAL_GAINS check (about 20 s of CPU) is asked for by two tests,
    and the CLI's result is a function of its arguments and the spec alone.
    """
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "s.yaml"
        path.write_text(text)
        res = CliRunner().invoke(app, ["check", str(path), "--json", "--grid", grid])
    return res.exit_code, res.stdout, res.output


@pytest.mark.parametrize("text", [CANCELLATION, EXPRESSION, NEARLY_EQUAL_GAINS])
@pytest.mark.parametrize("grid", ["11", "0"])
def test_unstable_closed_loops_are_never_certified(text, grid):
    code, stdout, output = _check_text(text, grid)
    assert code in (1, 3), output
    report = json.loads(stdout)
    for t in report["tests"]:
        if t["name"] in ("open_loop_qs", "closed_loop_qs", "lq_cost", "l2_gain", "central_point"):
            assert t["status"] != "certified", (t["name"], t["message"])


def test_nearly_equal_gains_get_pairwise_conditions():
    # the default grid (11): the choice of conditions comes before the grid in any case
    report = json.loads(_check_text(NEARLY_EQUAL_GAINS, "11")[1])
    qs = next(t for t in report["tests"] if t["name"] == "closed_loop_qs")
    assert qs["conditions"] == "bernstein"  # the default where pairwise is needed; not vertex


# -- second review -------------------------------------------------------------------

DATA = "tests/data/soundness/"


def _check(path, *extra):
    res = CliRunner().invoke(app, ["check", path, "--json", *extra])
    return res.exit_code, (json.loads(res.stdout) if res.stdout.strip() else None), res


@pytest.mark.parametrize("grid", ["11", "0"])
def test_denominator_sign_is_decided_exactly(grid):
    """d is −1e-28 at one vertex (float64 says +2.8e-17): a pole inside the box."""
    code, report, _ = _check(DATA + "pole_inside.yaml", "--grid", grid)
    assert code != 0
    assert report["dependence"]["A"]["denominator_sign"] == "changes sign"
    assert all(t["status"] != "certified" for t in report["tests"])


def test_a_pole_at_a_declared_endpoint_is_not_missed():
    """R ∈ [0, 1/3] with log(1/3 − R): the float box is rounded outward, so it is caught."""
    res = CliRunner().invoke(app, ["check", DATA + "logpole.yaml", "--grid", "0"])
    assert res.exit_code == 2
    assert "log(1/3 - R)" in res.output


def test_no_false_infeasible_on_a_stiff_stable_plant():
    """ẋ = −(1 + r)x, r ∈ [0, 1e12] is proven by Q = 1; never call it infeasible."""
    code, report, _ = _check(DATA + "stiff.yaml")
    assert code in (0, 3)
    for t in report["tests"]:
        if t["name"] in ("closed_loop_qs", "lq_cost", "l2_gain"):
            assert t["status"] not in ("conditions_infeasible", "refuted"), t["message"]


def test_a_clear_frozen_instability_is_called_unstable():
    code, report, _ = _check(DATA + "frozen_diag.yaml")
    assert code == 1
    assert report["frozen"]["unstable"] is True


def test_repeated_stable_poles_are_stable_not_marginal():
    code, report, _ = _check("specs/mass_spring.yaml")
    assert code == 0 and report["frozen"]["stable"] is True
