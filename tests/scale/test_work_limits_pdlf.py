"""The rate-bounded (PDLF) tests count against --max-lmis: estimated first, refused above it."""

from __future__ import annotations

import pytest

from lpvtool.design import design_at_vertices
from lpvtool.errors import UsageError
from lpvtool.lmi.pdlf.solve import RateBox, solve_pdlf
from lpvtool.pipeline.budget import WorkLimits, pdlf_lmi_bound
from lpvtool.pipeline.run import check_options, check_spec, prepare
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec

BUCK_RATES = "tests/data/pdlf/buck_rates.yaml"


@pytest.fixture(scope="module")
def buck():
    spec = load_spec("specs/buck.yaml")
    model = build_model(spec)
    return model, design_at_vertices(model, spec.design).K


@pytest.mark.parametrize("family", ["lyapunov", "brl"])
@pytest.mark.parametrize("form", ["affine", "common"])
def test_the_bound_covers_the_lmis_of_the_first_sdp(buck, family, form):
    model, K = buck
    rates = RateBox(model.parameter_names, ((-1.0, 1.0), (-2.0, 2.0)))
    res = solve_pdlf(model, K, rates, family=family, form=form)
    depends = () if form == "common" else rates.bounded
    bound = pdlf_lmi_bound(model, depends=depends, elevate=0, cells=1)
    assert 0 < res.n_lmis <= bound


def test_the_refinement_stops_below_max_lmis(buck):
    model, K = buck
    rates = RateBox.frozen(model.parameter_names)
    first = solve_pdlf(model, K, rates, family="brl", form="affine")
    capped = solve_pdlf(
        model, K, rates, family="brl", form="affine", refine=3, max_lmis=2 * first.n_lmis
    )
    assert capped.status == "certified"
    assert capped.n_lmis <= 2 * first.n_lmis and len(capped.cells) <= 2


def test_check_refuses_rate_bounded_tests_above_max_lmis_before_any_work():
    prepared = prepare(load_spec(BUCK_RATES), BUCK_RATES)
    with pytest.raises(UsageError) as info:
        check_spec(prepared, check_options(prepared, grid=0), limits=WorkLimits(max_lmis=32))
    message = str(info.value)
    assert info.value.option == "max_lmis"
    assert "rate-bounded" in message and "above the limit of 32" in message
    assert "raise the limit on LMIs to 64" in message
