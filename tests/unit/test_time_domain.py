"""The time domain on the model: validation, propagation, and a clear refusal everywhere.

A discrete-time model (the same matrices with a sample time) handed to any part that
assumes continuous time must raise UnsupportedDomain naming that part and the sample
time, before any work is done, and the CLI's classification must call it bad input
(exit 2). The parts with a discrete form (the frozen H∞ norm, the frozen-θ analysis and
refutations, the vertex design, check's frozen path) are tested in
tests/unit/test_discrete_front.py; here only that they no longer refuse.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from lpvtool.analysis.frozen_peak import frozen_peak
from lpvtool.analysis.grid import (
    check_on_grid,
    frozen_analysis,
    frozen_hinf,
    frozen_hinf_lower_bound,
    grid_data,
    refute_frozen_stability,
)
from lpvtool.analysis.rate_tests import (
    RateOptions,
    rate_box,
    rate_sweep,
    rate_tests,
    run_rate_check,
)
from lpvtool.design import design_at_vertices, design_gains, lqr_gain, place_gain
from lpvtool.design.augment import augmented_model, augmented_model_vertices
from lpvtool.errors import ModelError, UnsupportedDomain, classify
from lpvtool.numerics.hinf import hinf_max_over, hinf_norm, hinf_norm_batch, sigma_max
from lpvtool.plant.cover import auto_cover
from lpvtool.plant.model import LPVModel, build_model
from lpvtool.plant.time import CONTINUOUS, TimeDomain, discrete, require_domain
from lpvtool.simulate.run import simulate
from lpvtool.spec import load_spec, parse_spec
from lpvtool.spec.types import DesignSpec, Spec
from lpvtool.synth import SynthesisOptions, synthesize

SPECS = Path(__file__).resolve().parents[2] / "specs"
TS = 1e-3
SAYS_TS = "Ts = 0.001 s"

# mass_spring with a short simulation: one parameter, two states, place design
_SIM = """
simulations:
  short:
    t_final: 0.01
    x0: [1, 0]
    parameters: {theta: 2}
"""


@pytest.fixture(scope="module")
def spec() -> Spec:
    return parse_spec((SPECS / "mass_spring.yaml").read_text() + _SIM, file="mass_spring.yaml")


@pytest.fixture(scope="module")
def model(spec: Spec) -> LPVModel:
    return build_model(spec)


@pytest.fixture(scope="module")
def sampled(spec: Spec) -> LPVModel:
    return build_model(spec, domain=discrete(TS))


@pytest.fixture(scope="module")
def K(model: LPVModel) -> np.ndarray:
    return design_at_vertices(model, DesignSpec("place", poles=(-1.0, -1.0))).K


def refused(call: Callable[[], object], part: str) -> UnsupportedDomain:
    with pytest.raises(UnsupportedDomain) as caught:
        call()
    message = str(caught.value)
    assert part in message
    assert SAYS_TS in message
    assert "continuous" in message
    return caught.value


# ---------------------------------------------------------------------------
# TimeDomain


@pytest.mark.parametrize("Ts", [0.0, -1e-3, math.nan, math.inf, -math.inf])
def test_a_discrete_domain_needs_a_finite_positive_sample_time(Ts: float) -> None:
    with pytest.raises(ModelError, match="sample time Ts > 0"):
        discrete(Ts)


def test_a_discrete_domain_needs_a_sample_time_at_all() -> None:
    with pytest.raises(ModelError, match="sample time Ts > 0"):
        TimeDomain("discrete")


def test_a_continuous_domain_has_no_sample_time() -> None:
    with pytest.raises(ModelError, match="no sample time"):
        TimeDomain("continuous", 1e-3)


def test_an_unknown_kind_is_refused() -> None:
    with pytest.raises(ModelError, match="unknown time domain"):
        TimeDomain("hybrid")  # type: ignore[arg-type]


def test_the_domains_describe_themselves() -> None:
    assert TimeDomain() == CONTINUOUS and CONTINUOUS.is_continuous
    assert CONTINUOUS.describe() == "continuous"
    d = discrete(TS)
    assert not d.is_continuous and d.sample_time == TS
    assert d.describe() == f"discrete ({SAYS_TS})"


def test_require_domain_names_the_part_and_the_domain() -> None:
    require_domain(CONTINUOUS, supported=("continuous",), what="x")  # no error
    refused(lambda: require_domain(discrete(TS), supported=("continuous",), what="the X"), "the X")


# ---------------------------------------------------------------------------
# the model carries it


@pytest.mark.parametrize("name", ["mass_spring", "buck", "vertex_trap"])
def test_a_shipped_spec_builds_a_continuous_model(name: str) -> None:
    assert build_model(load_spec(SPECS / f"{name}.yaml")).domain == CONTINUOUS


def test_the_builder_and_replace_give_a_discrete_model(model: LPVModel, sampled: LPVModel) -> None:
    assert sampled.domain == discrete(TS)
    assert dataclasses.replace(model, domain=discrete(TS)).domain == discrete(TS)
    assert dataclasses.replace(model) == model
    assert sampled != model  # the domain is part of what the model is
    assert np.array_equal(sampled.at_vertices("A"), model.at_vertices("A"))


def test_a_model_refuses_a_domain_that_is_not_one(model: LPVModel) -> None:
    with pytest.raises(ModelError, match="expected a TimeDomain"):
        dataclasses.replace(model, domain="discrete")


def test_derived_models_keep_the_domain() -> None:
    buck = load_spec(SPECS / "buck_inv_r.yaml")
    covered, _ = auto_cover(build_model(buck, domain=discrete(TS)))
    assert covered.domain == discrete(TS)
    assert augmented_model(build_model(buck), 0.1).domain == CONTINUOUS
    designed = design_at_vertices(build_model(buck), DesignSpec("lqr", Q=np.eye(2), R=np.eye(1)))
    assert designed.domain == CONTINUOUS


# ---------------------------------------------------------------------------
# every continuous-time part refuses a discrete model


def test_the_frozen_hinf_norm_takes_a_sample_time() -> None:
    A, B, C, D = -np.eye(1), np.eye(1), np.eye(1), np.zeros((1, 1))
    assert hinf_norm(A, B, C, D).norm == pytest.approx(1.0)
    # x[k+1] = −x[k] + w is not Schur (λ = −1): unbounded, not refused
    assert not hinf_norm(A, B, C, D, sample_time=TS).stable
    half = 0.5 * np.eye(1)  # 1/(z − 1/2): the peak 2 at z = 1
    assert hinf_norm(half, B, C, D, sample_time=TS).norm == pytest.approx(2.0)
    assert hinf_norm_batch(half[None], B, C, D, sample_time=TS)[0].norm == pytest.approx(2.0)
    assert hinf_max_over(half[None], B, C, D, sample_time=TS)[1].norm == pytest.approx(2.0)
    assert sigma_max(half, B, C, D, [0.0], sample_time=TS)[0] == pytest.approx(2.0)
    with pytest.raises(ModelError, match="sample time Ts > 0"):
        hinf_norm(A, B, C, D, sample_time=-1.0)


def test_the_frozen_analysis_takes_a_discrete_model(sampled: LPVModel, K: np.ndarray) -> None:
    g = grid_data(sampled, K, 3)
    assert g.domain == discrete(TS)
    assert frozen_analysis(sampled, g).spectral_radius is not None
    frozen_hinf(sampled, g)
    frozen_peak(sampled, K, per_axis=3)
    Q = np.eye(2)
    refused(lambda: check_on_grid(sampled, g, "lyapunov", Q), "the closed_loop_qs test")
    theta = np.array([2.0])
    box = sampled.polytope
    assert refute_frozen_stability(sampled, theta, K, controller=box).spectral_radius is not None
    assert frozen_hinf_lower_bound(sampled, theta, 1.0, K, controller=box) >= 0.0


def test_vertex_design_takes_a_discrete_plant(model: LPVModel, sampled: LPVModel) -> None:
    A, B = model.at_vertices("A")[0], model.at_vertices("B")[0]
    d = discrete(TS)
    lqr_gain(A, B, np.eye(2), np.eye(1), label="v", domain=d)
    place_gain(A, B, (0.5, 0.5), label="v", domain=d)
    for design in (
        DesignSpec("lqr", Q=np.eye(2), R=np.eye(1)),
        DesignSpec("place", poles=(0.5, 0.5)),
        DesignSpec("gains", gains=(((1.0, 1.0),), ((1.0, 1.0),))),
    ):
        assert design_at_vertices(sampled, design).domain == d
    Av, Bv = model.at_vertices("A"), model.at_vertices("B")
    labels = model.polytope.labels
    lqr = DesignSpec("lqr", Q=np.eye(2), R=np.eye(1))
    assert design_gains(Av, Bv, lqr, vertex_labels=labels, domain=d).domain == d


def test_the_integral_action_model_keeps_a_discrete_domain(sampled: LPVModel) -> None:
    """Eq. (35) has a discrete form now (tests/unit/test_augment_discrete.py checks it)."""
    assert augmented_model(sampled, 0.1).domain == discrete(TS)
    assert augmented_model_vertices(sampled, 0.1).gains.domain == discrete(TS)


def test_synthesis_takes_a_discrete_plant(sampled: LPVModel) -> None:
    # the discrete synthesis (lpvtool.synth.discrete, tests/unit/test_dt_synth.py)
    from lpvtool.errors import SynthesisInfeasible

    try:
        assert "discrete" in synthesize(sampled, SynthesisOptions(objective="feasible")).message
    except SynthesisInfeasible as exc:
        assert "discrete synthesis" in str(exc)


def test_simulation_runs_a_discrete_plant_as_its_difference_equation(
    spec: Spec, model: LPVModel, sampled: LPVModel
) -> None:
    gains = design_at_vertices(model, spec.design)
    (scenario,) = spec.simulations
    result = simulate(sampled, gains, scenario, design=spec.design)
    assert result.domain == sampled.domain and result.hold == TS
    (run,) = result.runs
    assert run.stats.method == "difference equation"
    assert run.t.size == 11  # t_final 0.01 s at Ts = 1 ms: k = 0..10


def test_the_rate_bounded_tests_refuse_a_discrete_plant(sampled: LPVModel, K: np.ndarray) -> None:
    options = RateOptions(rate_box(sampled.parameter_names, [(-1.0, 1.0)]), sweep=(1.0,))
    part = "the rate-bounded tests (rates per second"
    refused(lambda: rate_tests(sampled, K, options), part)
    refused(lambda: rate_sweep(sampled, K, options), part)
    refused(lambda: run_rate_check(sampled, K, options, scheduled_on=("xi",)), part)
    # run_rate_check runs the discrete (D-PDLF) test instead (tests/unit/test_dt_pdlf.py)
    row = run_rate_check(sampled, K, options).tests[0]
    assert "D-PDLF" in row.result.theorem and row.result.rates.per_step


def test_a_continuous_family_refuses_a_discrete_plant(sampled: LPVModel) -> None:
    """``check`` runs the discrete families on it (tests/unit/test_dt_families.py); a
    continuous-time family handed one refuses it as bad input."""
    from lpvtool.lmi.families import BRL

    error = refused(lambda: BRL.admit(sampled), "the l2_gain test")
    verdict = classify(error)
    assert verdict.kind == "bad_input"
    assert SAYS_TS in verdict.message
