"""``objective: actuator_region``: gains whose certified region contains given starts (issue 21)."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from lpvtool.analysis.actuator import actuator_check
from lpvtool.errors import SpecError
from lpvtool.lmi.invariant_ellipsoid import ellipsoid_level
from lpvtool.pipeline.run import design_run, prepare
from lpvtool.spec import load_spec, parse_spec
from lpvtool.synth.actuator import box_corners

DATA = Path(__file__).parent.parent / "data" / "actuator"

ONE_STATE = """
name: one
{time}parameters: {{a: [{a_lo}, {a_hi}]}}
states: [x]
inputs: [u]
{bounds}model: {{A: [["a"]], B: [[{b}]]}}
design:
  method: synthesis
  objective: actuator_region
{starts}"""


def _text(*, time="", a=(-1, 2), b=2, bounds="input_bounds: {u: [-3, 3]}\n", starts=None):
    starts = "  initial_states: {x: [-1, 1.2]}\n" if starts is None else starts
    return ONE_STATE.format(time=time, a_lo=a[0], a_hi=a[1], b=b, bounds=bounds, starts=starts)


def _design(text: str):
    spec = parse_spec(text, file="t.yaml")
    prepared = prepare(spec, "t.yaml")
    return spec, prepared, design_run(prepared)


def _inside(Q: np.ndarray, x: np.ndarray, x_eq: np.ndarray) -> bool:
    e = [Fraction(float(a)) - Fraction(float(c)) for a, c in zip(x, x_eq, strict=True)]
    return ellipsoid_level(Q, e) <= 1


@pytest.mark.parametrize("time", ["", "time: {domain: discrete, sample_time: 0.1}\n"])
def test_box_of_starts_lies_in_the_certified_region(time):
    """The region of the synthesised gains contains the box, continuous and discrete."""
    a = (-1, 2) if not time else (0.2, 1.3)
    spec, prepared, run = _design(_text(time=time, a=a))
    result = run.synthesis
    assert result is not None and result.problem.objective == "actuator_region"
    assert result.verified
    assert ("(E1d)" in result.message) == bool(time)
    for corner in box_corners(np.array([-1.0]), np.array([1.2])):
        assert _inside(result.Q, corner, np.zeros(1))
    # check proves the same gains on its own, and its region reaches the box too
    K = np.asarray(run.gains.K)
    radius = 3 / np.max(np.abs(K))  # the one-state linear region |x| ≤ ū / max |K_i|
    assert radius >= 1.2
    check = actuator_check(prepared.model, run.gains, input_bounds=spec.input_bounds)
    assert check.regions[0].result.status == "certified"
    assert check.regions[0].size.semi_axes[0] >= 1.2


def test_scenario_starts_around_their_equilibrium_are_placed_inside_by_check():
    """buck at R = 3: the far start x0 = 0 (outside the LQR region) lies in the new one."""
    spec = load_spec(DATA / "buck_region.yaml")
    prepared = prepare(spec, str(DATA / "buck_region.yaml"))
    run = design_run(prepared)
    assert run.synthesis is not None and run.synthesis.verified
    check = actuator_check(
        prepared.model,
        run.gains,
        input_bounds=spec.input_bounds,
        scenarios=spec.simulations,
        file=spec.file,
        locate=spec.where,
    )
    region = next(r for r in check.regions if r.equilibrium.scenarios == ("tracking", "far"))
    assert region.result.status == "certified", region.result.message
    assert all(p.inside for p in region.placements)
    assert region.synthesis is None  # nothing left to synthesise


def _error(text: str) -> SpecError:
    with pytest.raises(SpecError) as err:
        _design(text)
    return err.value


def test_missing_input_bounds_is_a_located_error():
    err = _error(_text(bounds=""))
    assert err.path == "design.objective" and err.line is not None
    assert "input_bounds" in err.message


def test_initial_states_with_another_objective_is_a_located_error():
    text = _text().replace("objective: actuator_region", "objective: decay")
    err = _error(text)
    assert err.path == "design.initial_states" and err.line is not None


@pytest.mark.parametrize(
    ("starts", "path", "words"),
    [
        ("  initial_states: everywhere\n", "design.initial_states", "scenarios"),
        ("  initial_states: {y: [0, 1]}\n", "design.initial_states.y", "unknown key"),
        ("  initial_states: {x: [2, 1]}\n", "design.initial_states.x", "lo ≤ hi"),
        ("  initial_states: {x: [0, 0]}\n", "design.initial_states", "origin alone"),
        ("", "design.objective", "simulations"),
    ],
)
def test_bad_initial_states_are_located_errors(starts, path, words):
    err = _error(_text(starts=starts))
    assert err.path == path and err.line is not None, err
    assert words in err.message


def test_bounds_that_exclude_the_equilibrium_input_are_a_spec_error():
    err = _error(_text(bounds="input_bounds: {u: [0.5, 3]}\n"))
    assert err.path == "input_bounds.u"
    assert "does not contain the equilibrium input" in err.message
