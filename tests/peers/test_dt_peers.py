"""The discrete families against peers: python-control's ``dlyap`` and a CVXPY primal BRL.

lpvtool solves the dual (Q) forms in Schur form, affine in the data
(:mod:`lpvtool.lmi.families.discrete`).  The peers are written from scratch in the primal
P-form, which is not affine in A but, vertex by vertex, equivalent with P = Q⁻¹:

- Stein: A Schur stable ⇔ dlyap(Aᵀ, I) = P ≻ 0 with Aᵀ P A − P = −I;
- ℓ2 gain: minimise γ² s.t. [[Aᵀ P A − P + Cᵀ C, Aᵀ P B + Cᵀ D], [·, Bᵀ P B + Dᵀ D − γ² I]] ⪯ 0
  at every vertex with one P (linear in P and γ²);
- and the H∞ norm on the unit circle by a dense frequency sweep (a lower bound on γ).
"""

from __future__ import annotations

import warnings

import control
import cvxpy as cp
import numpy as np
import pytest

from lpvtool.lmi.conic.problem import LmiProblem
from lpvtool.lmi.conic.solve import SolverOptions, solve_lmi
from lpvtool.lmi.families import DBRL, STEIN, LoopData
from lpvtool.numerics.intervals import IV_OPS


def _case(seed: int, *, n: int = 3, radius: float = 0.85) -> LoopData:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A *= radius / np.max(np.abs(np.linalg.eigvals(A)))
    return LoopData(
        A,
        rng.standard_normal((n, 2)),
        rng.standard_normal((2, n)),
        0.3 * rng.standard_normal((2, 2)),
    )


def _solve(family, loops: list[LoopData], **kw):
    data = {(k, k): d for k, d in enumerate(loops)}
    enc = {p: LoopData(*(IV_OPS.const(x) for x in (d.A, d.Bw, d.C, d.Dw))) for p, d in data.items()}
    terms = tuple(((k, k),) for k in range(len(loops)))
    return solve_lmi(LmiProblem(family, terms, data, enc, **kw), options=SolverOptions())


def _sweep_hinf(d: LoopData, points: int = 40001) -> float:
    n = d.A.shape[0]
    best = 0.0
    for w in np.linspace(0.0, np.pi, points):
        G = d.C @ np.linalg.solve(np.exp(1j * w) * np.eye(n) - d.A, d.Bw) + d.Dw
        best = max(best, float(np.linalg.svd(G, compute_uv=False)[0]))
    return best


def _peer_gamma(loops: list[LoopData]) -> float:
    n, nw = loops[0].A.shape[0], loops[0].Bw.shape[1]
    P, g = cp.Variable((n, n), symmetric=True), cp.Variable()
    cons = [P >> 1e-9 * np.eye(n)]
    for d in loops:
        M = np.hstack([d.A, d.Bw])  # [A B]
        N = np.hstack([d.C, d.Dw])  # [C D]
        E = np.block([[np.eye(n), np.zeros((n, nw))]])
        F = (
            M.T @ P @ M
            - E.T @ P @ E
            + N.T @ N
            - g * np.block([[np.zeros((n, n)), np.zeros((n, nw))], [np.zeros((nw, n)), np.eye(nw)]])
        )
        cons.append(0.5 * (F + F.T) << 0)
    prob = cp.Problem(cp.Minimize(g), cons)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        prob.solve(solver="CLARABEL")
    assert prob.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE), prob.status  # judged by value
    return float(np.sqrt(g.value))


@pytest.mark.parametrize("seed", range(4))
def test_stein_agrees_with_dlyap(seed: int) -> None:
    for radius, stable in ((0.9, True), (1.1, False)):
        d = _case(seed, radius=radius)
        P = control.dlyap(d.A.T, np.eye(3))
        dlyap_stable = bool(np.all(np.linalg.eigvalsh(0.5 * (P + P.T)) > 0))
        assert dlyap_stable is stable
        res = _solve(STEIN, [d])
        assert (res.status == "certified") is stable, res.message
        if stable:
            Q = res.Q
            assert np.max(np.linalg.eigvalsh(d.A @ Q @ d.A.T - Q)) < 0


@pytest.mark.parametrize("seed", range(4))
def test_the_discrete_brl_agrees_with_the_unit_circle_peak_and_a_primal_peer(seed: int) -> None:
    d = _case(seed)
    res = _solve(DBRL, [d], minimise_gamma=True)
    assert res.status == "certified", res.message
    sweep, peer = _sweep_hinf(d), _peer_gamma([d])
    assert res.gamma >= sweep * (1 - 1e-9)  # a certified γ is never below the attained norm
    assert res.gamma <= sweep * (1 + 1e-5)
    assert res.gamma == pytest.approx(peer, rel=1e-5)


@pytest.mark.parametrize("seed", range(3))
def test_a_common_q_over_vertices_agrees_with_the_primal_common_p(seed: int) -> None:
    """Vertex by vertex, Q = P⁻¹ maps one form onto the other: one γ_min for both."""
    base = _case(seed)
    rng = np.random.default_rng(100 + seed)
    loops = []
    for _ in range(3):
        A = base.A + 0.05 * rng.standard_normal(base.A.shape)
        A *= min(1.0, 0.9 / np.max(np.abs(np.linalg.eigvals(A))))
        loops.append(LoopData(A, base.Bw, base.C, base.Dw))
    res = _solve(DBRL, loops, minimise_gamma=True)
    assert res.status == "certified", res.message
    assert res.gamma == pytest.approx(_peer_gamma(loops), rel=1e-4)
    assert res.gamma >= max(_sweep_hinf(d, 4001) for d in loops) * (1 - 1e-9)
