"""Properties of the certified region under actuator limits (issue 21 part 2).

- one state: the region is |x| ≤ ū / |K| (to 1e-6), never more;
- two states, LPV gains: on the boundary of a certified E(Q), |K(θ) e| ≤ ū at every
  sampled θ and direction (E2 with the convexity argument), and the region's Q satisfies
  A_cl(θ) Q + Q A_cl(θ)ᵀ ≺ 0 at sampled θ (E1).
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from plants import PAIRWISE, VERTEX, conditions_plant

from lpvtool.analysis.actuator import actuator_check
from lpvtool.pipeline.run import design_for, prepare
from lpvtool.spec import parse_spec

ONE = """
name: one
parameters: {{a: [{lo}, {hi}]}}
states: [x]
inputs: [u]
input_bounds: {{u: [{u_lo}, {u_hi}]}}
model: {{A: [["a"]], B: [[{b}]]}}
design: {{method: gains, gains: [[[{k}]], [[{k}]]]}}
"""


def _check(text: str):
    spec = parse_spec(text, file="t.yaml")
    prepared = prepare(spec, "t.yaml")
    gains = design_for(prepared)
    result = actuator_check(prepared.model, gains, input_bounds=spec.input_bounds)
    return prepared, gains, result


@settings(max_examples=12, deadline=None)
@given(
    a=st.floats(-3, 2),
    width=st.floats(0.1, 2),
    b=st.sampled_from([-2.0, -0.5, 1.0, 3.0]),
    margin=st.floats(0.5, 5),
    u_lo=st.floats(0.1, 10),
    u_hi=st.floats(0.1, 10),
)
def test_one_state_region_is_u_bar_over_k(a, width, b, margin, u_lo, u_hi):
    k = (a + width + margin) / b  # a − b k ≤ −margin at both vertices
    text = ONE.format(lo=a, hi=a + width, b=b, k=k, u_lo=-u_lo, u_hi=u_hi)
    _, _, check = _check(text)
    (region,) = check.regions
    assert region.result.status == "certified", region.result.message
    exact = min(u_lo, u_hi) / abs(k)
    radius = region.size.semi_axes[0]
    assert abs(radius - exact) <= 1e-6 * exact and radius <= exact


@settings(max_examples=4, deadline=None)
@given(kind=st.sampled_from(["vertex", "pairwise"]), seed=st.integers(0, 2**16))
def test_two_state_region_keeps_u_within_its_limit(kind, seed):
    A, B, _ = VERTEX if kind == "vertex" else PAIRWISE
    rng = np.random.default_rng(seed)
    gains = [[[float(rng.uniform(1, 3)), float(rng.uniform(1, 3))]] for _ in range(4)]
    text = conditions_plant(A, B, str(gains)) + "input_bounds: {u: [-2, 3]}\n"
    prepared, vertex_gains, check = _check(text)
    (region,) = check.regions
    if region.result.status != "certified":
        return  # nothing claimed: nothing to test
    Q = region.result.Q
    model = prepared.model
    box = model.polytope
    w, V = np.linalg.eigh(Q)
    root = (V * np.sqrt(w)) @ V.T
    thetas = box.lower + rng.random((200, 2)) * (box.upper - box.lower)
    phis = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    E = root @ np.stack([np.cos(phis), np.sin(phis)])  # boundary of E(Q)
    for theta in thetas:
        K = box.interpolate(vertex_gains.K, theta)
        assert np.max(np.abs(K @ E)) <= 2.0 * (1 + 1e-9)  # ū = min(2, 3)
        Acl = model.evaluate("A", theta[None])[0] - model.evaluate("B", theta[None])[0] @ K
        assert np.max(np.linalg.eigvalsh(Acl @ Q + Q @ Acl.T)) < 0
