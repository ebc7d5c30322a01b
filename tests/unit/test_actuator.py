"""The test under actuator limits: the certified linear region (E1)–(E2), issue 21 part 2."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from lpvtool.analysis.actuator import actuator_check, placement, tracking_equilibrium
from lpvtool.errors import SpecError
from lpvtool.pipeline.run import design_for, prepare
from lpvtool.spec import load_spec, parse_spec

DATA = Path(__file__).parent.parent / "data" / "actuator"

ONE_STATE = """
name: one
parameters: {{a: [{a_lo}, {a_hi}]}}
states: [x]
inputs: [u]
input_bounds: {{u: [{lo}, {hi}]}}
model: {{A: [["a"]], B: [[{b}]]}}
design: {{method: gains, gains: [[[{k}]], [[{k}]]]}}
"""


def _run(text: str | None = None, path: Path | None = None):
    spec = parse_spec(text, file="t.yaml") if text is not None else load_spec(path)
    prepared = prepare(spec, str(path) if path else "t.yaml")
    gains = design_for(prepared)
    check = actuator_check(
        prepared.model,
        gains,
        input_bounds=spec.input_bounds,
        scenarios=spec.simulations,
        state_box=spec.state_bounds,
        file=spec.file,
        locate=spec.where,
    )
    return prepared, gains, check


@pytest.mark.parametrize(
    ("a_lo", "a_hi", "b", "k", "u_max"),
    [(-1, 2, 2, 4, 3), (-3, 0.5, 1, 1.5, 0.2), (0, 1, -2, -3, 7.5)],
)
def test_one_state_region_is_u_max_over_k(a_lo, a_hi, b, k, u_max):
    """x' = a x + b u, |u| ≤ ū, u = −K x: the certified linear region is |x| ≤ ū / |K|."""
    text = ONE_STATE.format(a_lo=a_lo, a_hi=a_hi, b=b, k=k, lo=-u_max, hi=u_max)
    _, _, check = _run(text)
    (region,) = check.regions
    assert region.result.status == "certified", region.result.message
    assert region.result.invariance.verified and region.result.inputs.verified
    radius = region.size.semi_axes[0]
    assert radius == pytest.approx(u_max / abs(k), rel=1e-6)
    assert radius <= u_max / abs(k)  # never larger than the true linear region


def test_one_state_unstable_loop_is_not_certified():
    """a − bK > 0 at a vertex: no invariant ellipsoid, so the region is not certified."""
    text = ONE_STATE.format(a_lo=-1, a_hi=3, b=1, k=2, lo=-1, hi=1)
    _, _, check = _run(text)
    assert check.regions[0].result.status != "certified"


def test_bounds_that_exclude_the_equilibrium_input_are_a_located_spec_error():
    text = ONE_STATE.format(a_lo=-1, a_hi=2, b=2, k=4, lo=0.5, hi=3)
    with pytest.raises(SpecError) as err:
        _run(text)
    assert err.value.path == "input_bounds.u"
    assert err.value.line is not None
    assert "does not contain the equilibrium input" in err.value.message


def test_equilibrium_on_the_limit_gives_no_region():
    text = ONE_STATE.format(a_lo=-1, a_hi=2, b=2, k=4, lo=0, hi=3)
    _, _, check = _run(text)
    assert check.regions[0].result.status == "not_applicable"
    assert "on its limit" in check.regions[0].result.message


def test_buck_tracking_equilibrium_is_exact_and_x0_placed():
    prepared, _, check = _run(path=DATA / "buck_tracking.yaml")
    found = tracking_equilibrium(prepared.model, np.array([15.0, 5.0]))
    assert not isinstance(found, str)
    region = next(r for r in check.regions if r.equilibrium.scenarios == ("tracking", "far"))
    assert region.result.status == "certified", region.result.message
    lo, hi = region.equilibrium.u_lo[0], region.equilibrium.u_hi[0]
    assert lo <= 15 / 40 and hi >= 15 / 20 and hi - lo < 0.375 + 1e-6
    places = {p.scenario: p for p in region.placements}
    assert not places["far"].inside and places["far"].level > 1
    assert region.size is not None and region.size.volume_ratio is not None
    assert 0 < region.size.volume_ratio < 1


def test_buck_tracking_x_d_off_equilibrium_is_not_covered():
    prepared, _, _ = _run(path=DATA / "buck_tracking.yaml")
    why = tracking_equilibrium(prepared.model, np.array([15.0, 4.0]))
    assert isinstance(why, str) and "not an equilibrium" in why


def test_placement_is_exact_on_the_boundary():
    Q = np.array([[4.0, 0.0], [0.0, 1.0]])
    assert placement("s", np.array([2.0, 0.0]), np.zeros(2), Q).inside
    assert not placement("s", np.array([2.0, 2.0**-40]), np.zeros(2), Q).inside


def test_buck_tracking_boundary_starts_never_saturate():
    """100 starts on the boundary of the certified region: u stays in [0, 1] for any E(t)."""
    prepared, gains, check = _run(path=DATA / "buck_tracking.yaml")
    region = next(r for r in check.regions if r.equilibrium.scenarios)
    Q = region.result.Q
    model = prepared.model
    x_d = np.array([15.0, 5.0])
    w, V = np.linalg.eigh(Q)
    root = (V * np.sqrt(w)) @ V.T
    box = model.polytope
    rng = np.random.default_rng(21)
    worst = 0.0
    for k in range(100):
        phi = 2 * np.pi * k / 100
        x0 = x_d + root @ np.array([np.cos(phi), np.sin(phi)])
        omega, phase = rng.uniform(10, 5000), rng.uniform(0, 2 * np.pi)

        def E(t, omega=omega, phase=phase):
            return np.array([30.0 + 10.0 * np.sin(omega * t + phase)])

        def u_of(t, x):
            theta = np.clip(E(t), box.lower, box.upper)
            K = box.interpolate(gains.K, theta)
            return 15.0 / theta[0] - K @ (x - x_d)

        def rhs(t, x):
            theta = np.clip(E(t), box.lower, box.upper)
            A, B = model.evaluate("A", theta[None])[0], model.evaluate("B", theta[None])[0]
            return A @ x + B @ u_of(t, x)

        sol = solve_ivp(rhs, (0, 0.02), x0, method="LSODA", rtol=1e-10, atol=1e-12, max_step=1e-4)
        assert sol.success
        for t, x in zip(sol.t, sol.y.T, strict=True):
            u = float(u_of(t, x)[0])
            worst = max(worst, -u, u - 1.0)
    assert worst <= 1e-6, f"u left [0, 1] by {worst}"


def test_synthesis_finds_gains_whose_region_contains_the_far_start():
    """The buck's far start x0 = 0 is outside the LQR region; synthesis finds gains for it."""
    from lpvtool.synth.actuator import synthesize_region

    prepared, _, check = _run(path=DATA / "buck_tracking.yaml")
    region = next(r for r in check.regions if r.equilibrium.scenarios)
    x0s = np.array([[0.0, 0.0], [15.5, 5.0], [20.0, 2.0]])
    found = synthesize_region(prepared.model, x0s, x_eq=region.equilibrium.x_eq, u_bar=region.u_bar)
    assert found.region.status == "certified", found.region.message
    assert found.contains and max(found.levels) <= 1
    # and check proves the same gains' region independently: the largest one it finds
    # may be another ellipsoid, but (E1)-(E2) hold for the synthesis's own Q.
    assert found.region.invariance.verified and found.region.inputs.verified


def test_one_state_synthesis_reaches_the_requested_interval():
    """a ∈ [−1, 2], b = 2, |u| ≤ 3: stability at a = 2 needs K > 1, |x| ≤ r needs |K| ≤ 3/r."""
    from lpvtool.errors import SynthesisInfeasible
    from lpvtool.synth.actuator import synthesize_region

    prepared, _, _ = _run(ONE_STATE.format(a_lo=-1, a_hi=2, b=2, k=4, lo=-3, hi=3))
    found = synthesize_region(
        prepared.model, np.array([[-2.0], [2.0]]), x_eq=np.zeros(1), u_bar=np.array([3.0])
    )
    assert found.contains and found.region.status == "certified"
    assert np.all(np.abs(found.K[:, 0, 0]) <= 1.5 + 1e-9)
    assert found.K[1, 0, 0] > 1  # the vertex a = 2 (a − 2K < 0); a = −1 needs no gain
    with pytest.raises(SynthesisInfeasible):  # |x| ≤ 5 needs K ≤ 0.6 < 1
        synthesize_region(
            prepared.model, np.array([[5.0]]), x_eq=np.zeros(1), u_bar=np.array([3.0])
        )


def test_one_state_saturated_region_is_larger_and_inside_the_true_one():
    """a ∈ [−1, 0.5], b = 1, K = 2, |u| ≤ 1: linear |x| ≤ 0.5; the saturated loop
    x' = 0.5 x − sat(2x) is attracted from |x| < 2 exactly, so the certified saturated
    region lies strictly between."""
    _, _, check = _run(ONE_STATE.format(a_lo=-1, a_hi=0.5, b=1, k=2, lo=-1, hi=1))
    (region,) = check.regions
    assert region.size.semi_axes[0] == pytest.approx(0.5, rel=1e-6)
    sat = region.saturated
    assert sat.status == "certified", sat.message
    radius = region.saturated_size.semi_axes[0]
    assert 0.5 < radius < 2.0


def test_buck_saturated_region_attracts_under_saturation():
    """Starts on the boundary of the saturated loop's region, with u clipped to [0, 1]:
    V = eᵀQ⁻¹e never grows, for E(t) anywhere in the box."""
    prepared, gains, check = _run(path=DATA / "buck_tracking.yaml")
    region = next(r for r in check.regions if r.equilibrium.scenarios)
    assert region.saturated.status == "certified", region.saturated.message
    Q = region.saturated.Q
    assert np.linalg.det(Q) > 10 * np.linalg.det(region.result.Q)  # larger than the linear one
    P = np.linalg.inv(Q)
    model, box = prepared.model, prepared.model.polytope
    x_d = np.array([15.0, 5.0])
    w, V = np.linalg.eigh(Q)
    root = (V * np.sqrt(w)) @ V.T
    rng = np.random.default_rng(5)
    for k in range(12):
        phi = 2 * np.pi * k / 12
        x0 = x_d + 0.999 * root @ np.array([np.cos(phi), np.sin(phi)])
        omega = rng.uniform(10, 3000)

        def rhs(t, x, omega=omega):
            theta = np.clip(np.array([30.0 + 10.0 * np.sin(omega * t)]), box.lower, box.upper)
            K = box.interpolate(gains.K, theta)
            u = np.clip(15.0 / theta[0] - K @ (x - x_d), 0.0, 1.0)
            A, B = model.evaluate("A", theta[None])[0], model.evaluate("B", theta[None])[0]
            return A @ x + B @ u

        sol = solve_ivp(rhs, (0, 0.01), x0, method="LSODA", rtol=1e-10, atol=1e-12)
        assert sol.success
        levels = [float((x - x_d) @ P @ (x - x_d)) for x in sol.y.T]
        assert max(levels) <= 1.0 and levels[-1] < 0.5


def test_unbounded_equilibrium_input_is_not_covered(tmp_path):
    """E ∈ [0, 40] reaches E = 0, where u_d = 15/E has no bound: reported, not an error."""
    text = (DATA / "buck_tracking.yaml").read_text().replace("E: [20, 40]", "E: [0, 40]")
    path = tmp_path / "b.yaml"
    path.write_text(text)
    _, _, check = _run(path=path)
    assert any("not bounded on the box" in why for why in check.not_covered)
    assert len(check.regions) == 1  # regulation only


def test_synthesis_for_a_box_of_starts():
    """A box around x_d (its corners): the synthesised region contains all of it."""
    from lpvtool.synth.actuator import box_corners, synthesize_region

    prepared, _, check = _run(path=DATA / "buck_tracking.yaml")
    region = next(r for r in check.regions if r.equilibrium.scenarios)
    corners = box_corners(np.array([13.0, 3.0]), np.array([17.0, 7.0]))
    assert corners.shape == (4, 2)
    found = synthesize_region(
        prepared.model, corners, x_eq=region.equilibrium.x_eq, u_bar=region.u_bar
    )
    assert found.contains and len(found.levels) == 4
