"""Refined synthesis (lpvtool.synth.refine): its certificate holds on intervals and on the grid.

The synthesis under refined Bernstein cells (one Q, the box's vertex gains restricted to
each cell) verifies its own LMIs on interval enclosures of the original data with exact
weights; this checks independently that eq. (23) with its Q and γ holds for the true
closed loop A(θ) − B(θ)K(θ), K(θ) = Σ α_i(θ) K_i, at every point of a fine grid, and that
``check`` certifies the gains (with its grid ✓) at no more than the synthesis's γ.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from lpvtool.analysis import CheckOptions, run_check
from lpvtool.design import GainResult, VertexGains, closed_loop_poles
from lpvtool.lmi.families import NUMPY, LoopData
from lpvtool.plant.model import LPVModel, build_model
from lpvtool.spec import parse_spec
from lpvtool.synth import SynthesisOptions, synthesize
from lpvtool.synth.lmis import bounded_real_block

#: B and B_w change sign across the box (the grouped pairs bind; refinement lowers γ);
#: "rational" has one common denominator 1 + r (today's all-pairs conditions, then (R3)).
PLANTS = {
    "q1": ("{p: [0, 1]}", '[["-0.1"]]', '[["1 - 2*p"]]'),
    "q2": ("{p: [0, 1], r: [0, 1]}", '[["-0.1 - 0.2*r"]]', '[["1 - 2*p"]]'),
    "rational": ("{p: [0, 1], r: [0, 1]}", '[["-0.1/(1 + r)"]]', '[["(1 - 2*p)/(1 + r)"]]'),
}


def plant(name: str) -> LPVModel:
    params, A, B = PLANTS[name]
    text = f"""
name: {name}
parameters: {params}
states: [x]
inputs: [u]
outputs: [z1, z2]
disturbances: [w]
model:
  A: {A}
  B: {B}
  C: [[1], [0]]
  D: [[0], [1]]
  Bw: {B}
  Dw: [[0], [0]]
design: {{method: lqr}}
"""
    return build_model(parse_spec(text, file=f"<{name}>"))


def grid_lambda_max(model: LPVModel, K: np.ndarray, Q: np.ndarray, gamma: float) -> float:
    """max over a 41^q grid of λ_max of eq. (23) for the true closed loop at θ."""
    box = model.polytope
    axes = [np.linspace(lo, hi, 41) for lo, hi in zip(box.lower, box.upper, strict=True)]
    thetas = np.array(list(itertools.product(*axes)))
    mats = {k: model.evaluate(k, thetas) for k in ("A", "B", "C", "D", "Bw", "Dw")}
    Kt = np.einsum("pi,imn->pmn", box.alpha(thetas), K)
    worst = -np.inf
    for k in range(len(thetas)):
        Acl = mats["A"][k] - mats["B"][k] @ Kt[k]
        Ccl = mats["C"][k] - mats["D"][k] @ Kt[k]
        d = LoopData(Acl, mats["Bw"][k], Ccl, mats["Dw"][k])
        F = bounded_real_block(NUMPY, Acl @ Q, Ccl @ Q, Q, d, w=gamma**2, z=1.0)
        worst = max(worst, float(np.linalg.eigvalsh(0.5 * (F + F.T))[-1]))
    return worst


@pytest.mark.parametrize("name", sorted(PLANTS))
def test_refined_synthesis_holds_on_intervals_on_the_grid_and_in_check(name: str) -> None:
    model = plant(name)
    options = SynthesisOptions(max_gain=3.0, refine_max_lmis={"q1": 12, "q2": 18}.get(name, 21))
    today = synthesize(model, SynthesisOptions(max_gain=3.0, refine=False))
    r = synthesize(model, options)
    assert r.problem.refinement is not None and r.gamma is not None and today.gamma is not None
    assert r.gamma < today.gamma
    assert r.verified, r.message  # interval enclosures, exact weights
    assert grid_lambda_max(model, r.K, r.Q, r.gamma) < 0
    A, B = model.at_vertices("A"), model.at_vertices("B")
    gains = VertexGains(
        "synthesis",
        tuple(
            GainResult(r.K[i], None, None, closed_loop_poles(A[i], B[i], r.K[i]))
            for i in range(len(r.K))
        ),
        model.polytope.labels,
    )
    result = run_check(model, gains, CheckOptions(grid=21))
    test = next(t for t in result.tests if t.name == "l2_gain")
    assert test.gamma_min is not None and test.gamma_min.status == "certified", test.message
    assert test.gamma_min.gamma is not None and test.gamma_min.gamma <= r.gamma * 1.02
