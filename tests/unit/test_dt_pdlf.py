"""Rate-bounded tests in discrete time (issue 20): (D-PDLF) with P(θ⁺) at per-step rate corners.

The plant x[k+1] = A(θ) x[k], A(θ) = [[0.5, 1.6(1 − θ)], [−1.6θ, 0.5]], θ ∈ [0, 1], is Schur
stable at every frozen θ (|λ|² = 0.25 + 2.56 θ(1 − θ) ≤ 0.89) but not quadratically stable:
switching between the vertices every step multiplies x by A(0)A(1), of spectral radius
≈ 2.03.  The rate-bounded test certifies it for slow per-step variation and not for fast.
"""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lpvtool.analysis import CheckOptions, run_check
from lpvtool.cli import app
from lpvtool.design import design_at_vertices
from lpvtool.lmi.pdlf.discrete import discrete_pdlf, rate_polygon
from lpvtool.lmi.pdlf.types import RateBox
from lpvtool.plant.model import build_model
from lpvtool.spec import parse_spec

SPEC = """
name: slow_switching
time: {{domain: discrete, sample_time: 1}}
parameters:
  theta: {{range: [0, 1], rate_per_step: {rate}}}
states: [x1, x2]
inputs: [u]
model:
  A: [[0.5, "1.6*(1 - theta)"], ["-1.6*theta", 0.5]]
  B: {B}
design: {{method: gains, gains: [[[0, 0]], [[0, 0]]]}}
"""
K0 = np.zeros((2, 1, 2))


def plant(rate: float = 0.05, B: str = "[[0], [0]]"):
    spec = parse_spec(SPEC.format(rate=rate, B=B), file="s.yaml")
    return spec, build_model(spec)


def per_step(r: float) -> RateBox:
    return RateBox(("theta",), ((-r, r),), per_step=True)


def A_of(theta: float) -> np.ndarray:
    return np.array([[0.5, 1.6 * (1 - theta)], [-1.6 * theta, 0.5]])


@pytest.mark.parametrize(
    ("rate", "corners"),
    [
        ((0.0, 0.0), {(0, 0), (1, 1)}),
        ((-2.0, 2.0), {(0, 0), (0, 1), (1, 0), (1, 1)}),
        (
            (-0.25, 0.25),
            {(0, 0), (0, 0.25), (0.75, 1), (1, 1), (1, 0.75), (0.25, 0)},
        ),
        ((0.25, 0.5), {(0, 0.25), (0, 0.5), (0.5, 1), (0.75, 1)}),
    ],
)
def test_the_rate_polygon_has_exact_corners(rate, corners) -> None:
    one = (Fraction(0), Fraction(1))
    got = rate_polygon(one, one, (Fraction(rate[0]), Fraction(rate[1])))
    assert set(got) == {(Fraction(a), Fraction(b)) for a, b in corners}


def test_the_plant_is_frozen_stable_but_not_quadratically_stable() -> None:
    spec, model = plant()
    for t in np.linspace(0, 1, 101):
        assert max(abs(np.linalg.eigvals(A_of(t)))) < 0.95
    assert max(abs(np.linalg.eigvals(A_of(0) @ A_of(1)))) > 2.0
    result = run_check(model, design_at_vertices(model, spec.design), CheckOptions(grid=0))
    qs = [t for t in result.tests if t.name == "closed_loop_qs"]
    assert qs and all(t.status != "certified" for t in qs)


def test_certified_at_a_small_rate_and_not_at_a_large_one() -> None:
    _, model = plant()
    slow = discrete_pdlf(model, K0, per_step(0.05))
    assert slow.status == "certified", slow.message
    assert "per step" in slow.message and slow.claim is not None
    for r in (0.5, 1.0):
        fast = discrete_pdlf(model, K0, per_step(r))
        assert fast.status == "inconclusive", fast.message


def _P_at(P: np.ndarray, theta: float) -> np.ndarray:
    """The piecewise-linear P(θ) from its nodal values on [0, 1]."""
    nodes = np.linspace(0.0, 1.0, P.shape[0])
    k = min(int(np.searchsorted(nodes, theta, side="right")) - 1, P.shape[0] - 2)
    w = (theta - nodes[k]) / (nodes[k + 1] - nodes[k])
    return (1 - w) * P[k] + w * P[k + 1]


def test_soundness_against_a_simulated_worst_switching() -> None:
    """At the certified rate, V decreases along the worst greedy switching; at r = 1 it grows."""
    r = 0.05
    _, model = plant()
    res = discrete_pdlf(model, K0, per_step(r))
    assert res.status == "certified" and res.P is not None
    rng = np.random.default_rng(0)
    for start in range(6):
        x = rng.standard_normal(2)
        theta = start / 5
        for _ in range(400):
            # every admissible next θ (the corners of the rate box) decreases V; the
            # adversary takes the one that keeps the state largest
            options = np.clip([theta - r, theta, theta + r], 0.0, 1.0)
            x_next = A_of(theta) @ x
            v_now = x @ _P_at(res.P, theta) @ x
            for t in options:
                assert x_next @ _P_at(res.P, t) @ x_next < v_now
            theta = max(options, key=lambda t: np.linalg.norm(A_of(t) @ x_next))
            x = x_next
        assert np.linalg.norm(x) < 1e-3
    # the fastest switching, admissible at r = 1, diverges: no certificate may exist there
    x = np.ones(2)
    for k in range(40):
        x = A_of(float(k % 2)) @ x
    assert np.linalg.norm(x) > 1e6
    assert discrete_pdlf(model, K0, per_step(1.0)).status != "certified"


def test_a_varying_b_is_not_applicable() -> None:
    _, model = plant(B='[[0], ["theta"]]')
    res = discrete_pdlf(model, K0, per_step(0.05))
    assert res.status == "not_applicable" and "B depends on θ" in res.message


def test_check_runs_the_discrete_rate_test_beside_the_main_ones(tmp_path: Path) -> None:
    path = tmp_path / "slow.yaml"
    path.write_text(SPEC.format(rate=0.05, B="[[0], [0]]"))
    result = CliRunner().invoke(app, ["check", str(path), "--json"])
    report = json.loads(result.stdout)
    rb = report["rate_bounded"]
    assert rb["counted_in_verdict"] is False and "per step" in rb["rates_text"]
    row = next(t for t in rb["tests"] if t["name"] == "closed_loop_qs.rate_bounded")
    assert row["status"] == "certified" and "D-PDLF" in row["theorem"]
    assert report["verdict"] != "certified"  # the main (quadratic) tests do not certify it


L2_SPEC = """
name: slow_switching_l2
time: {domain: discrete, sample_time: 1}
parameters:
  theta: {range: [0, 1], rate_per_step: 0.05}
states: [x1, x2]
inputs: [u]
outputs: [z]
disturbances: [w]
model:
  A: [[0.5, "1.6*(1 - theta)"], ["-1.6*theta", 0.5]]
  B: [[0], [0]]
  C: [[1, 0]]
  D: [[0]]
  Bw: [[0], [1]]
  Dw: [[0]]
design: {method: gains, gains: [[[0, 0]], [[0, 0]]]}
"""


def _frozen_peak(theta: float) -> float:
    Bw, C = np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]])
    return max(
        np.linalg.norm(C @ np.linalg.solve(np.exp(1j * w) * np.eye(2) - A_of(theta), Bw), 2)
        for w in np.linspace(0, np.pi, 1001)
    )


def test_the_l2_gain_with_per_step_rates_exceeds_the_frozen_peak_and_bounds_simulations() -> None:
    model = build_model(parse_spec(L2_SPEC, file="l2.yaml"))
    res = discrete_pdlf(model, K0, per_step(0.05), family="l2")
    assert res.status == "certified" and res.gamma is not None, res.message
    frozen = max(_frozen_peak(t) for t in np.linspace(0, 1, 21))
    assert res.gamma >= frozen
    assert discrete_pdlf(model, K0, per_step(0.5), family="l2").status == "inconclusive"
    # simulated: admissible θ[k] sequences (slow sweeps, with random steps) and w[k]
    rng = np.random.default_rng(1)
    Bw, C = np.array([0.0, 1.0]), np.array([1.0, 0.0])
    for _ in range(5):
        x, theta, z2, w2 = np.zeros(2), rng.uniform(), 0.0, 0.0
        for k in range(600):
            w = np.sin(0.9 * k + rng.uniform()) if k < 300 else 0.0
            z2 += float(C @ x) ** 2
            w2 += w**2
            x = A_of(theta) @ x + Bw * w
            theta = float(np.clip(theta + rng.uniform(-0.05, 0.05), 0.0, 1.0))
        assert z2 <= res.gamma**2 * w2


def test_check_reports_both_discrete_rate_rows(tmp_path: Path) -> None:
    path = tmp_path / "l2.yaml"
    path.write_text(L2_SPEC)
    result = CliRunner().invoke(app, ["check", str(path), "--json"])
    rb = json.loads(result.stdout)["rate_bounded"]
    rows = {t["name"]: t for t in rb["tests"]}
    assert rows["closed_loop_qs.rate_bounded"]["status"] == "certified"
    l2 = rows["l2_gain.rate_bounded"]
    assert l2["status"] == "certified" and l2["gamma"] >= rb["frozen_peak"]["lower_bound"]
    lq = rows["lq_cost.rate_bounded"]
    assert lq["status"] == "certified" and lq["cost_bound"] > 0 and "per-step" in rb["note"]


def test_too_many_corner_lmis_is_not_run_and_not_refuted() -> None:
    _, model = plant()
    res = discrete_pdlf(model, K0, per_step(0.05), max_lmis=3)
    assert res.status == "inconclusive" and "not run" in res.message
    fewer = discrete_pdlf(model, K0, per_step(0.05), cells=8, max_lmis=50)
    assert fewer.n_lmis <= 50 and len(fewer.cells) < 8


def test_the_lq_bound_with_per_step_rates_exceeds_every_frozen_cost() -> None:
    import scipy.linalg

    _, model = plant()
    res = discrete_pdlf(model, K0, per_step(0.05), family="cost")
    assert res.status == "certified" and res.cost_bound is not None, res.message
    # frozen θ: J = x0ᵀ X x0 with AᵀXA − X + I = 0, a lower bound on every β
    frozen = max(
        np.linalg.eigvalsh(scipy.linalg.solve_discrete_lyapunov(A_of(t).T, np.eye(2)))[-1]
        for t in np.linspace(0, 1, 21)
    )
    assert res.cost_bound >= frozen
    # simulated: the cost along an admissible sequence stays below β‖x0‖²
    x, theta, J = np.array([1.0, -1.0]), 0.3, 0.0
    for k in range(500):
        J += float(x @ x)
        x = A_of(theta) @ x
        theta = float(np.clip(theta + (0.05 if (k // 15) % 2 else -0.05), 0.0, 1.0))
    assert J <= res.cost_bound * 2.0
