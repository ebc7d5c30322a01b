"""The δ-operator form of the discrete families (issue 20): an exact congruence.

S = diag(I/Ts, I/√Ts, I, I)·[[I, I, 0, 0], [0, I, 0, 0], …] with Q = Ts Q_δ turns (S) and
(S-BRL) into their δ forms (lpvtool/lmi/families/discrete.py); the verification may prove
T F Tᵀ (T the row operation alone, entries 0 and 1) in place of F.
"""

from __future__ import annotations

import numpy as np
import pytest

from lpvtool.lmi.conic.solve import SolverOptions, solve_lmi
from lpvtool.lmi.families import DBRL, NUMPY, STEIN, LoopData, delta_congruence
from lpvtool.lmi.verify import delta_rows, verify_certificate
from lpvtool.numerics.interval64 import Interval

TS = 1e-5


def _sampled(seed: int) -> tuple[np.ndarray, np.ndarray, LoopData, np.ndarray]:
    """δ, B_δ, the discrete data A = I + Ts δ, B_w = Ts B_δ, and a Q ≻ 0."""
    rng = np.random.default_rng(seed)
    delta = rng.normal(size=(3, 3)) * 100.0
    Bd = rng.normal(size=(3, 2))
    d = LoopData(np.eye(3) + TS * delta, TS * Bd, rng.normal(size=(2, 3)), rng.normal(size=(2, 2)))
    M = rng.normal(size=(3, 3))
    return delta, Bd, d, M @ M.T + np.eye(3)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_congruence_gives_the_delta_brl_of_the_module_docstring(seed: int) -> None:
    delta, Bd, d, Qd = _sampled(seed)
    g = 7.0
    S = delta_congruence(3, 3 + 3 + 2 + 2, TS)
    got = S @ DBRL.lmi(NUMPY, TS * Qd, d, g=g) @ S.T
    h = np.sqrt(TS)
    C, Dw, Z = d.C, d.Dw, np.zeros
    want = np.block(
        [
            [delta @ Qd + Qd @ delta.T, h * delta @ Qd, Bd, Qd @ C.T],
            [h * Qd @ delta.T, -Qd, Z((3, 2)), h * Qd @ C.T],
            [Bd.T, Z((2, 3)), -g * np.eye(2), Dw.T],
            [C @ Qd, h * C @ Qd, Dw, -np.eye(2)],
        ]
    )
    assert np.allclose(got, want, rtol=1e-8, atol=1e-6)
    # (S): its Schur complement is (A Q Aᵀ − Q)/Ts² with Q = Ts Q_δ
    St = delta_congruence(3, 6, TS)
    F = St @ STEIN.lmi(NUMPY, TS * Qd, d) @ St.T
    schur = F[:3, :3] - F[:3, 3:] @ np.linalg.solve(F[3:, 3:], F[3:, :3])
    A, Q = d.A, TS * Qd
    assert np.allclose(schur, (A @ Q @ A.T - Q) / TS**2, rtol=1e-6, atol=1e-3)


def test_the_delta_rows_enclose_the_congruence_of_every_member() -> None:
    rng = np.random.default_rng(3)
    mid = rng.normal(size=(2, 7, 7))
    mid = mid + np.swapaxes(mid, -1, -2)
    rad = np.abs(rng.normal(size=(2, 7, 7))) * 1e-3
    rad = rad + np.swapaxes(rad, -1, -2)
    enc = delta_rows(Interval(mid, rad), 3)
    T = np.eye(7)
    T[:3, 3:6] = np.eye(3)
    for _ in range(50):
        X = mid + rad * rng.uniform(-1, 1, size=mid.shape)
        X = 0.5 * (X + np.swapaxes(X, -1, -2))  # symmetric members (rad is symmetric)
        Y = T @ X @ T.T
        assert np.all(np.abs(Y - enc.mid) <= enc.rad)
    with pytest.raises(ValueError, match="two 3-blocks"):
        delta_rows(Interval(mid[:, :5, :5], rad[:, :5, :5]), 3)


def test_a_sampled_plant_is_solved_in_delta_form_and_verified_on_the_stein_lmi() -> None:
    """A slow sampled pole (1 − 1e-5): both forms certify it, and the certificate is (S)'s."""
    A = np.array([[1 - TS * 1.0, TS], [0.0, 1 - TS * 2.0]])
    d = {(0, 0): LoopData(A, TS * np.ones((2, 1)), np.eye(2), np.zeros((2, 1)))}
    delta = solve_lmi(STEIN, [[(0, 0)]], d, options=SolverOptions(sample_time=TS))
    assert delta.status == "certified", delta.message
    again = verify_certificate(STEIN.lmi, delta.Q, [[(0, 0)]], d)
    assert again.verified
    g = solve_lmi(DBRL, [[(0, 0)]], d, minimise_gamma=True, options=SolverOptions(sample_time=TS))
    assert g.status == "certified", g.message
    # H∞ norm on the unit circle, sampled finely: a certified γ is never below it
    z = np.exp(1j * np.linspace(0, np.pi, 4001))
    peak = max(
        np.linalg.norm(np.linalg.solve(zk * np.eye(2) - A, TS * np.ones((2, 1))), 2) for zk in z
    )
    assert peak <= g.gamma <= peak * (1 + 1e-4)


def test_a_plant_outside_the_unit_circle_is_never_certified_in_delta_form() -> None:
    """A = 1 + 1e-5 (δ = +1): Schur unstable by a hair; nothing verifies."""
    d = {(0, 0): LoopData(np.array([[1 + TS]]), np.array([[TS]]), np.eye(1), np.zeros((1, 1)))}
    for family, kw in ((STEIN, {}), (DBRL, {"minimise_gamma": True})):
        res = solve_lmi(family, [[(0, 0)]], d, options=SolverOptions(sample_time=TS), **kw)
        assert res.status != "certified", (family, res.message)


@pytest.mark.parametrize("Ts", [1e-5, 5e-5])
def test_the_buck_with_the_default_cover_is_quadratically_stable(Ts: float) -> None:
    """Issue 20's target: ``discretize: {sample_time: Ts}``'s defaults (degree 2, 16 cells)
    certify QS of the dlqr loop at both sample times (slow: the whole discretised check).
    A γ_min, where certified, is never below the frozen peak (≈ 10.1 at E = 40, R = 0.1)."""
    from lpvtool.analysis import CheckOptions, run_check
    from lpvtool.design import design_at_vertices
    from lpvtool.plant.discretize import discretize_zoh
    from lpvtool.plant.model import build_model
    from lpvtool.spec import load_spec
    from lpvtool.spec.types import DiscretizeSpec

    spec = load_spec("specs/buck.yaml")
    cover = DiscretizeSpec(sample_time=Ts)
    zoh = discretize_zoh(build_model(spec), Ts, degree=cover.degree, cells=cover.cells)
    gains = design_at_vertices(zoh.model, spec.design)
    result = run_check(zoh.model, gains, CheckOptions(Pi=spec.analysis.Pi, grid=5))
    tests = {t.name: t for t in result.tests}
    assert tests["closed_loop_qs"].status == "certified", tests["closed_loop_qs"].message
    gmin = tests["l2_gain"].gamma_min
    if gmin is not None and gmin.status == "certified":
        assert gmin.gamma >= 10.0
