"""Regions under actuator limits on discrete-time plants: (E1d)–(E2) and (G1d), issue 21 part 2."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from lpvtool.analysis.actuator import actuator_check, tracking_equilibrium
from lpvtool.pipeline.run import design_for, prepare
from lpvtool.spec import parse_spec

ONE_STATE = """
name: one
time: {{domain: discrete, sample_time: 0.1}}
parameters: {{a: [{a_lo}, {a_hi}]}}
states: [x]
inputs: [u]
input_bounds: {{u: [{lo}, {hi}]}}
model: {{A: [["a"]], B: [[{b}]]}}
design: {{method: gains, gains: [[[{k}]], [[{k}]]]}}
"""

TWO_STATE = """
name: two
time: {domain: discrete, sample_time: 0.05}
parameters: {a: [0.8, 1.1], b: [0.5, 1]}
states: [x1, x2]
inputs: [u]
input_bounds: {u: [-2, 2]}
model: {A: [[1, 0.1], [0, "a"]], B: [[0], ["b"]]}
design: {method: lqr}
"""

ZOH = """
name: zoh
parameters: {a: [-1, 0.5]}
states: [x1, x2]
inputs: [u]
input_bounds: {u: [-2, 2]}
discretize: {sample_time: 0.1, method: zoh, degree: 1, cells: 4}
model: {A: [["a", 1], [0, -1]], B: [[0], [1]]}
design: {method: lqr}
simulations:
  r: {t_final: 1, x0: [0.5, 0.5], parameters: {a: "0"}, plant: true, scheduling: measured,
      controller: regulation}
  t: {t_final: 1, x0: [0.5, 0.5], parameters: {a: "0"}, plant: true, scheduling: measured,
      controller: tracking2, reference: {x_d: [0, 0]}}
"""


def _run(text: str):
    spec = parse_spec(text, file="t.yaml")
    prepared = prepare(spec, "t.yaml")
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
    [(0.2, 1.3, 0.5, 1.5, 3), (-0.5, 0.9, 1, 0.3, 0.2), (0, 1, -2, -0.4, 7.5)],
)
def test_one_state_discrete_region_is_u_max_over_k(a_lo, a_hi, b, k, u_max):
    """x[k+1] = a x + b u, |u| ≤ ū, u = −K x, |a − bK| < 1: the region is |x| ≤ ū / |K|."""
    assert max(abs(a_lo - b * k), abs(a_hi - b * k)) < 1
    text = ONE_STATE.format(a_lo=a_lo, a_hi=a_hi, b=b, k=k, lo=-u_max, hi=u_max)
    _, _, check = _run(text)
    assert "Stein" in check.theorem
    (region,) = check.regions
    assert region.result.status == "certified", region.result.message
    assert "(E1d)" in region.result.message
    assert region.result.invariance.verified and region.result.inputs.verified
    radius = region.size.semi_axes[0]
    assert radius == pytest.approx(u_max / abs(k), rel=1e-6)
    assert radius <= u_max / abs(k)  # never larger than the true linear region


def test_one_state_discrete_loop_outside_the_unit_disc_is_not_certified():
    """|a − bK| = 1.2 at a vertex: no invariant ellipsoid, so no region is certified."""
    text = ONE_STATE.format(a_lo=0.2, a_hi=1.7, b=1, k=0.5, lo=-1, hi=1)
    _, _, check = _run(text)
    assert check.regions[0].result.status != "certified"


def test_one_state_discrete_saturated_region_lies_inside_the_true_one():
    """x+ = a x + 0.5 sat(−1.5 x), |sat| ≤ 3, a ∈ [0.2, 1.3]: at a = 1.3 the saturated loop
    has the equilibrium x = 1.5 / 0.3 = 5, so no region of attraction reaches |x| = 5."""
    text = ONE_STATE.format(a_lo=0.2, a_hi=1.3, b=0.5, k=1.5, lo=-3, hi=3)
    _, _, check = _run(text)
    (region,) = check.regions
    sat = region.saturated
    assert sat is not None and sat.status == "certified", sat and sat.message
    assert "(G1d)" in sat.message
    r_sat = region.saturated_size.semi_axes[0]
    assert region.size.semi_axes[0] < r_sat < 5.0
    assert r_sat > 4.9  # the sector condition is nearly tight here


def test_two_state_discrete_region_keeps_the_limits_and_is_invariant():
    """On the boundary of E(Q): |K(θ) e| ≤ ū, and e+ = A_cl(θ) e stays in E(Q), at random θ."""
    prepared, gains, check = _run(TWO_STATE)
    (region,) = check.regions
    assert region.result.status == "certified", region.result.message
    Q = region.result.Q
    P = np.linalg.inv(Q)
    L = np.linalg.cholesky(Q)
    model = prepared.model
    rng = np.random.default_rng(7)
    box = model.polytope
    for _ in range(200):
        theta = box.lower + rng.random(2) * (box.upper - box.lower)
        v = rng.normal(size=2)
        e = L @ (v / np.linalg.norm(v))  # eᵀ Q⁻¹ e = 1
        alpha = np.ravel(box.alpha(theta))
        K = np.tensordot(alpha, np.asarray(gains.K), axes=1)  # (1, 2)
        assert abs(float((K @ e)[0])) <= 2 * (1 + 1e-9)
        A = model.evaluate("A", theta)
        B = model.evaluate("B", theta)
        nxt = (A - B @ K) @ e
        assert float(nxt @ P @ nxt) < 1


def test_discretised_model_region_accounts_for_the_remainder():
    """A zoh model with a remainder: (E1d) proven on enclosures widened by it; tracking not
    covered (the true plant's u_d is not the model's)."""
    prepared, _, check = _run(ZOH)
    assert prepared.model.remainder is not None
    (region,) = check.regions
    assert region.result.status == "certified", region.result.message
    assert any("remainder" in h for h in check.hypotheses)
    assert any("remainder" in r and r.startswith("t:") for r in check.not_covered)


def test_discrete_tracking_equilibrium_solves_x_d_equals_a_x_d_plus_b_u_d():
    """x_d = a x_d + b u_d, so u_d(a) = (1 − a) x_d / b, exactly."""
    text = ONE_STATE.format(a_lo=0.2, a_hi=0.5, b=2, k=0.3, lo=-1, hi=1)
    spec = parse_spec(text, file="t.yaml")
    prepared = prepare(spec, "t.yaml")
    found = tracking_equilibrium(prepared.model, np.array([1.0]))
    assert not isinstance(found, str), found
    u_d, how = found
    assert "x_d = A(θ) x_d" in how
    for a in (0.2, 0.35, 0.5):
        assert u_d.value_at([a]) == (1 - Fraction(a)) / 2


def test_discrete_gains_for_a_start_outside_the_region():
    """x0 = 4 with |u| ≤ 3 needs |K_i| ≤ 0.75, and |a − 0.5 K| < 1 at the vertex a = 1.3
    needs K_2 > 0.6: check finds gains in that window, by (S1d)."""
    text = ONE_STATE.format(a_lo=0.2, a_hi=1.3, b=0.5, k=1.5, lo=-3, hi=3) + (
        "simulations:\n"
        "  far: {t_final: 2, x0: [4], parameters: {a: '1.2'}, plant: true,\n"
        "        scheduling: measured, controller: regulation}\n"
    )
    _, _, check = _run(text)
    (region,) = check.regions
    assert not region.placements[0].inside
    syn = region.synthesis
    assert syn is not None and syn.status == "certified", syn and syn.message
    K = np.abs(np.asarray(syn.K)).ravel()
    assert np.all(K <= 0.75) and K[1] > 0.6
    assert max(syn.levels) <= 1
