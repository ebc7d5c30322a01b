"""A discrete certificate holds between the vertices, and for every plant in a remainder.

The vertex conditions of the Stein inequality are a proof because its Schur form is affine
in A (the primal Aᵀ P A − P is not): every Q certified at the vertices must satisfy the
frozen Stein inequality at every convex combination of them, and, with a remainder E,
at every matrix within E of one.
"""

from __future__ import annotations

import numpy as np
import pytest

from lpvtool.lmi.conic.problem import LmiProblem
from lpvtool.lmi.conic.settle import solve_settled
from lpvtool.lmi.conic.solve import SolverOptions
from lpvtool.lmi.data import widen
from lpvtool.lmi.families import DBRL, NUMPY, STEIN, LoopData
from lpvtool.numerics.intervals import IV_OPS


def _vertices(seed: int, N: int = 4, n: int = 3) -> list[LoopData]:
    rng = np.random.default_rng(seed)
    base = rng.standard_normal((n, n))
    base *= 0.6 / np.max(np.abs(np.linalg.eigvals(base)))
    Bw, C, Dw = rng.standard_normal((n, 1)), rng.standard_normal((1, n)), np.zeros((1, 1))
    return [LoopData(base + 0.15 * rng.standard_normal((n, n)), Bw, C, Dw) for _ in range(N)]


def _solve(family, loops, E=None, margins=(), **kw):
    data = {(k, k): d for k, d in enumerate(loops)}
    enc = {
        p: widen(LoopData(*(IV_OPS.const(x) for x in (d.A, d.Bw, d.C, d.Dw))), E)
        for p, d in data.items()
    }
    terms = tuple(((k, k),) for k in range(len(loops)))
    options = SolverOptions(remainder_margins=margins)
    return solve_settled(LmiProblem(family, terms, data, enc, **kw), options=options)


@pytest.mark.parametrize("seed", range(6))
def test_a_vertex_stein_certificate_holds_at_every_convex_combination(seed: int) -> None:
    loops = _vertices(seed)
    res = _solve(STEIN, loops)
    if res.status != "certified":
        pytest.skip("no common Q for this polytope")
    rng = np.random.default_rng(1000 + seed)
    for _ in range(200):
        w = rng.dirichlet(np.ones(len(loops)))
        A = sum(wi * d.A for wi, d in zip(w, loops, strict=True))
        assert np.max(np.linalg.eigvalsh(A @ res.Q @ A.T - res.Q)) < 0


def _box(n: int, e: float) -> LoopData:
    return LoopData(np.full((n, n), e), np.full((n, 1), e), np.zeros((1, n)), np.zeros((1, 1)))


def _plants_within(loops: list[LoopData], e: float, seed: int, count: int = 200):
    """Random plants of the hull plus a perturbation within ±e, mostly near its corners."""
    rng = np.random.default_rng(seed)
    n = loops[0].A.shape[0]
    for _ in range(count):
        w = rng.dirichlet(np.ones(len(loops)))
        dA = e * rng.choice([-1.0, 1.0], (n, n)) * rng.uniform(0.5, 1.0, (n, n))
        dB = e * rng.uniform(-1.0, 1.0, (n, 1))
        A = sum(wi * d.A for wi, d in zip(w, loops, strict=True)) + dA
        yield LoopData(A, loops[0].Bw + dB, loops[0].C, loops[0].Dw)


@pytest.mark.parametrize("seed", range(4))
def test_a_widened_stein_certificate_holds_for_every_plant_within_the_remainder(seed: int) -> None:
    loops = _vertices(seed)
    res = _solve(STEIN, loops, _box(3, 0.01))
    if res.status != "certified":
        pytest.skip("no common Q with this remainder")
    for d in _plants_within(loops, 0.01, 2000 + seed):
        assert np.max(np.linalg.eigvalsh(d.A @ res.Q @ d.A.T - res.Q)) < 0


@pytest.mark.parametrize("seed", range(3))
def test_a_widened_l2_certificate_holds_for_every_plant_within_the_remainder(seed: int) -> None:
    loops = _vertices(seed)
    exact = _solve(DBRL, loops, minimise_gamma=True)
    margins = tuple(1e-4 * c for c in (1, 3, 10, 30, 100))
    res = _solve(DBRL, loops, _box(3, 1e-4), margins=margins, minimise_gamma=True)
    assert res.status == "certified", res.message
    assert res.gamma >= exact.gamma  # it holds for more plants
    for d in _plants_within(loops, 1e-4, 3000 + seed):
        F = DBRL.lmi(NUMPY, res.Q, d, g=res.gamma**2)
        assert np.max(np.linalg.eigvalsh(F)) < 0
