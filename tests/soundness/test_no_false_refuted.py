"""Regression tests from the second soundness review: no false 'refuted', no false bound.

- A refutation's witness θ must lie in the declared box, not only in the float box
  rounded outward from it (which certificates cover).
- The frozen lower bound that reports and the verdict line give is proven (interval
  arithmetic), and printed rounded down; γ_min is printed rounded up.
- l2_gain's property is (23)'s: internal stability with the L2 bound.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from lpvtool.cli import app
from lpvtool.plant.model import admissible_point, build_model
from lpvtool.spec import parse_spec


def gain_spec(name: str, bounds: str, Dw: str) -> str:
    """ẋ = −x + 0·w, z = D_w(θ) w, K = 0: the frozen gain z ← w is |D_w(θ)|."""
    return f"""
name: {name}
parameters:
  th: {bounds}
states: [x]
inputs: [u]
disturbances: [w]
outputs: [z]
model:
  A: [[-1]]
  B: [[1]]
  C: [[0]]
  D: [[0]]
  Bw: [[0]]
  Dw: [["{Dw}"]]
design: {{method: gains, gains: [[[0]], [[0]]]}}
"""


# th ∈ [1/3 − 1e-6, 1/3] with D_w = 1 + 1e6 (th − 1/3) ≤ 1, so every frozen gain is ≤ 1
# < γ = 1.00000000001. The float box ends at 0.33333333333333337 > 1/3, where the gain is
# above γ: a witness there would be a false refutation.
OUTSIDE_GAIN = gain_spec("outward", "[1/3 - 1/10**6, 1/3]", "1 + 10**6*(th - 1/3)")

# a(θ) = (3θ)^64 − 1 − 5e-15 ≤ −5e-15 on [0.33, 1/3]: stable, with P = 1; at the float
# bound 0.33333333333333337 it is positive.
OUTSIDE_STABILITY = """
name: outward_stability
parameters:
  th: [0.33, 1/3]
states: [x]
inputs: [u]
model:
  A: [["(3*th)**64 - 1 - 5/10**15"]]
  B: [[1]]
design: {method: gains, gains: [[[0]], [[0]]]}
"""

# D_w = θ², written so that float64 evaluation cancels to garbage: the true peak is 1.
CANCELLING_DW = gain_spec("cancel", "[0, 1]", "(th + 10**8)**2 - 10**16 - 2*10**8*th")

# x1 is unstable but hidden from w and z: the frozen input–output gain is at most 1.
HIDDEN_MODE = """
name: hidden
parameters:
  th: [0, 1]
states: [x1, x2]
inputs: [u]
disturbances: [w]
outputs: [z]
model:
  A: [[1, 0], [0, "-1 - th"]]
  B: [[0], [1]]
  C: [[0, 1]]
  D: [[0]]
  Bw: [[0], [1]]
  Dw: [[0]]
design: {method: gains, gains: [[[0, 0]], [[0, 0]]]}
"""


def check(tmp_path: Path, text: str, *args: str) -> tuple[int, dict[str, Any], str]:
    path = tmp_path / "s.yaml"
    path.write_text(text, encoding="utf-8")
    report_file = tmp_path / "r.json"
    runner = CliRunner()
    quiet = runner.invoke(app, ["check", str(path), "-q", *args])
    runner.invoke(app, ["check", str(path), "-o", str(report_file), *args])
    return quiet.exit_code, json.loads(report_file.read_text()), quiet.output


def statuses(report: dict[str, Any]) -> dict[str, str]:
    return {t["name"]: t["status"] for t in report["tests"]}


def test_the_declared_box_is_kept_inside_the_outward_float_box() -> None:
    model = build_model(parse_spec(OUTSIDE_GAIN))
    ((lo, hi),) = model.declared or ()
    assert float(model.polytope.upper[0]) > 1 / 3 >= hi  # outward: the float above 1/3
    assert hi == np.nextafter(model.polytope.upper[0], -np.inf)  # inward: one ulp below
    assert lo >= float(model.polytope.lower[0])
    moved = admissible_point(model, model.polytope.vertices[1])
    assert moved is not None and moved[0] == hi


def test_a_gain_above_gamma_only_outside_the_declared_box_is_not_refuted(
    tmp_path: Path,
) -> None:
    code, report, _ = check(tmp_path, OUTSIDE_GAIN, "--gamma", "1.00000000001")
    assert statuses(report)["l2_gain"] != "refuted"
    assert code != 1
    bound = report["frozen"]["hinf"]
    assert bound["lower_bound"] <= 1.0  # the true peak is 1, at th = 1/3
    assert bound["lower_bound_at"]["th"] <= 1 / 3


def test_instability_only_outside_the_declared_box_is_not_refuted(tmp_path: Path) -> None:
    code, report, _ = check(tmp_path, OUTSIDE_STABILITY)
    assert statuses(report)["closed_loop_qs"] != "refuted"
    assert code != 1


def test_the_reported_frozen_bound_is_proven_not_a_float_estimate(tmp_path: Path) -> None:
    """The float64 σ_max of the cancelling D_w is far above its true peak of 1."""
    _, report, out = check(tmp_path, CANCELLING_DW, "--gamma", "1.5")
    hinf = report["frozen"]["hinf"]
    assert hinf["lower_bound"] is not None and hinf["lower_bound"] <= 1.0
    assert statuses(report)["l2_gain"] != "refuted"
    shown = re.search(r"frozen ≥ (\S+)", out)
    assert shown is None or float(shown.group(1)) <= 1.0


def test_printed_bounds_are_rounded_the_safe_way(tmp_path: Path) -> None:
    root = Path(__file__).resolve().parents[2]
    result = CliRunner().invoke(app, ["check", str(root / "specs" / "buck.yaml"), "--json"])
    report = json.loads(result.output)
    line = CliRunner().invoke(app, ["check", str(root / "specs" / "buck.yaml"), "-q"]).output
    l2 = next(t for t in report["tests"] if t["name"] == "l2_gain")
    gmin = float(re.search(r"γ_min ([0-9.e+-]+)", line).group(1))  # type: ignore[union-attr]
    frozen = float(re.search(r"frozen ≥ (\S+)", line).group(1))  # type: ignore[union-attr]
    assert gmin >= l2["gamma_min"]
    assert frozen <= report["frozen"]["hinf"]["lower_bound"]


def test_a_hidden_unstable_mode_refutes_l2_gain_and_says_what_was_refuted(
    tmp_path: Path,
) -> None:
    code, report, _ = check(tmp_path, HIDDEN_MODE, "--gamma", "2")
    l2 = next(t for t in report["tests"] if t["name"] == "l2_gain")
    assert code == 1 and statuses(report)["closed_loop_qs"] == "refuted"
    assert l2["status"] == "refuted"
    assert "internal stability" in l2["message"] and "hidden" in l2["message"]


@pytest.mark.parametrize(
    ("x", "toward", "shown"),
    [(10.037383, "down", "10.03"), (212.0056, "up", "212.1"), (0.01, "up", "0.01")],
)
def test_directed_rounding_of_printed_bounds(x: float, toward: str, shown: str) -> None:
    from lpvtool.numerics.rounding import bound_text

    assert bound_text(x, 4, toward) == shown  # type: ignore[arg-type]


@pytest.mark.parametrize("toward", ["down", "up"])
def test_a_bound_near_its_rival_keeps_its_side_at_16_digits(toward: str) -> None:
    """The review's case: 6.3067722008766625 against a rival one ulp away."""
    from lpvtool.numerics.rounding import bound_text

    x = 6.3067722008766625
    for digits in (16, 17):
        text = bound_text(x, digits, toward)  # type: ignore[arg-type]
        assert (float(text) <= x) if toward == "down" else (float(text) >= x)
