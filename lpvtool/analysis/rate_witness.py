"""A θ(t) that respects the declared rates and is measured to destabilise the loop.

For a rate-bounded test that is not certified, the search of
:mod:`lpvtool.analysis.witness` is repeated with ramps: θ(t) holds θ_a for τ_a, moves
linearly to θ_b as fast as the declared rates allow (a parameter without a bound jumps),
holds θ_b for τ_b, and moves back; the period repeats. Every such θ(t) stays in the box
(it is a segment between two box points) and respects |θ̇_k| within [lower_k, upper_k].

A discrete plant walks in equal steps within the per-step bounds instead, and its
monodromy matrix is the exact product of the steps, proven in arb when it can be
(:mod:`lpvtool.analysis.witness_discrete`): that witness refutes the rate-bounded rows.

Its monodromy matrix Φ = R_ba e^{A_b τ_b} R_ab e^{A_a τ_a} is computed in float64, the
ramps' transition matrices R by a product of matrix exponentials at the midpoints of
:data:`RAMP_STEPS` sub-intervals (an approximation of the time-varying flow). ρ(Φ) > 1 is
therefore *measured*, never proven, and such a witness never refutes: the rate-bounded
rows keep their status and say "measured, not a refutation". ``simulate --witness``
integrates the same θ(t) with ``solve_ivp`` along the true ramps.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from lpvtool.analysis.witness import GROWTH_FLOOR, Piece, Witness
from lpvtool.lmi.pdlf.types import RateBox
from lpvtool.plant.model import LPVModel, admissible_point

__all__ = ["RAMP_STEPS", "candidate_points", "ramp_time", "rate_switching_witness"]

#: Sub-intervals of a ramp in the search's transition matrices (midpoint rule).
RAMP_STEPS = 32
#: Dwell times tried, as multiples of 1/max|λ(A_cl)| of the point.
DWELL_FACTORS: tuple[float, ...] = tuple(float(x) for x in np.geomspace(0.05, 30.0, 16))
#: Frozen points paired by the search: the box's corners first, then the least stable.
SEARCH_POINTS = 6


def ramp_time(a: np.ndarray, b: np.ndarray, rates: RateBox) -> float:
    """The shortest time from θ_a to θ_b along a segment within the rate bounds (inf: none)."""
    t = 0.0
    for k, bound in enumerate(rates.bounds):
        d = float(b[k] - a[k])
        if bound is None or d == 0:
            continue
        lo, hi = bound
        if (d > 0 and hi <= 0) or (d < 0 and lo >= 0):
            return float("inf")
        t = max(t, d / hi if d > 0 else d / lo)
    return t


def _closed_loop(model: LPVModel, K: np.ndarray, theta: np.ndarray) -> np.ndarray:
    th = np.atleast_2d(theta)
    Kth = model.polytope.interpolate(K, th)
    return model.evaluate("A", th) - model.evaluate("B", th) @ Kth


def _ramp(model: LPVModel, K: np.ndarray, a: np.ndarray, b: np.ndarray, T: float) -> np.ndarray:
    if T == 0:
        return np.eye(len(model.states))
    s = (np.arange(RAMP_STEPS) + 0.5) / RAMP_STEPS
    A = _closed_loop(model, K, a[None] + s[:, None] * (b - a)[None])
    R = np.eye(A.shape[1])
    for Ak in A:
        R = scipy.linalg.expm(Ak * (T / RAMP_STEPS)) @ R
    return R


def rate_switching_witness(
    model: LPVModel, K: np.ndarray, rates: RateBox, points: np.ndarray
) -> Witness | None:
    """The rate-admissible periodic θ(t) with the largest measured growth, or None.

    ``points`` (M, q) are the frozen θ to pair (a validation grid, or the vertices).
    """
    points = np.asarray(points, dtype=float)
    if not model.domain.is_continuous:  # per-step walks, a product of steps: provable
        return _discrete(model, K, rates, points)
    A = _closed_loop(model, K, points)
    if not np.all(np.isfinite(A)):
        return None
    growth = np.linalg.eigvals(A).real.max(axis=1)
    if np.any(growth >= 0):
        return None  # a frozen point decides (a frozen θ respects every rate)
    lo, hi = points.min(axis=0), points.max(axis=0)
    corner = np.flatnonzero(np.all((points == lo) | (points == hi), axis=1))
    order = list(dict.fromkeys(int(i) for i in (*corner, *np.argsort(-growth))))
    cand = order[:SEARCH_POINTS]
    best: tuple[float, tuple[int, int, float, float, float, float], float] | None = None
    for ia, i in enumerate(cand):
        for j in cand[ia + 1 :]:
            found = _pair(model, K, A, points, i, j, rates)
            if found is not None and (best is None or found[0] > best[0]):
                best = (found[0], (i, j, *found[1]), found[2])
    if best is None:
        return None
    rate, (i, j, ta, tb, rab, rba), rho = best
    names = model.parameter_names
    a = {n: float(v) for n, v in zip(names, points[i], strict=True)}
    b = {n: float(v) for n, v in zip(names, points[j], strict=True)}
    pieces = (Piece(a, ta), Piece(a, rab, b), Piece(b, tb), Piece(b, rba, a))
    T = ta + tb + rab + rba
    text = ", ".join(f"{p.duration:.4g} s" for p in pieces)
    return Witness(
        kind="rate_switching",
        proven=False,
        claim=f"θ(t) periodic within the declared rates ({rates.describe()}): hold "
        f"({_text(a)}), ramp to ({_text(b)}) at the rate bound, hold, ramp back (pieces of "
        f"{text}): the monodromy matrix has ρ(Φ) ≈ {rho:.6g} > 1 in float64, so x(t) grows "
        f"like ρ(Φ)^(t/T), T = {T:.4g} s",
        how=f"float64: matrix exponentials, the ramps by the midpoint rule on {RAMP_STEPS} "
        "steps; measured, not proven",
        pieces=pieces,
        growth_rate=float(rate),
        spectral_radius=float(rho),
    )


def _discrete(model: LPVModel, K: np.ndarray, rates: RateBox, points: np.ndarray) -> Witness | None:
    """:func:`rate_switching_witness` of a discrete plant (per-step rates), proven if arb can."""
    from lpvtool.analysis.grid import frozen_closed_loop_enclosure
    from lpvtool.analysis.witness_discrete import prove_product, rate_walk_search
    from lpvtool.numerics.rounding import bound_text

    found = rate_walk_search(
        model, rates, points, lambda th: _closed_loop(model, K, th), floor=GROWTH_FLOOR
    )
    if found is None:
        return None
    cycle, steps, r, ib = found
    Ts = float(model.domain.sample_time or 1.0)
    names = model.parameter_names
    pieces = tuple(
        Piece({nm: float(v) for nm, v in zip(names, p, strict=True)}, k * Ts)
        for p, k in zip(cycle, steps, strict=True)
    )

    def enclosure(at: dict[str, float]) -> np.ndarray:
        theta = np.array([at[n] for n in names])
        return frozen_closed_loop_enclosure(model, theta, K, controller=model.polytope)["A"]

    low = prove_product([p.theta for p in pieces], steps, enclosure)
    proven = low > 1
    period = sum(steps)
    shown = (
        f"ρ(Φ) ≥ {bound_text(low, 6, 'down')} > 1, proven"
        if proven
        else f"ρ(Φ) ≈ {r:.6g} > 1 in float64 (not proven)"
    )
    return Witness(
        kind="rate_switching",
        proven=proven,
        claim=f"θ[k] periodic within the declared per-step rates ({rates.describe()}): hold "
        f"({_text(pieces[0].theta)}) for {steps[0]} step(s), walk to ({_text(pieces[ib].theta)}) "
        f"in equal steps within the bounds, hold it for {steps[ib]} step(s), walk back "
        f"({ib - 1} and {len(cycle) - ib - 1} intermediate step(s), period p = {period} steps, "
        f"Ts = {Ts:g} s): the monodromy matrix has {shown}, so x[k] grows like ρ(Φ)^(k/p)",
        how="every θ[k] checked in the declared box and every step within the per-step bounds "
        "in exact rational arithmetic; Φ, the product of the discrete steps, enclosed in arb "
        "balls from interval enclosures of A_cl at each θ[k], and ρ(Φ) ≥ (|tr Φ^j|/n)^(1/j)"
        if proven
        else "float64 products of the steps only; arb could not prove ρ(Φ) > 1",
        pieces=pieces,
        growth_rate=float(np.log(low if proven else r) / (period * Ts)),
        spectral_radius=float(low if proven else r),
    )


def _text(at: dict[str, float]) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in at.items())


def _pair(
    model: LPVModel,
    K: np.ndarray,
    A: np.ndarray,
    points: np.ndarray,
    i: int,
    j: int,
    rates: RateBox,
) -> tuple[float, tuple[float, float, float, float], float] | None:
    """The best (growth rate, (τ_a, τ_b, ramp a→b, ramp b→a), ρ) of one pair, or None."""
    rab, rba = ramp_time(points[i], points[j], rates), ramp_time(points[j], points[i], rates)
    if not (np.isfinite(rab) and np.isfinite(rba)):
        return None
    Rab, Rba = (
        _ramp(model, K, points[i], points[j], rab),
        _ramp(model, K, points[j], points[i], rba),
    )
    exps = []
    for k in (i, j):
        scale = float(np.max(np.abs(np.linalg.eigvals(A[k]))))
        if not (np.isfinite(scale) and scale > 0):
            return None
        exps.append([(f / scale, scipy.linalg.expm(A[k] * (f / scale))) for f in DWELL_FACTORS])
    best: tuple[float, tuple[float, float, float, float], float] | None = None
    for ta, Ea in exps[0]:
        for tb, Eb in exps[1]:
            rho = float(np.max(np.abs(np.linalg.eigvals(Rba @ Eb @ Rab @ Ea))))
            rate = np.log(rho) / (ta + tb + rab + rba) if rho > 1 + GROWTH_FLOOR else 0.0
            if rate > 0 and (best is None or rate > best[0]):
                best = (float(rate), (ta, tb, rab, rba), rho)
    return best


def candidate_points(model: LPVModel, grid: tuple[np.ndarray, object] | None) -> np.ndarray:
    """The frozen θ the search pairs: the validation grid's points, else the vertices.

    Each is moved into the declared box (:func:`admissible_point`; the grid's outer points
    lie on the outward-rounded bounds).
    """
    if grid is not None and np.asarray(grid[0]).size:
        points = np.asarray(grid[0], dtype=float)
    else:
        points = np.asarray(model.polytope.vertices, dtype=float)
    moved = [admissible_point(model, p) for p in points]
    return np.array([p for p in moved if p is not None], dtype=float).reshape(-1, points.shape[1])
