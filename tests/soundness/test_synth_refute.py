"""When a synthesis is proven impossible (exit 1), and when it is only not found (exit 3).

"B = 0 at vertex i, so λ(A_i) is a pole of every closed loop there" proves that no gain
exists only when vertex i is a θ the plant takes: a vertex of the plant's own box (not
of a covering) inside the declared bounds (the float box is rounded outward).  Also: a
rate range must contain 0, and the rate table prints an unstable frozen peak.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import flat, run
from rich.console import Console

from lpvtool.errors import SpecError, SynthesisInfeasible, classify
from lpvtool.pipeline.run import design_run, prepare
from lpvtool.render.rates import frozen_peak_text, render_rates
from lpvtool.spec import parse_spec

# The reviewer's covering: th = 0 forces q = th² + 1 = 1, so the covering vertex
# (th = 0, q = 2), where B = 0 and A = 1/2, is reached by no θ.  K = 1 meets the region:
# A − B K = th² − 1/2 − th(th² + 1) < −0.1 on [0, 1].
COVER2 = """\
name: synth_cover2
parameters:
  th: [0, 1]
scheduling:
  q: "th**2 + 1"
states: [x]
inputs: [u]
model:
  A: [["th**2 - 1/2"]]
  B: [["th*(th**2 + 1)"]]
design:
  method: synthesis
  objective: feasible
  region: {decay: 0.1}
"""

# R's upper bound 1/3 is rounded outward: at that vertex (one ulp above 1/3, E = 0)
# A = −1 + 1.7e-10 lies outside Re λ < −0.99999999995, but on the declared box
# A ≤ −1 everywhere, so K = 0 meets the region.
OUTWARD = """\
name: synth_outward
parameters:
  E: [0, 1]
  R: [1/3 - 1/10**7, 1/3]
states: [x]
inputs: [u]
model:
  A: [["3*10**6*R - 10**6 - 1"]]
  B: [["E"]]
design:
  method: synthesis
  objective: feasible
  region: {decay: 0.99999999995}
"""

# Binary-float bounds: the vertex E = 0 is a θ of the declared box, B = 0 there and
# λ = 1 is outside the region: proven.
PLANT = """\
name: synth_plant
parameters:
  E: [0, 1]
states: [x]
inputs: [u]
model:
  A: [[1]]
  B: [["E"]]
design:
  method: synthesis
  objective: feasible
  region: {decay: 0.1}
"""


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def _infeasible(text: str, name: str) -> SynthesisInfeasible:
    with pytest.raises(SynthesisInfeasible) as caught:
        design_run(prepare(parse_spec(text), f"{name}.yaml"))
    return caught.value


def test_the_premises_of_the_reviewer_specs() -> None:
    th = np.linspace(0.0, 1.0, 1001)
    assert np.all(th**2 - 0.5 - th * (th**2 + 1) < -0.1)  # K = 1 on the plant of COVER2
    R = np.linspace(1 / 3 - 1e-7, 1 / 3, 1001)
    assert np.all(3e6 * R - 1e6 - 1 <= -1 + 1e-9)  # K = 0 on the declared box of OUTWARD


def test_a_covering_vertex_proves_nothing(tmp_path: Path) -> None:
    exc = _infeasible(COVER2, "synth_cover2")
    assert not exc.proven and classify(exc).kind == "no_solution"
    assert "corner of the covering box (th, q), which no θ need reach" in str(exc)
    result = run("design", _write(tmp_path, "synth_cover2", COVER2))
    assert result.exit_code == 3, result.output
    out = flat(result.output)
    assert "no gains found:" in out and "not proven" in out and "proven infeasible" not in out


def test_a_vertex_outside_the_declared_box_proves_nothing(tmp_path: Path) -> None:
    exc = _infeasible(OUTWARD, "synth_outward")
    assert not exc.proven and classify(exc).kind == "no_solution"
    assert "lies on the outward-rounded bound, outside the declared box" in str(exc)
    assert "not proven outside the region" in str(exc)
    result = run("design", _write(tmp_path, "synth_outward", OUTWARD))
    assert result.exit_code == 3, result.output
    assert "proven infeasible" not in flat(result.output)


def test_a_vertex_of_the_declared_box_of_the_plant_proves_it(tmp_path: Path) -> None:
    exc = _infeasible(PLANT, "synth_plant")
    assert exc.proven and classify(exc).kind == "infeasible"
    text = str(exc)
    assert "proven infeasible" in text and "the model is the plant itself" in text
    assert "vertex 1 (E=0) is a θ of the declared box" in text
    result = run("design", _write(tmp_path, "synth_plant", PLANT))
    assert result.exit_code == 1, result.output
    assert "synthesis infeasible:" in flat(result.output)


def test_the_proof_is_redone_inside_the_declared_box() -> None:
    """R = 0.1 is rounded outward; at the float inside, the mode is still far outside."""
    buck = Path(__file__).resolve().parents[2] / "specs" / "buck_synth.yaml"
    text = buck.read_text(encoding="utf-8").replace('scheduling:\n  rho: "1/R"\n', "")
    head, _, rest = text.partition("design:")
    _, _, tail = rest.partition("analysis:")
    spec = f"{head}design:\n  method: synthesis\n  objective: feasible\n"
    spec += f"  region: {{decay: 100}}\nanalysis:{tail}"
    exc = _infeasible(spec, "buck_plant")
    assert exc.proven, str(exc)
    assert "outside the declared box; the proof holds at the nearest θ" in str(exc)
    assert "R=0.10000000000000001" in str(exc)


@pytest.mark.parametrize("rate", ["[1, 2]", "[-2, -1]", "[1e-9, 1]"])
def test_a_rate_range_without_zero_is_a_located_spec_error(tmp_path: Path, rate: str) -> None:
    text = PLANT.replace("E: [0, 1]", f"E: {{range: [0, 1], rate: {rate}}}")
    with pytest.raises(SpecError, match=r"parameters\.E\.rate: expected lo ≤ 0 ≤ hi") as err:
        parse_spec(text, file="rates.yaml")
    assert ":3:" in str(err.value) and "θ frozen" in str(err.value)
    result = run("check", _write(tmp_path, "rates", text))
    assert result.exit_code == 2, result.output
    assert "expected lo ≤ 0 ≤ hi" in flat(result.output)


@pytest.mark.parametrize("rate", ["[0, 2]", "[-2, 0]", "[-1, 1]", "0"])
def test_a_rate_range_with_zero_is_accepted(rate: str) -> None:
    text = PLANT.replace("E: [0, 1]", f"E: {{range: [0, 1], rate: {rate}}}")
    assert parse_spec(text).parameters[0].rate is not None


def test_an_unstable_frozen_peak_is_printed_without_a_number() -> None:
    peak = {"lower_bound": None, "at": {"th": 0.0}, "stable": False, "peak_frequency": None}
    assert "not Hurwitz" in frozen_peak_text(peak) and "≥" not in frozen_peak_text(peak)
    assert "no finite lower bound" in frozen_peak_text({"lower_bound": None, "at": None})
    text = frozen_peak_text({"lower_bound": 10.03745, "at": {"E": 2.0}})
    assert "≈ 10.0374 " in text and "an estimate" in text  # float64: rounded down, not proven
    report = {
        "rate_bounded": {
            "rates_text": "0 ≤ dth/dt ≤ 2",
            "tests": [],
            "frozen_peak": peak,
        }
    }
    buf = io.StringIO()
    render_rates(report, Console(file=buf, width=200))
    assert "frozen H∞ peak" in buf.getvalue() and "not Hurwitz" in buf.getvalue()


def test_check_prints_an_unstable_frozen_peak(tmp_path: Path) -> None:
    """An unstable frozen loop under declared rates: the text report, not an internal error."""
    text = """\
name: rate_unstable
parameters:
  th: {range: [0, 1], rate: [0, 2]}
states: [x]
inputs: [u]
model:
  A: [["1 - 2*th"]]
  B: [[1]]
design: {method: gains, gains: [[[0]], [[0]]]}
"""
    result = run("check", _write(tmp_path, "rate_unstable", text), "--grid", 5)
    assert "internal error" not in result.output, result.output
    assert result.exit_code == 1, result.output
    assert "not Hurwitz" in flat(result.output)


# B = 0 at θ = 0, where A has the lightly damped modes −0.01 ± j (ζ = 0.01 < 0.5): no
# gain moves them into the damping cone, but a stable mode outside a cone cannot be
# proven outside by the inertia theorem, so lpvtool does not claim it (exit 3).
LIGHTLY_DAMPED = """\
name: lightly_damped
parameters:
  th: [0, 1]
states: [x1, x2]
inputs: [u]
model:
  A: [[-0.01, 1], [-1, -0.01]]
  B: [[0], [th]]
design:
  method: synthesis
  objective: feasible
  region: {damping: 0.5}
"""

# The same plant with the modes at +0.01 ± j: Re λ > 0 is outside every damping cone.
GROWING = LIGHTLY_DAMPED.replace("-0.01", "0.01").replace("lightly_damped", "growing")


@pytest.mark.parametrize(("text", "code"), [(LIGHTLY_DAMPED, 3), (GROWING, 1)])
def test_damping_cones_are_proven_only_by_an_unstable_mode(
    tmp_path: Path, text: str, code: int
) -> None:
    spec = tmp_path / "s.yaml"
    spec.write_text(text, encoding="utf-8")
    result = run("design", spec)
    assert result.exit_code == code, result.output
    assert ("not proven" in flat(result.output)) == (code == 3)
