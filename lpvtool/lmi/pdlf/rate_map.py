"""Rate bounds of scheduling coordinates ξ = f(θ), from the declared rate bounds of θ.

When the controller is scheduled on ξ (declared ``scheduling:`` variables, or the
fictitious parameters of ``--cover``, Remark 2.1.1), a parameter-dependent Lyapunov
function P(ξ) needs the rates of ξ, not of θ.  By the chain rule,

    ξ̇_k = Σ_j (∂f_k/∂θ_j)(θ) θ̇_j ∈ Σ_j D_kj · [θ̇_j,lower, θ̇_j,upper],      (R1)

with D_kj an interval enclosure of ∂f_k/∂θ_j over the whole θ box
(:func:`lpvtool.numerics.intervals.enclose`, outward rounded).  So the box of (R1) contains
every ξ̇ that an admissible θ(t) can produce, and the LMIs of Theorem 3.2 with
P(ξ), imposed at every vertex of that rate box, hold along every admissible
trajectory: the box is larger than the true set of rates (the coordinates' rates are
coupled through θ̇), which is conservative, never unsound.  A ξ_k that depends on a θ_j
without a rate bound is arbitrarily fast.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from lpvtool.errors import ModelError
from lpvtool.lmi.pdlf.types import RateBox

if TYPE_CHECKING:
    import sympy

__all__ = ["rates_through"]


def _down(x: object) -> float:
    value = float(x)  # type: ignore[arg-type]
    return float(np.nextafter(value, -np.inf))


def _up(x: object) -> float:
    value = float(x)  # type: ignore[arg-type]
    return float(np.nextafter(value, np.inf))


def rates_through(
    names: Sequence[str],
    expressions: Sequence[sympy.Expr],
    symbols: Sequence[sympy.Symbol],
    lower: Sequence[float] | np.ndarray,
    upper: Sequence[float] | np.ndarray,
    rates: RateBox,
) -> RateBox:
    """The rate box (R1) of ξ_k = ``expressions[k]`` (named ``names[k]``) over the θ box.

    Parameters
    ----------
    names
        The scheduling coordinates ξ, in the controller's order.
    expressions
        ξ_k as sympy expressions of the θ ``symbols``, or as exact values
        (:class:`lpvtool.numerics.exact.Exact`, python-flint): their derivatives are
        then exact (:mod:`lpvtool.numerics.exact_diff`) and their bounds exact rational
        interval arithmetic (:func:`lpvtool.numerics.boxes.exact_bounds`), no sympy.
    symbols
        The θ symbols (or names), in the order of ``rates.names``.
    lower, upper
        The θ box.
    rates
        The declared rate bounds of θ (None: arbitrarily fast).

    Returns
    -------
    RateBox
        Outward-rounded bounds of ξ̇, None where ξ_k depends on a θ without a bound.
    """
    from lpvtool.numerics.exact import Exact

    if all(isinstance(e, Exact) for e in expressions):
        names_theta = [str(s) for s in symbols]
        return _exact_rates(names, expressions, names_theta, lower, upper, rates)
    import sympy

    from lpvtool.numerics.boxes import IV, enclose

    box = {
        s: IV.mpf([float(lo), float(hi)]) for s, lo, hi in zip(symbols, lower, upper, strict=True)
    }
    bounds: list[tuple[float, float] | None] = []
    for expr in expressions:
        total = IV.mpf(0)
        free = False
        for s, b in zip(symbols, rates.bounds, strict=True):
            derivative = sympy.diff(expr, s)
            if derivative == 0:
                continue
            if b is None:
                free = True
                break
            try:
                slope = enclose(derivative, box)
            except ModelError:  # no interval bound of ∂f/∂θ: assume nothing about ξ̇_k
                free = True
                break
            total += slope * IV.mpf([float(b[0]), float(b[1])])
        if free:
            bounds.append(None)
            continue
        lo, hi = _down(total.a), _up(total.b)
        bounds.append((lo, hi) if math.isfinite(lo) and math.isfinite(hi) else None)
    return RateBox(tuple(names), tuple(bounds))


def _exact_rates(
    names: Sequence[str],
    expressions: Sequence[Any],
    theta: Sequence[str],
    lower: Sequence[float] | np.ndarray,
    upper: Sequence[float] | np.ndarray,
    rates: RateBox,
) -> RateBox:
    """(R1) on exact values: Σ_j [∂f_k/∂θ_j over the box] · [θ̇_j bounds], exactly, then outward."""
    from fractions import Fraction

    from lpvtool.numerics.boxes import exact_bounds, toward_zero
    from lpvtool.numerics.exact_diff import NoDerivative, derivative

    box = {n: (float(lo), float(hi)) for n, lo, hi in zip(theta, lower, upper, strict=True)}
    bounds: list[tuple[float, float] | None] = []
    for expr in expressions:
        lo_sum = hi_sum = Fraction(0)
        free = False
        for name, b in zip(theta, rates.bounds, strict=True):
            if name not in expr.free_parameters():
                continue
            try:
                d = derivative(expr, name)
            except NoDerivative:
                free = True
                break
            if d.num.is_zero():
                continue
            if b is None:
                free = True
                break
            try:
                s_lo, s_hi = exact_bounds(d, box)
            except ModelError:  # no interval bound of ∂f/∂θ: assume nothing about ξ̇_k
                free = True
                break
            r_lo, r_hi = Fraction(float(b[0])), Fraction(float(b[1]))
            products = (s_lo * r_lo, s_lo * r_hi, s_hi * r_lo, s_hi * r_hi)
            lo_sum, hi_sum = lo_sum + min(products), hi_sum + max(products)
        if free:
            bounds.append(None)
            continue
        lo, hi = _down(toward_zero(lo_sum)), _up(toward_zero(hi_sum))  # as mpmath's, then out
        bounds.append((lo, hi) if math.isfinite(lo) and math.isfinite(hi) else None)
    return RateBox(tuple(names), tuple(bounds))
