"""Synthesis under the refined Bernstein conditions (lpvtool.synth.refine, issue 19 item 5).

The weights of the coefficient LMIs on cells are exact; the refined synthesis is never
worse than today's grouped pairs (monotone), it is strictly better where the pairwise
conditions bind (B changing sign), and ``check`` certifies the refined gains.
"""

from __future__ import annotations

import functools
import itertools
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from test_synth import as_gains, random_spec

from lpvtool.analysis import CheckOptions, run_check
from lpvtool.lmi.relaxations.bernstein import coefficient_pairs
from lpvtool.lmi.relaxations.subdivide import whole_box
from lpvtool.plant.model import LPVModel, build_model
from lpvtool.spec import parse_spec
from lpvtool.synth import SynthesisOptions, SynthesisResult, synthesize
from lpvtool.synth.refine import cells_terms

#: B changes sign across the box (and so does B_w): at θ = 1/2 the plant is uncontrolled
#: but undisturbed.  Gains of opposite signs at the two vertices make b(θ)K(θ) = (1 − 2θ)² k
#: ≥ 0, whose degree-2 Bernstein middle coefficient is −k: the grouped pairs forbid large k.
SIGN_CHANGE = """\
name: sign_change
parameters: {p: [0, 1]}
states: [x]
inputs: [u]
outputs: [z1, z2]
disturbances: [w]
model:
  A: [[-0.1]]
  B: [["1 - 2*p"]]
  C: [[1], [0]]
  D: [[0], [1]]
  Bw: [["1 - 2*p"]]
  Dw: [[0], [0]]
design: {method: lqr}
"""


@functools.cache
def sign_change() -> LPVModel:
    return build_model(parse_spec(SIGN_CHANGE, file="<sign_change>"))


@functools.cache
def synthesised(refine: bool, kappa: float = 3.0) -> SynthesisResult:
    """At κ = 3; a budget of 12 LMIs keeps it short (7.08 → 2.55; 1.25 at 20 LMIs)."""
    options = SynthesisOptions(max_gain=kappa, refine=refine, refine_max_lmis=12)
    return synthesize(sign_change(), options)


def _alpha(i: int, lam: np.ndarray) -> float:
    bits = [(i >> k) & 1 for k in range(len(lam))]
    return float(np.prod([x if b else 1 - x for b, x in zip(bits, lam, strict=True)]))


@pytest.mark.parametrize("q", [1, 2])
def test_whole_box_weights_are_todays_grouped_pairs(q: int) -> None:
    lower, upper = np.zeros(q), np.ones(q)
    vertices = np.array([[(i >> k) & 1 for k in range(q)] for i in range(2**q)], dtype=float)
    groups = coefficient_pairs(vertices, lower, upper)
    (terms, weights), _ = cells_terms([whole_box(q)], 2**q)
    assert [set(t) for t in terms] == [set(g) for g in groups]
    for t, w in zip(terms, weights, strict=True):
        assert all(x == Fraction(1, len(t)) for x in w)


def test_cell_weights_reproduce_alpha_products_exactly() -> None:
    """Σ_c B_c(μ) w_c,ij = α_i α_j on the cell, and Σ_ij w_c,ij = 1 ≥ 0 (exact)."""
    from math import comb

    cell = whole_box(2).bisected(0)[1].elevated(1, 1)  # λ_1 ∈ [1/2, 1], degree (2, 3)
    (terms, weights), _ = cells_terms([cell], 4)
    for ws in weights:
        assert sum(ws) == 1 and all(w > 0 for w in ws)
    degree = [2 + e for e in cell.elevation]
    index = list(itertools.product(*[range(d + 1) for d in degree]))
    rng = np.random.default_rng(0)
    for mu in rng.random((5, 2)):
        lam = np.array([lo + (hi - lo) * m for (lo, hi), m in zip(cell.bounds, mu, strict=True)])
        lam = lam.astype(float)
        basis = [
            np.prod(
                [
                    comb(d, c) * m**c * (1 - m) ** (d - c)
                    for d, c, m in zip(degree, cs, mu, strict=True)
                ]
            )
            for cs in index
        ]
        for i, j in itertools.product(range(4), repeat=2):
            got = sum(
                b * float(w)
                for b, t, ws in zip(basis, terms, weights, strict=True)
                for pair, w in zip(t, ws, strict=True)
                if pair == (i, j)
            )
            assert got == pytest.approx(_alpha(i, lam) * _alpha(j, lam), abs=1e-12)


def test_refinement_lowers_gamma_where_the_pairs_bind() -> None:
    today, refined = synthesised(False), synthesised(True)
    assert today.gamma is not None and refined.gamma is not None
    assert refined.verified, refined.message
    assert refined.gamma <= 0.5 * today.gamma
    ref = refined.problem.refinement
    assert ref is not None and len(ref["path"]) >= 2  # type: ignore[arg-type]
    gammas = [s["value"] for s in ref["path"]]  # type: ignore[index, union-attr]
    assert all(b <= a for a, b in itertools.pairwise(gammas))  # monotone along the path
    assert refined.problem.n_lmis > today.problem.n_lmis
    assert "refined" in ref["text"]  # type: ignore[operator]


@pytest.mark.parametrize(("seed", "q"), [(2, 1), (7, 1), (1, 2), (4, 2)])
def test_refined_synthesis_is_never_worse_on_random_plants(seed: int, q: int) -> None:
    model = random_spec(seed, varying_b=True, q=q)
    today = synthesize(model, SynthesisOptions(max_gain=5.0, refine=False))
    refined = synthesize(model, SynthesisOptions(max_gain=5.0, refine_max_lmis=24))
    assert today.gamma is not None and refined.gamma is not None
    assert refined.verified or not today.verified, refined.message
    assert refined.gamma <= today.gamma * (1 + 1e-6)


def test_check_certifies_the_refined_gains_at_their_synthesis_gamma() -> None:
    model = sign_change()
    refined = synthesised(True)
    assert refined.gamma is not None
    result = run_check(model, as_gains(model, refined.K), CheckOptions(grid=21))
    test = next(t for t in result.tests if t.name == "l2_gain")
    assert test.gamma_min is not None and test.gamma_min.status == "certified", test.message
    assert test.gamma_min.gamma is not None
    assert test.gamma_min.gamma <= refined.gamma * (1 + 2e-2)


def test_buck_kappa_row_and_buck_synth_improve_or_stay() -> None:
    """The κ table (κ = 3) and buck_synth's gains at γ = 0.01: refined ≤ today's."""
    from test_synth import prepared

    model = prepared("buck_inv_r").model
    today = synthesize(model, SynthesisOptions(max_gain=3.0, refine=False))
    refined = synthesize(model, SynthesisOptions(max_gain=3.0))
    assert refined.gamma is not None and today.gamma is not None
    assert refined.gamma <= today.gamma * (1 + 1e-9)
    assert refined.problem.refinement is not None  # tried, and reported (kept or refined)
    synth = prepared("buck_synth").model
    gains = [
        max(synthesize(synth, SynthesisOptions(gamma=0.01, refine=r)).gain_norms)
        for r in (False, True)
    ]
    assert gains[1] <= gains[0] * (1 + 1e-9)


@functools.cache
def at_gamma(gamma: float) -> SynthesisResult | str:
    """The synthesis at a requested γ under κ = 3 (issue 19 item 6), or its message."""
    from lpvtool.errors import SynthesisInfeasible

    try:
        return synthesize(sign_change(), SynthesisOptions(max_gain=3.0, gamma=gamma))
    except SynthesisInfeasible as exc:
        assert not exc.proven  # the budget's end is never a proof
        return str(exc)


def test_a_requested_gamma_beyond_todays_conditions_is_reached_by_refinement() -> None:
    """Today's conditions reach γ = 7.08 at κ = 3; the refinement towards γ = 2 stops there."""
    got = at_gamma(2.0)
    assert isinstance(got, SynthesisResult), got
    assert got.verified, got.message
    assert got.gamma is not None and got.gamma <= 2.0
    assert max(np.linalg.norm(k, 2) for k in got.K) <= 3.0
    ref = got.problem.refinement
    assert ref is not None and "reached" in ref["stopped"]  # type: ignore[operator]
    assert ref["path"][-1]["value"] > 1.3  # type: ignore[index]  # stopped early, not at 1.25
    model = sign_change()
    result = run_check(model, as_gains(model, got.K), CheckOptions(grid=21))
    test = next(t for t in result.tests if t.name == "l2_gain")
    assert test.gamma_min is not None and test.gamma_min.status == "certified", test.message
    assert test.gamma_min.gamma is not None and test.gamma_min.gamma <= 2.0 * (1 + 2e-2)


def test_a_requested_gamma_below_the_refined_reach_is_inconclusive() -> None:
    got = at_gamma(0.5)
    assert isinstance(got, str), got
    assert "the refined synthesis LMIs reached γ = 1.25" in got, got
    assert "> 0.5 within the budget" in got and "LMIs" in got
    assert "impossible" not in got and "proven" not in got


def test_a_requested_gamma_below_the_refined_reach_exits_3(tmp_path: Path) -> None:
    from cli_helpers import flat, run

    spec = tmp_path / "s.yaml"
    spec.write_text(
        SIGN_CHANGE.replace(
            "design: {method: lqr}", "design: {method: synthesis, gamma: 0.5, max_gain: 3}"
        )
    )
    result = run("design", spec)
    assert result.exit_code == 3, result.output
    text = flat(result.output)
    assert "reached γ = 1.25" in text and "Traceback" not in text


def test_without_a_gain_bound_a_requested_gamma_is_reached_by_refinement_too() -> None:
    """No max_gain: today's LMIs stop at γ = 7.08 (no κ of the ladder reaches 1.5)."""
    got = synthesize(sign_change(), SynthesisOptions(gamma=1.5))
    assert got.verified, got.message
    assert got.gamma is not None and got.gamma <= 1.5
    ref = got.problem.refinement
    assert ref is not None and "reached" in ref["stopped"]  # type: ignore[operator]
