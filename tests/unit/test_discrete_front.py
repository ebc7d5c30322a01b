"""Discrete-time plants (issue 20): the time key, per-step rates, dlqr, the unit-circle H∞ norm,
the spectral-radius refutation and check's frozen path on a discrete plant.

python-control is the test-only peer of dlqr (as it is of lqr in test_design.py).
"""

from __future__ import annotations

import math
from pathlib import Path

import control
import numpy as np
import pytest
import scipy.linalg

from lpvtool.analysis import CheckOptions, run_check
from lpvtool.analysis.grid import frozen_analysis, frozen_hinf_lower_bound, grid_data
from lpvtool.design import design_at_vertices, lqr_gain, place_gain
from lpvtool.errors import DesignError, SpecError
from lpvtool.numerics.hinf import hinf_max_over, hinf_norm, sigma_max
from lpvtool.numerics.interval64 import Interval, prove_not_schur
from lpvtool.plant.model import build_model
from lpvtool.plant.time import CONTINUOUS, discrete
from lpvtool.spec import load_spec, parse_spec
from lpvtool.spec.types import DesignSpec

SPECS = Path(__file__).resolve().parents[2] / "specs"

SPEC = """\
name: dt
parameters:
  a: {range: [0, 1], rate_per_step: 0.1}
time: {domain: discrete, sample_time: 0.01}
states: [x1, x2]
inputs: [u]
model:
  A: [[1, 0.01], ["-0.01*a", 0.99]]
  B: [[0], [0.01]]
design: {method: lqr}
"""


def _error(text: str) -> SpecError:
    with pytest.raises(SpecError) as caught:
        parse_spec(text, file="dt.yaml")
    return caught.value


# ---------------------------------------------------------------------------
# the spec


def test_the_time_key_gives_a_discrete_model_with_per_step_rates() -> None:
    spec = parse_spec(SPEC, file="dt.yaml")
    assert spec.sample_time == 0.01
    assert spec.parameters[0].rate == (-0.1, 0.1)  # per step
    assert build_model(spec).domain == discrete(0.01)
    plain = parse_spec(
        SPEC.replace("domain: discrete, sample_time: 0.01", "domain: continuous").replace(
            "rate_per_step", "rate"
        ),
        file="c.yaml",
    )
    assert plain.sample_time is None and build_model(plain).domain == CONTINUOUS


@pytest.mark.parametrize(
    ("written", "says"),
    [
        ("0", "Ts > 0"),
        ("-1e-3", "Ts > 0"),
        (".inf", "finite number"),
        (".nan", "finite number"),
        ("true", "boolean"),
        ("fast", "unknown name"),
        ("[0.1]", "expected a number"),
    ],
)
def test_a_bad_sample_time_is_a_located_error(written: str, says: str) -> None:
    err = _error(SPEC.replace("sample_time: 0.01", f"sample_time: {written}"))
    assert err.path == "time.sample_time" and (err.line, err.column) == (4, 39)
    assert says in err.message


def test_an_unknown_domain_is_a_located_error() -> None:
    err = _error(SPEC.replace("domain: discrete", "domain: sampled"))
    assert err.path == "time.domain" and err.line == 4
    assert "unknown time domain 'sampled'" in err.message


def test_a_sample_time_on_a_continuous_plant_is_refused() -> None:
    err = _error(SPEC.replace("domain: discrete", "domain: continuous"))
    assert err.path == "time.sample_time" and "no sample time" in err.message


def test_a_discrete_plant_needs_its_sample_time() -> None:
    err = _error(SPEC.replace(", sample_time: 0.01", ""))
    assert err.path == "time.sample_time" and "needs its sample time" in err.message


@pytest.mark.parametrize(
    ("rate", "converted"),
    [("10", "rate_per_step: 0.1"), ("[-10, 20]", "rate_per_step: [-0.1, 0.2]")],
)
def test_a_rate_per_second_on_a_discrete_plant_is_refused_with_its_per_step_bound(
    rate: str, converted: str
) -> None:
    err = _error(SPEC.replace("rate_per_step: 0.1", f"rate: {rate}"))
    assert err.path == "parameters.a.rate" and (err.line, err.column) == (3, 28)
    assert "per second on a discrete-time plant" in err.message
    assert "r·Ts per step" in err.message and converted in err.message


def test_a_per_step_rate_on_a_continuous_plant_is_refused() -> None:
    err = _error(SPEC.replace("domain: discrete, sample_time: 0.01", "domain: continuous"))
    assert err.path == "parameters.a.rate_per_step" and "per second" in err.message


def test_a_negative_per_step_rate_says_per_step() -> None:
    err = _error(SPEC.replace("rate_per_step: 0.1", "rate_per_step: -1"))
    assert "|a[k+1] − a[k]| ≤ r" in err.message


@pytest.mark.parametrize("pole", ["1.0", "-1.5", "[0.8, 0.7]"])
def test_a_discrete_pole_outside_the_unit_disc_is_a_located_error(pole: str) -> None:
    mate = "[0.8, -0.7]" if pole.startswith("[") else "0.5"
    text = SPEC.replace(
        "design: {method: lqr}", f"design: {{method: place, poles: [{pole}, {mate}]}}"
    )
    err = _error(text)
    assert err.path == "design.poles[0]" and "inside the unit disc" in err.message


# ---------------------------------------------------------------------------
# dlqr


def _plant() -> tuple[np.ndarray, np.ndarray]:
    return np.array([[0.0, 1.0], [-2.0, -0.5]]), np.array([[0.0], [1.0]])


def test_dlqr_agrees_with_python_control() -> None:
    A, B = _plant()
    Ad = scipy.linalg.expm(A * 0.1)
    Bd = np.linalg.solve(A, (Ad - np.eye(2)) @ B)
    Q, R = np.diag([2.0, 1.0]), np.array([[0.5]])
    got = lqr_gain(Ad, Bd, Q, R, label="v", domain=discrete(0.1))
    K, S, E = control.dlqr(Ad, Bd, Q, R)
    np.testing.assert_allclose(got.K, K, rtol=1e-9)
    np.testing.assert_allclose(got.P, S, rtol=1e-9)
    assert max(abs(p) for p in got.poles_achieved) < 1


@pytest.mark.parametrize("Ts", [1e-2, 1e-3, 1e-4])
def test_dlqr_tends_to_the_continuous_gain_as_ts_goes_to_zero(Ts: float) -> None:
    A, B = _plant()
    Q, R = np.eye(2), np.eye(1)
    Kc = lqr_gain(A, B, Q, R, label="c")
    # A_d = I + A Ts, B_d = B Ts with the spec's unscaled Q, R: the same K as Q·Ts, R·Ts
    Kd = lqr_gain(np.eye(2) + A * Ts, B * Ts, Q, R, label="d", domain=discrete(Ts))
    scaled = lqr_gain(np.eye(2) + A * Ts, B * Ts, Q * Ts, R * Ts, label="s", domain=discrete(Ts))
    np.testing.assert_allclose(Kd.K, scaled.K, rtol=1e-7)
    error = np.linalg.norm(Kd.K - Kc.K) / np.linalg.norm(Kc.K)
    assert error < 5 * Ts  # first order in Ts
    assert Kc.P is not None and Kd.P is not None
    np.testing.assert_allclose(Kd.P * Ts, Kc.P, rtol=5 * Ts)


def test_dlqr_refuses_an_unstabilisable_pair() -> None:
    A = np.diag([1.5, 0.5])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(DesignError, match="not stabilisable"):
        lqr_gain(A, B, np.eye(2), np.eye(1), label="v", domain=discrete(1.0))


def test_dlqr_with_b_zero_and_a_schur_vertex_gives_zero() -> None:
    g = lqr_gain(
        0.5 * np.eye(2), np.zeros((2, 1)), np.eye(2), np.eye(1), label="v", domain=discrete(1.0)
    )
    assert not g.K.any() and g.note is not None and "Schur" in g.note


def test_discrete_place_and_given_gains() -> None:
    A, B = _plant()
    g = place_gain(np.eye(2) + 0.1 * A, 0.1 * B, (0.5, 0.6), label="v", domain=discrete(0.1))
    np.testing.assert_allclose(sorted(p.real for p in g.poles_achieved), [0.5, 0.6], rtol=1e-8)
    model = build_model(load_spec(SPECS / "discrete_trap.yaml"))
    given = design_at_vertices(model, DesignSpec("gains", gains=((((1.5,),)), (((-1.5,),)))))
    assert all(abs(p) < 1e-12 for g in given.gains for p in g.poles_achieved)
    bad = design_at_vertices(model, DesignSpec("gains", gains=((((0.0,),)), (((0.0,),)))))
    assert all(g.note and "not Schur stable" in g.note for g in bad.gains)


# ---------------------------------------------------------------------------
# the H∞ norm on the unit circle


@pytest.mark.parametrize("a", [0.5, -0.5, 0.9, -0.99, 0.0])
@pytest.mark.parametrize("b", [1.0, 3.0])
def test_a_first_order_norm_is_the_closed_form(a: float, b: float) -> None:
    # G(z) = b / (z − a): the peak |b| / (1 − |a|) at z = sign(a) (z = 1 for a = 0 too)
    r = hinf_norm([[a]], [[b]], [[1.0]], [[0.0]], sample_time=0.5, rtol=1e-10)
    assert r.norm == pytest.approx(b / (1 - abs(a)), rel=1e-6)
    assert r.lower <= b / (1 - abs(a)) * (1 + 1e-12) <= r.upper * (1 + 1e-12)
    if a < 0:
        assert r.peak_frequency == pytest.approx(math.pi / 0.5)


def test_a_resonant_second_order_norm_matches_a_dense_sweep() -> None:
    r0, phi0 = 0.98, 0.7  # poles r0·e^{±jφ0}: a sharp peak near φ0
    A = np.array([[2 * r0 * math.cos(phi0), -(r0**2)], [1.0, 0.0]])
    B, C, D = np.array([[1.0], [0.0]]), np.array([[0.3, 0.2]]), np.array([[0.1]])
    Ts = 1e-3
    r = hinf_norm(A, B, C, D, sample_time=Ts, rtol=1e-10)
    # Where a 400,001-point sweep of [0, π/Ts] can hold its maximum: every 10th point, and
    # every point within ±20,000 of the best of those (±0.16 rad per sample, about 8
    # half-power bandwidths of the peak), whose own best is inside that window.
    fine = np.linspace(0, math.pi / Ts, 400_001)
    coarse = sigma_max(A, B, C, D, fine[::10], sample_time=Ts)
    best = 10 * int(np.argmax(coarse))
    window = fine[max(best - 20_000, 0) : best + 20_001]
    local = sigma_max(A, B, C, D, window, sample_time=Ts)
    assert 0 < int(np.argmax(local)) < window.size - 1
    w, sweep = np.concatenate([fine[::10], window]), np.concatenate([coarse, local])
    assert r.lower >= sweep.max() * (1 - 1e-9)  # no point of the sweep beats the bound
    assert r.norm == pytest.approx(sweep.max(), rel=1e-6)
    assert r.peak_frequency * Ts == pytest.approx(w[np.argmax(sweep)] * Ts, abs=1e-4)
    sys = control.ss(A, B, C, D, Ts)
    mag = np.abs(sys(np.exp(1j * r.peak_frequency * Ts)))
    assert float(np.max(mag)) == pytest.approx(r.lower, rel=1e-12)


def test_an_unstable_discrete_system_has_no_finite_norm() -> None:
    r = hinf_norm([[1.01]], [[1.0]], [[1.0]], [[0.0]], sample_time=1.0)
    assert not r.stable and math.isinf(r.norm)
    k, r = hinf_max_over(np.array([[[0.5]], [[1.2]]]), [[1.0]], [[1.0]], [[0.0]], sample_time=1.0)
    assert k == 1 and not r.stable


def test_the_largest_of_a_discrete_stack() -> None:
    A = np.stack([np.diag([a, 0.1]) for a in (0.2, 0.9, -0.95, 0.5)])
    k, r = hinf_max_over(A, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)), sample_time=0.5)
    assert k == 2
    assert r.norm == pytest.approx(
        hinf_norm(A[2], np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)), sample_time=0.5).norm
    )


# ---------------------------------------------------------------------------
# the spectral-radius refutation


def test_prove_not_schur() -> None:
    rot = np.array([[0.0, -1.0], [1.0, 0.0]])
    assert prove_not_schur(Interval(1.05 * rot, np.full((2, 2), 1e-3))).proven
    assert prove_not_schur(Interval.point(np.array([[0.5, 3.0], [0.0, -1.2]]))).proven
    assert not prove_not_schur(Interval(0.9 * rot, np.full((2, 2), 1e-3))).proven
    # an interval that contains a Schur matrix can never be proven
    assert not prove_not_schur(Interval(np.array([[1.0]]), np.array([[0.2]]))).proven


def test_check_refutes_the_discrete_trap_and_names_theta() -> None:
    spec = load_spec(SPECS / "discrete_trap.yaml")
    model = build_model(spec)
    gains = design_at_vertices(model, spec.design)
    assert all(max(abs(p) for p in g.poles_achieved) < 1 for g in gains.gains)
    result = run_check(model, gains, CheckOptions(grid=11))
    assert result.verdict == "refuted"
    ref = result.frozen_refutation
    assert ref is not None and ref.proven and ref.at == {"theta": 0.5}
    assert ref.spectral_radius == pytest.approx(1.5)
    main = [t for t in result.tests if t.role == "closed_loop"]
    assert {t.status for t in main} == {"refuted"}
    assert all("theta=0.5" in t.message and "|λ| > 1" in t.message for t in main)


def test_the_spectral_radius_screen_and_the_frozen_l2_bound_on_the_unit_circle() -> None:
    spec = parse_spec(SPEC, file="dt.yaml")
    model = build_model(spec)
    K = design_at_vertices(model, spec.design).K
    g = grid_data(model, K, 5)
    fa = frozen_analysis(model, g)
    rho = max(float(np.max(np.abs(np.linalg.eigvals(a)))) for a in g.A)
    assert fa.stable and fa.spectral_radius == pytest.approx(rho)
    theta = np.array([0.5])
    A = g.A[2]  # θ = 0.5 on the 5-point grid
    Bw, C, Dw = g.Bw[2], g.C[2], g.Dw[2]
    r = hinf_norm(A, Bw, C, Dw, sample_time=0.01)
    bound = frozen_hinf_lower_bound(model, theta, r.peak_frequency, K, controller=model.polytope)
    assert 0 < bound <= r.lower * (1 + 1e-12)
    assert bound == pytest.approx(r.lower, rel=1e-9)


def test_check_refutes_a_gamma_below_the_frozen_l2_norm() -> None:
    text = SPEC.replace("rate_per_step: 0.1}", "rate_per_step: 0.1}\nanalysis: {gamma: 0.5}")
    spec = parse_spec(text, file="dt.yaml")
    model = build_model(spec)
    gains = design_at_vertices(model, spec.design)
    result = run_check(model, gains, CheckOptions(gamma=0.5, grid=5))
    (l2,) = [t for t in result.tests if t.name == "l2_gain"]
    assert l2.status == "refuted" and "‖G(e^{jωTs})‖ ≥" in l2.message
    assert result.verdict == "refuted"
