"""Switching witnesses of a discrete plant: products of A_cl(θ[k]), proven in arb.

The closed loop is x[k+1] = A_cl(θ[k]) x[k]. A periodic θ[k] of period p steps has the
monodromy matrix Φ = A_cl(θ[p−1]) ⋯ A_cl(θ[1]) A_cl(θ[0]) *exactly* (a product, no
integration): x[(j+1)p] = Φ x[jp], so ρ(Φ) > 1 means that some x[0] grows like
ρ(Φ)^(k/p). The proof is the continuous one's (:mod:`lpvtool.analysis.witness`) with the
steps in place of the matrix exponentials: each A_cl(θ[k]) is enclosed in arb balls from
the interval enclosure of the frozen closed loop at θ[k] (widened by a discretised plant's
remainder, so it holds the true plant's matrix), Φ is their ball product, and
ρ(Φ) ≥ (|tr Φ^j| / n)^(1/j) bounds ρ(Φ) below for every matrix in those balls.

- **switching** (arbitrarily fast θ[k], Stein forms of Lemma 3.1 and Theorem 3.2): θ holds
  θ_a for k_a steps, then θ_b for k_b steps, Φ = A_b^(k_b) A_a^(k_a);
- **rate switching** (per-step rates |θ[k+1] − θ[k]| within the declared bounds): θ holds
  θ_a for k_a steps, walks to θ_b in N equal steps, holds θ_b for k_b steps, walks back in
  M steps. Every θ[k] is checked inside the declared box and every step, the wrap-around
  included, within the per-step bounds in exact rational arithmetic of the floats, so the
  witness is admissible for the rate-bounded plant and, proven, refutes its rows.

A witness's pieces hold each θ for a whole number of steps (duration = steps · Ts, in
seconds); its growth rate is log ρ(Φ) / (p·Ts) per second, so x[k] ~ e^(rate · k·Ts).
This module searches and proves; :mod:`lpvtool.analysis.witness` and
:mod:`lpvtool.analysis.rate_witness` turn what it finds into witnesses (and this module
holds the arb bound they share, :func:`monodromy_lower_bound`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import Any

import numpy as np

from lpvtool.lmi.pdlf.types import RateBox
from lpvtool.plant.model import LPVModel, admissible_point

__all__ = [
    "MAX_DWELL_STEPS",
    "MAX_RAMP_STEPS",
    "admissible_cycle",
    "dwell_steps",
    "monodromy_lower_bound",
    "prove_product",
    "rate_walk",
    "rate_walk_search",
    "switching_search_discrete",
]

#: Dwell times tried, as multiples of the number of steps over which a point's ρ^k decays by e.
DWELL_FACTORS: tuple[float, ...] = tuple(float(x) for x in np.geomspace(0.05, 30.0, 24))
#: The longest hold a search tries (arb's balls widen with the power).
MAX_DWELL_STEPS = 20_000
#: The longest walk between two points the rate search takes, in steps.
MAX_RAMP_STEPS = 200


def dwell_steps(A: np.ndarray, factors: Sequence[float] = DWELL_FACTORS) -> list[int]:
    """The hold lengths tried at a frozen loop A (ρ(A) < 1): 1, 2, 3 and multiples of 1/|log ρ|."""
    rho = float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0
    out = {1, 2, 3}
    if 0.0 < rho < 1.0:
        per_step = -np.log(rho)
        out |= {int(min(MAX_DWELL_STEPS, max(1, round(f / per_step)))) for f in factors}
    return sorted(out)


def switching_search_discrete(
    A: np.ndarray, candidates: Sequence[int], *, floor: float
) -> tuple[int, int, int, int, float] | None:
    """The most destabilising two-point periodic switching among ``candidates`` (float64).

    ``A`` (M, n, n) are frozen discrete closed loops. Returns (a, b, k_a, k_b, ρ(Φ)) with the
    largest growth per step log ρ(Φ)/(k_a + k_b), or None when no pair gives ρ(Φ) > 1 + floor.
    """
    cand = [int(i) for i in dict.fromkeys(candidates)]
    powers = {i: [(k, np.linalg.matrix_power(A[i], k)) for k in dwell_steps(A[i])] for i in cand}
    best: tuple[int, int, int, int, float] | None = None
    best_rate = 0.0
    for ia, a in enumerate(cand):
        for b in cand[ia + 1 :]:
            for ka, Pa in powers[a]:
                for kb, Pb in powers[b]:
                    with np.errstate(all="ignore"):
                        rho = float(np.max(np.abs(np.linalg.eigvals(Pb @ Pa))))
                    if not np.isfinite(rho):
                        continue
                    rate = np.log(rho) / (ka + kb) if rho > 1 + floor else 0.0
                    if rate > best_rate:
                        best_rate, best = rate, (a, b, ka, kb, rho)
    return best


def monodromy_lower_bound(factors: Sequence[Any], *, powers: int = 64) -> float:
    """A proven lower bound on ρ(Φ) for Φ = the product of arb matrices (last one first).

    ρ(Φ) ≥ (|tr Φ^k| / n)^{1/k} for every k ≥ 1; the best over k ≤ ``powers``, rounded
    down, or 0.0 if no k gives a positive lower end.
    """
    from flint import arb

    phi = factors[0]
    for f in factors[1:]:
        phi = f * phi
    n = phi.nrows()
    best = 0.0
    power = phi
    for k in range(1, powers + 1):
        low = abs(power.trace()).lower()
        if low > 0:
            bound = (low / n) ** (arb(1) / k)
            best = max(best, float(np.nextafter(float(bound.lower()), -np.inf)))
        power = power * phi
    return best


def _arb_matrix(enc: np.ndarray) -> Any:
    from flint import arb, arb_mat

    from lpvtool.numerics.intervals import mid_rad

    mid, rad = mid_rad(enc)
    return arb_mat(
        [
            [arb(float(m), float(r)) for m, r in zip(*row, strict=True)]
            for row in zip(mid, rad, strict=True)
        ]
    )


def prove_product(
    thetas: Sequence[dict[str, float]],
    steps: Sequence[int],
    enclosure: Callable[[dict[str, float]], Any],
) -> float:
    """A proven lower bound on ρ(Φ), Φ = Π A_cl(θ_j)^(k_j) (the first θ first), or 0.

    ``enclosure`` maps a θ to the interval enclosure of A_cl there.
    """
    from flint import ctx

    old = ctx.prec
    ctx.prec = 128
    try:
        factors = [
            _arb_matrix(enclosure(th)) ** int(k) for th, k in zip(thetas, steps, strict=True)
        ]
        return monodromy_lower_bound(factors)
    finally:
        ctx.prec = old


def rate_walk(
    model: LPVModel, a: np.ndarray, b: np.ndarray, rates: RateBox
) -> list[np.ndarray] | None:
    """The points strictly between θ_a and θ_b of the shortest equal-step walk within the rates.

    None when a bound forbids the direction, or the walk would take more than
    :data:`MAX_RAMP_STEPS` steps. A parameter without a bound moves in the same equal steps.
    """
    steps = 1
    for k, bound in enumerate(rates.bounds):
        d = float(b[k] - a[k])
        if bound is None or d == 0:
            continue
        lo, hi = _inward(bound)
        if (d > 0 and hi <= 0) or (d < 0 and lo >= 0):
            return None
        need = d / hi if d > 0 else d / lo
        steps = max(steps, int(np.ceil(need * (1 + 1e-9))))
    if steps > MAX_RAMP_STEPS:
        return None
    out = []
    for j in range(1, steps):
        p = admissible_point(model, a + (j / steps) * (b - a))
        if p is None:
            return None
        out.append(p)
    return out


def admissible_cycle(model: LPVModel, cycle: Sequence[np.ndarray], rates: RateBox) -> bool:
    """Each point in the declared box, each step (cyclic) within the per-step bounds, exactly."""
    declared = model.declared or tuple(zip(model.polytope.lower, model.polytope.upper, strict=True))
    box = [(Fraction(float(lo)), Fraction(float(hi))) for lo, hi in declared]
    pts = [[Fraction(float(v)) for v in p] for p in cycle]
    for p in pts:
        if any(not lo <= v <= hi for v, (lo, hi) in zip(p, box, strict=True)):
            return False
    for j, p in enumerate(pts):
        q = pts[(j + 1) % len(pts)]
        for k, bound in enumerate(rates.bounds):
            if bound is None:
                continue
            step = q[k] - p[k]
            lo, hi = _inward(bound)
            if not Fraction(lo) <= step <= Fraction(hi):
                return False
    return True


def _inward(bound: tuple[float, float]) -> tuple[float, float]:
    """The per-step bounds moved two ulps toward 0: inside the declared ones.

    The spec's rate bounds are rounded outward (what a certificate assumes); a refutation
    needs steps within the declared rates, so it is checked against floats that lie
    inside them whichever way the declared number was rounded (0 stays 0, exactly).
    """
    lo, hi = (float(v) for v in bound)
    for _ in range(2):
        lo, hi = float(np.nextafter(lo, 0.0)), float(np.nextafter(hi, 0.0))
    return lo, hi


#: Frozen points paired by the rate search: the box's corners first, then the least stable.
RATE_SEARCH_POINTS = 6
#: Hold lengths the rate search tries per point (a subset of :func:`dwell_steps`).
RATE_DWELLS = 10


def _product(mats: Sequence[np.ndarray], n: int) -> np.ndarray:
    out = np.eye(n)
    for M in mats:
        out = M @ out
    return out


def rate_walk_search(
    model: LPVModel,
    rates: RateBox,
    points: np.ndarray,
    closed_loop: Callable[[np.ndarray], np.ndarray],
    *,
    floor: float,
) -> tuple[list[np.ndarray], list[int], float, int] | None:
    """The per-step-rate-admissible periodic θ[k] with the largest float64 growth, or None.

    ``points`` (M, q) are the frozen θ to pair; ``closed_loop`` maps θ rows (M, q) to A_cl
    (M, n, n). Returns (the cycle's distinct θ in order, the steps each is held, ρ(Φ) in
    float64, the index of θ_b), its admissibility checked exactly (:func:`admissible_cycle`).
    """
    A = closed_loop(points)
    if not np.all(np.isfinite(A)):
        return None
    rho = np.abs(np.linalg.eigvals(A)).max(axis=1)
    if np.any(rho >= 1):
        return None  # a frozen point decides (a frozen θ respects every rate with 0 in it)
    lo, hi = points.min(axis=0), points.max(axis=0)
    corner = np.flatnonzero(np.all((points == lo) | (points == hi), axis=1))
    order = list(dict.fromkeys(int(i) for i in (*corner, *np.argsort(-rho))))
    cand = order[:RATE_SEARCH_POINTS]
    n = A.shape[1]
    best: tuple[float, list[np.ndarray], list[int], float, int] | None = None
    for ia, i in enumerate(cand):
        for j in cand[ia + 1 :]:
            there = rate_walk(model, points[i], points[j], rates)
            back = rate_walk(model, points[j], points[i], rates)
            if there is None or back is None:
                continue
            R_ab = _product(list(closed_loop(np.array(there))) if there else [], n)
            R_ba = _product(list(closed_loop(np.array(back))) if back else [], n)
            for ka in _thin(dwell_steps(A[i])):
                Pa = np.linalg.matrix_power(A[i], ka)
                for kb in _thin(dwell_steps(A[j])):
                    phi = R_ba @ np.linalg.matrix_power(A[j], kb) @ R_ab @ Pa
                    with np.errstate(all="ignore"):
                        r = float(np.max(np.abs(np.linalg.eigvals(phi))))
                    if not (np.isfinite(r) and r > 1 + floor):
                        continue
                    rate = np.log(r) / (ka + kb + len(there) + len(back))
                    if best is None or rate > best[0]:
                        cycle = [points[i], *there, points[j], *back]
                        steps = [ka, *([1] * len(there)), kb, *([1] * len(back))]
                        best = (float(rate), cycle, steps, r, 1 + len(there))
    if best is None:
        return None
    _, cycle, steps, r, ib = best
    # the cycle as it runs, a hold of k ≥ 2 steps twice (its zero step must be admissible)
    run = [p for p, k in zip(cycle, steps, strict=True) for _ in range(min(k, 2))]
    if not admissible_cycle(model, run, rates):
        return None
    return cycle, steps, r, ib


def _thin(dwells: list[int]) -> list[int]:
    """At most :data:`RATE_DWELLS` of the hold lengths, spread over their range."""
    if len(dwells) <= RATE_DWELLS:
        return dwells
    picks = np.unique(np.round(np.linspace(0, len(dwells) - 1, RATE_DWELLS)).astype(int))
    return [dwells[i] for i in picks]
