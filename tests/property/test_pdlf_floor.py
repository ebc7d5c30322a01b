"""The floor of the rate-bounded (PDLF) tests and their stop against it (issue 19, item 4).

- the small rate-bounded plant: the floor of (LQ) and (L2) on the grid × rate vertices is
  below the certified β and γ, the refinement stops once within 1 + tolerance of it, and
  the report carries the floor and what it is (a necessary condition, not a proof);
- random plants with rate bounds: a floor is never above a proven value.
"""

import numpy as np
import pytest
from test_bernstein import _setup, random_plant_text

from lpvtool.analysis.grid import grid_data
from lpvtool.analysis.rate_tests import RateCheck, RateOptions, rate_box, rate_tests
from lpvtool.design import design_at_vertices
from lpvtool.lmi.families import BRL, LQ
from lpvtool.lmi.pdlf.floor import pdlf_floor
from lpvtool.plant.model import build_model
from lpvtool.report.build import rate_check_report
from lpvtool.spec import load_spec

SMALL = "tests/data/pdlf/small_rates.yaml"


def _small():
    spec = load_spec(SMALL)
    model = build_model(spec)
    K = design_at_vertices(model, spec.design).K
    rates = rate_box(model.parameter_names, [p.rate for p in spec.parameters])
    g = grid_data(model, K, 11)
    return model, K, rates, (g.theta, (g.A, g.Bw, g.C, g.Dw))


def test_the_floor_brackets_the_small_plant_and_stops_the_refinement():
    model, K, rates, grid = _small()
    tests = {t.name: t for t in rate_tests(model, K, RateOptions(rates), grid=grid)}
    loose = {t.name: t for t in rate_tests(model, K, RateOptions(rates, tolerance=0.0), grid=grid)}
    for name, what in (("lq_cost.rate_bounded", "cost_bound"), ("l2_gain.rate_bounded", "gamma")):
        t = tests[name]
        value = getattr(t.result, what)
        assert t.status == "certified" and t.floor is not None
        assert t.floor <= value * (1 + 1e-6), (name, t.floor, value)
        assert value <= t.floor * 1.02 or len(t.result.cells) > 1
        # without the stop it refines further, never to a larger value
        assert getattr(loose[name].result, what) <= value * (1 + 1e-9)
        assert len(loose[name].result.cells) >= len(t.result.cells)
    assert tests["closed_loop_qs.rate_bounded"].floor is None  # (S) bounds no value
    report = rate_check_report(RateCheck(rates, tuple(tests.values())))
    rows = {x["name"]: x for x in report["rate_bounded"]["tests"]}
    assert rows["l2_gain.rate_bounded"]["floor"] == tests["l2_gain.rate_bounded"].floor
    assert "not a proof" in rows["l2_gain.rate_bounded"]["floor_note"]
    assert "floor" not in rows["closed_loop_qs.rate_bounded"]


def _rated(seed):
    rng = np.random.default_rng(300 + seed)
    text = random_plant_text(300 + seed, 1, 2, 1)
    lo, hi = text.split("p0: [", 1)[1].split("]", 1)[0].split(", ")
    rate = float(rng.choice([0.1, 1.0, 10.0]))
    text = text.replace(f"p0: [{lo}, {hi}]", f"p0: {{range: [{lo}, {hi}], rate: {rate}}}")
    model, K = _setup(text)
    return model, K, rate_box(model.parameter_names, [(-rate, rate)])


@pytest.mark.parametrize("seed", range(6))
def test_a_pdlf_floor_is_never_above_a_proven_value(seed):
    model, K, rates = _rated(seed)
    g = grid_data(model, K, 9)
    grid = (g.theta, (g.A, g.Bw, g.C, g.Dw))
    options = RateOptions(rates, refine=2, tolerance=0.0)
    for t in rate_tests(model, K, options, grid=grid):
        family = t.result.family
        if family.bound is None or t.status != "certified":
            continue
        value = getattr(t.result, family.bound)
        assert t.floor is not None
        assert t.floor <= value * (1 + 1e-4), ("a floor above a proven value", t.floor, value)
    for family in (LQ, BRL):  # the floor of a P(θ) form is at most that of a constant P
        affine = pdlf_floor(model, grid[0], grid[1], family, rates, form="affine")
        common = pdlf_floor(model, grid[0], grid[1], family, rates, form="common")
        if affine is not None and common is not None:
            assert affine <= common * (1 + 1e-4)
