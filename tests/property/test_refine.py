"""Adaptive refinement of γ_min and the common-Q floor (lpvtool.analysis.refine, issue 19).

- buck, the default check: proven γ_min ≤ 23.06 (1.05 × the common-Q value 21.964), and the
  refined certificate verifies on the interval enclosures of all its coefficient LMIs and on
  the true plant's grid; the floor is below it;
- random plants (seeded): along the path the proven γ never increases, every step's
  certificate verifies on its enclosures, and the floor is never above a proven γ;
- a requested γ is a target: refinement stops once it is certified;
- the bracket on the verdict line fits 80 columns.
Budgets here are LMI budgets (max_lmis), never CPU time, so the tests are reproducible.
"""

import numpy as np
import pytest
from test_bernstein import ALL, _check, _setup, random_plant_text

from lpvtool.analysis.grid import grid_data
from lpvtool.analysis.refine import (
    RefineBudget,
    _assemble,
    _solve,
    common_q_floor,
    refine_gamma_min,
)
from lpvtool.lmi import SolverOptions, verify_certificate
from lpvtool.lmi.families import bounded_real
from lpvtool.lmi.relaxations.bernstein import closed_loop_forms
from lpvtool.lmi.relaxations.subdivide import whole_box
from lpvtool.render.tables import verdict_line

OPTS = SolverOptions()
BUDGET = RefineBudget(max_lmis=100, cpu_seconds=1e9)  # reproducible: only LMIs stop it


def test_buck_default_is_refined_to_the_target():
    res, t = _check("specs/buck.yaml", refine=BUDGET)
    l2 = t["l2_gain"]
    ref = l2.refinement
    assert ref is not None and l2.gamma_min.status == "certified"
    assert l2.gamma_min.gamma <= 23.06
    assert ref.floor == pytest.approx(21.964, rel=1e-3)
    assert ref.floor <= l2.gamma_min.gamma * (1 + 1e-6)
    assert ref.stopped == "tolerance" and l2.n_lmis <= 100
    assert l2.grid_gamma_min is not None and l2.grid_gamma_min.passed
    again = verify_certificate(
        bounded_real, l2.gamma_min.Q, ref.terms, ref.enclosure, g=l2.gamma_min.gamma**2
    )
    assert again.verified, again.message
    gammas = [s.gamma for s in ref.path]
    assert gammas[0] == pytest.approx(212.0, rel=2e-3)
    assert all(b <= a for a, b in zip(gammas, gammas[1:], strict=False))
    d = ref.as_dict()
    assert d["path"][0]["action"] == "start" and d["path"][-1]["lmis"] == ref.n_lmis
    assert "not a proof" in d["floor_note"]


def test_a_requested_gamma_is_a_target():
    res, t = _check("specs/buck.yaml", gamma=40.0, refine=BUDGET)
    l2 = t["l2_gain"]
    assert l2.status == "certified" and l2.refinement.stopped == "target"
    assert l2.refinement.path[-1].gamma <= 40.0 < l2.refinement.path[-2].gamma


@pytest.mark.parametrize("seed", range(14))
def test_path_is_monotone_verified_and_above_the_floor_on_random_plants(seed):
    rng = np.random.default_rng(seed)
    q = int(rng.integers(1, 3))
    model, K = _setup(random_plant_text(seed, q, 2, 1, rational=bool(seed % 2)))
    forms = closed_loop_forms(model, K, matrices=ALL)
    start = _solve(_assemble(forms, [whole_box(q)]), OPTS)
    if start.status != "certified":
        pytest.skip("no γ certified by today's conditions for this plant")
    floor = common_q_floor(grid_data(model, K, 7), OPTS)
    ref = refine_gamma_min(
        model,
        K,
        ALL,
        (0,) * q,
        start,
        options=OPTS,
        floor=floor,
        max_lmis=60,
        cpu_seconds=1e9,
    )
    gammas = [s.gamma for s in ref.path]
    assert all(b <= a for a, b in zip(gammas, gammas[1:], strict=False)), gammas
    assert ref.result.status == "certified"
    check = verify_certificate(
        bounded_real, ref.result.Q, ref.terms, ref.enclosure, g=ref.result.gamma**2
    )
    assert check.verified, check.message
    if floor is not None:  # a necessary condition: never above a proven γ (solver tolerance)
        assert floor <= min(gammas) * (1 + 1e-4), (floor, gammas)


def test_the_bracket_fits_80_columns():
    def report(asked):
        return {
            "verdict": "refuted" if asked else "certified",
            "summary": "s",
            "tests": [
                {
                    "name": "l2_gain",
                    "status": "refuted" if asked else "certified",
                    "gamma": asked if asked else 22.4,
                    "gamma_min": 22.4,
                    "refinement": {"common_q_floor": 21.9642},
                }
            ],
            "frozen": {"hinf": {"lower_bound": 10.031, "max_norm": 10.04}},
        }

    full = str(verdict_line(report(None)))
    assert full == "verdict: certified · γ_min 22.4 · common-Q floor 21.96 · frozen ≥ 10.03"
    assert len(full) <= 80 and "floor 21.96" in full
    short = str(verdict_line(report(0.01)))
    assert len(short) <= 80 and "floor 21.96" in short and "γ 0.01 impossible" in short
