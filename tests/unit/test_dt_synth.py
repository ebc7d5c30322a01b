"""Discrete-time synthesis (issue 20, "Design at each vertex"): l2_gain, lq_cost, decay, disks.

Every synthesised gain is checked against an independent computation (the ℓ2 norm on the
unit circle, the discrete Lyapunov equation of the LQ cost, the frozen spectral radius on a
grid) and against ``check``, which alone certifies.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from typer.testing import CliRunner

from lpvtool.analysis import CheckOptions, run_check
from lpvtool.cli import app
from lpvtool.design import design_at_vertices
from lpvtool.errors import SynthesisInfeasible
from lpvtool.plant.model import build_model
from lpvtool.spec import parse_spec
from lpvtool.spec.types import DesignSpec
from lpvtool.synth import Region, SynthesisOptions, synthesize

TS = 0.1

PLANT = """
name: dsynth
time: {{domain: discrete, sample_time: 0.1}}
parameters:
  a: [0, 1]
states: [x1, x2]
inputs: [u]
outputs: [z]
disturbances: [w]
model:
  A: [[1.1, 0.3], ["{a21}", 0.9]]
  B: [[0], ["{b}"]]
  C: [[1, 0]]
  D: [[0]]
  Bw: [[0], [1]]
  Dw: [[0]]
design:
  method: synthesis
  objective: {objective}
  max_gain: 50
"""


def model_of(a21: str = "0.2*a", b: str = "1 + a", objective: str = "l2_gain"):
    return build_model(parse_spec(PLANT.format(a21=a21, b=b, objective=objective), file="d.yaml"))


def closed_loops(model, K: np.ndarray, points: int = 21):
    """A_cl(θ) = A(θ) − B(θ) K(θ) on a grid of the box (the scheduled controller)."""
    out = []
    for t in np.linspace(0.0, 1.0, points):
        theta = np.array([t])
        alpha = np.array([1.0 - t, t])
        A = model.evaluate("A", theta)
        B = model.evaluate("B", theta)
        out.append(A - B @ np.tensordot(alpha, K, axes=1))
    return out


def test_the_plant_is_discrete() -> None:
    assert model_of().domain.kind == "discrete"


def test_l2_gain_bounds_the_frozen_norm_on_the_unit_circle_and_check_certifies() -> None:
    model = model_of(a21="0.2", b="1")  # LTI: the ℓ2 gain is the H∞ norm on |z| = 1
    res = synthesize(model, SynthesisOptions(objective="l2_gain", max_gain=50.0))
    assert res.verified and res.gamma is not None
    assert "bounded-real" in res.problem.theorem
    A, B = model.evaluate("A", np.array([0.0])), model.evaluate("B", np.array([0.0]))
    Acl = A - B @ res.K[0]
    Bw, C = model.evaluate("Bw", np.array([0.0])), model.evaluate("C", np.array([0.0]))
    peak = max(
        np.linalg.norm(C @ np.linalg.solve(np.exp(1j * w) * np.eye(2) - Acl, Bw), 2)
        for w in np.linspace(0, np.pi, 4001)
    )
    assert peak <= res.gamma * (1 + 1e-9)
    assert res.gamma <= peak * 1.01  # the LTI synthesis is lossless (a single K)
    gains = design_at_vertices(model, DesignSpec("gains", gains=tuple(res.K)))
    result = run_check(model, gains, CheckOptions(grid=0))
    assert result.verdict == "certified"


def test_lq_cost_bounds_the_true_discrete_cost() -> None:
    model = model_of(a21="0.2", b="1", objective="lq_cost")
    res = synthesize(model, SynthesisOptions(objective="lq_cost"))
    assert res.verified and res.cost is not None and res.problem.cost_meaning
    K = res.K[0]
    A, B = model.evaluate("A", np.array([0.0])), model.evaluate("B", np.array([0.0]))
    Acl = A - B @ K
    # J = x0ᵀ P x0 with Acl' P Acl − P + I + Kᵀ K = 0 (Π = I, R = I): E J = tr P ≤ tr Q⁻¹.
    P = scipy.linalg.solve_discrete_lyapunov(Acl.T, np.eye(2) + K.T @ K)
    assert np.trace(P) <= res.cost * (1 + 1e-7)
    # and near the dlqr optimum: the LTI guaranteed cost is exact
    X = scipy.linalg.solve_discrete_are(A, B, np.eye(2), np.eye(1))
    assert res.cost == pytest.approx(np.trace(X), rel=1e-3)


def test_decay_is_a_spectral_radius_bound_at_every_frozen_theta() -> None:
    model = model_of(objective="decay")
    res = synthesize(model, SynthesisOptions(objective="decay"))
    assert res.verified and res.decay is not None
    r = float(np.exp(-res.decay * TS))
    assert 0 < r < 1 and "spectral-radius bound" in res.message
    for Acl in closed_loops(model, res.K):
        assert max(abs(np.linalg.eigvals(Acl))) < r


def test_a_disk_region_with_a_centre_holds_the_frozen_poles() -> None:
    model = model_of()
    region = Region(max_speed=0.3, center=0.5)
    res = synthesize(model, SynthesisOptions(objective="feasible", region=region))
    assert res.verified
    for Acl in closed_loops(model, res.K):
        assert all(abs(lam - 0.5) < 0.3 for lam in np.linalg.eigvals(Acl))


def test_a_continuous_decay_maps_to_the_disk_of_radius_exp_minus_a_ts() -> None:
    model = model_of()
    res = synthesize(model, SynthesisOptions(objective="feasible", region=Region(decay=5.0)))
    names = [name for name, _ in res.verifications]
    assert any("e^(−a·Ts) = 0.606531" in n for n in names), names
    for Acl in closed_loops(model, res.K):
        assert max(abs(np.linalg.eigvals(Acl))) < np.exp(-5.0 * TS)


def test_an_uncontrollable_unstable_mode_finds_no_gains() -> None:
    # B = 0: the eigenvalue 1.1 of A stays whatever the gain
    model = model_of(b="0")
    with pytest.raises(SynthesisInfeasible) as info:
        synthesize(model, SynthesisOptions(objective="feasible"))
    assert not info.value.proven


def _spec_file(tmp_path: Path, region: str, domain: bool = True) -> str:
    text = PLANT.format(a21="0.2*a", b="1 + a", objective="feasible") + f"  region: {region}\n"
    if not domain:
        text = text.replace("time: {domain: discrete, sample_time: 0.1}\n", "")
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return str(path)


def test_a_damping_cone_on_a_discrete_plant_is_refused_with_its_location(tmp_path: Path) -> None:
    path = _spec_file(tmp_path, "{damping: 0.5}")
    result = CliRunner().invoke(app, ["design", path])
    assert result.exit_code == 2, result.output
    assert f"{path}:21:" in result.output and "design.region.damping" in result.output
    assert "Traceback" not in result.output


def test_a_centre_on_a_continuous_plant_is_refused_with_its_location(tmp_path: Path) -> None:
    path = _spec_file(tmp_path, "{max_speed: 0.3, center: 0.5}", domain=False)
    result = CliRunner().invoke(app, ["design", path])
    assert result.exit_code == 2, result.output
    assert "design.region.center" in result.output and "discrete-time key" in result.output


def test_the_cli_checks_the_synthesised_gains(tmp_path: Path) -> None:
    path = _spec_file(tmp_path, "{max_speed: 0.3, center: 0.5}")
    result = CliRunner().invoke(app, ["check", path])
    assert result.exit_code == 0, result.output
    assert "certified" in result.output
