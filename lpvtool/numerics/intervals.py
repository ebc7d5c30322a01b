"""Rigorous interval enclosures (mpmath's ``iv``) for data and certificates.

Two uses:

- bounds of fictitious parameters over the box (:mod:`lpvtool.plant.cover`);
- verification: the vertex matrices, the closed-loop terms G_ij = A_i − B_i K_j
  and the LMI matrices F(Q) are enclosed in intervals, so that neither the
  evaluation of the spec's expressions in float64 nor the subtraction
  A_i − B_i K_j can flip a sign unnoticed.

A private interval context at 170 bits is used, so no global mpmath setting
changes.  Enclosures are rigorous at any precision; the precision only decides
how tight they are.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Iterable, Mapping
from typing import TYPE_CHECKING, Any

import mpmath
import numpy as np
from mpmath.libmp import finf, fnan, fninf, from_float, mpf_add, mpf_shift, mpf_sub, to_float

from lpvtool.errors import ModelError

if TYPE_CHECKING:
    import sympy

__all__ = [
    "IV",
    "IV_OPS",
    "enclose",
    "enclose_matrix",
    "enclose_matrix_at",
    "from_arb",
    "from_fraction",
    "mid_rad",
    "to_interval",
]

_PREC = 170
_SPECIAL = (finf, fninf, fnan)
#: A private interval context (170 bits ≈ 51 digits).
IV = mpmath.iv.__class__()
IV.prec = _PREC


def to_interval(x: Any) -> Any:
    """A float (or interval) as an interval; a float is exact."""
    if isinstance(x, IV.mpf):
        return x
    return IV.mpf(float(x))


def from_fraction(value: Any) -> Any:
    """The interval of an exact rational (a Fraction, or anything with numerator/denominator)."""
    return IV.mpf(int(value.numerator)) / IV.mpf(int(value.denominator))


def from_arb(ball: Any) -> Any:
    """The interval of an arb ball (python-flint): [mid − rad, mid + rad], rounded outward."""
    if not ball.is_finite():
        return IV.mpf([-mpmath.inf, mpmath.inf])
    m_man, m_exp = ball.mid().man_exp()
    r_man, r_exp = ball.rad().man_exp()
    # Interval operations throughout (mpmath.mpf would round to its global 53 bits).
    two = IV.mpf(2)
    mid = IV.mpf(int(m_man)) * two ** int(m_exp)
    rad = IV.mpf(int(r_man)) * two ** int(r_exp)
    return mid + rad * IV.mpf([-1, 1])


def enclose(expr: sympy.Expr, box: Mapping[sympy.Symbol, Any]) -> Any:
    """Enclose a sympy expression over a box of intervals (no eval, no sympify)."""
    import sympy

    if expr in box:
        return box[expr]
    if expr.is_Integer or expr.is_Rational:
        p, q = sympy.fraction(expr)
        return IV.mpf(int(p)) / IV.mpf(int(q))
    if expr.is_Float:
        p, q = sympy.Rational(expr).as_numer_denom()  # the Float's exact binary value
        return IV.mpf(int(p)) / IV.mpf(int(q))
    if expr == sympy.pi:
        return IV.pi
    if expr == sympy.E:
        return IV.e
    if expr.is_Add or expr.is_Mul:
        return _fold(bool(expr.is_Add), (enclose(a, box) for a in expr.args))
    if expr.is_Pow:
        base, exp = expr.args
        b = enclose(base, box)
        if exp.is_Integer:
            return b ** int(exp)
        if exp == sympy.Rational(1, 2):
            return IV.sqrt(b)
        if exp.is_number:
            return IV.exp(enclose(exp, box) * IV.log(b))
        raise ModelError(f"cannot bound {expr}: a symbolic exponent")
    funcs: dict[Any, Callable[[Any], Any]] = {
        sympy.sin: IV.sin,
        sympy.cos: IV.cos,
        sympy.tan: IV.tan,
        sympy.exp: IV.exp,
        sympy.log: IV.log,
        sympy.Abs: abs,
    }
    for f, g in funcs.items():
        if isinstance(expr, f):
            return g(enclose(expr.args[0], box))
    raise ModelError(f"cannot bound {expr} with interval arithmetic")


def enclose_matrix(
    matrix: sympy.MatrixBase, symbols: tuple[sympy.Symbol, ...], theta: np.ndarray
) -> np.ndarray:
    """Object array of intervals enclosing matrix(θ) at one point θ (floats, exact)."""
    box = {s: IV.mpf(float(v)) for s, v in zip(symbols, theta, strict=True)}
    rows, cols = matrix.shape
    out = np.empty((rows, cols), dtype=object)
    for i in range(rows):
        for j in range(cols):
            out[i, j] = enclose(matrix[i, j], box)
    return out


Plan = Callable[[Mapping[Any, Any]], Any]  # box: sympy symbol → interval


def _fold(add: bool, values: Iterable[Any]) -> Any:
    """Σ (``add``) or Π of intervals, left to right from 0 or 1: one rule for both evaluations."""
    result, op = (IV.mpf(0), operator.add) if add else (IV.mpf(1), operator.mul)
    for value in values:
        result = op(result, value)
    return result


def _compile(expr: sympy.Expr, symbols: frozenset[sympy.Symbol], memo: dict[Any, Plan]) -> Plan:
    """The evaluation of :func:`enclose` as a closure tree, constants enclosed once.

    Each node does exactly what :func:`enclose` does for it, so the enclosures are the
    same; a subexpression free of the box's symbols is enclosed at compile time.
    """
    if expr in memo:
        return memo[expr]
    plan: Plan
    if expr in symbols:

        def plan(box: Mapping[sympy.Symbol, Any], s: sympy.Symbol = expr) -> Any:
            return box[s]

    elif not (expr.free_symbols & symbols):
        value = enclose(expr, {})

        def plan(box: Mapping[sympy.Symbol, Any], v: Any = value) -> Any:
            return v

    elif expr.is_Add or expr.is_Mul:
        parts = [_compile(a, symbols, memo) for a in expr.args]

        def plan(
            box: Mapping[sympy.Symbol, Any], parts: list[Plan] = parts, add: bool = expr.is_Add
        ) -> Any:
            return _fold(add, (f(box) for f in parts))

    else:  # powers and functions of θ: the general rule, at each point

        def plan(box: Mapping[sympy.Symbol, Any], e: sympy.Expr = expr) -> Any:
            return enclose(e, box)

    memo[expr] = plan
    return plan


def enclose_matrix_at(
    matrix: sympy.MatrixBase, symbols: tuple[sympy.Symbol, ...], thetas: np.ndarray
) -> list[np.ndarray]:
    """:func:`enclose_matrix` at many points θ (rows of ``thetas``): the same enclosures.

    Each entry is compiled once; entries and subexpressions free of θ are enclosed
    once for all points.
    """
    syms = frozenset(symbols)
    memo: dict[Any, Plan] = {}
    rows, cols = matrix.shape
    plans = [[_compile(matrix[i, j], syms, memo) for j in range(cols)] for i in range(rows)]
    out = []
    for theta in np.atleast_2d(np.asarray(thetas, dtype=float)):
        box = {s: IV.mpf(float(v)) for s, v in zip(symbols, theta, strict=True)}
        m = np.empty((rows, cols), dtype=object)
        for i in range(rows):
            for j in range(cols):
                m[i, j] = plans[i][j](box)
        out.append(m)
    return out


def _mid_rad_one(x: Any) -> tuple[float, float]:
    """Midpoint and radius of one interval, on mpmath's binary endpoints (fast path).

    The midpoint is the 170-bit midpoint rounded toward zero; the radius the larger of
    hi − m and m − lo, rounded up at 170 bits, converted toward zero and then moved up
    one ulp: an upper bound of the exact distance.
    """
    a, b = x._mpi_
    if a in _SPECIAL or b in _SPECIAL:
        lo, hi = to_float(a, rnd="f"), to_float(b, rnd="c")
        finite = [v for v in (lo, hi) if math.isfinite(v)]
        return (finite[0] if finite else 0.0), math.inf
    m = to_float(mpf_shift(mpf_add(a, b, _PREC, "f"), -1), rnd="d")
    if not math.isfinite(m):
        return m, math.inf
    mf = from_float(m)
    if a == mf and b == mf:  # a float, exactly
        return m, 0.0
    over = max(
        to_float(mpf_sub(b, mf, _PREC, "c"), rnd="d"), to_float(mpf_sub(mf, a, _PREC, "c"), rnd="d")
    )
    return m, math.nextafter(max(over, 0.0), math.inf)


def mid_rad(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Float midpoints and rigorous float radii: |F_true − mid| ≤ rad entrywise."""
    mid = np.empty(F.shape, dtype=float)
    rad = np.empty(F.shape, dtype=float)
    for idx, x in np.ndenumerate(F):
        mid[idx], rad[idx] = _mid_rad_one(to_interval(x))
    return mid, rad


class _IvOps:
    """The primitives of :mod:`lpvtool.lmi.families` on object arrays of intervals."""

    @staticmethod
    def const(x: Any) -> Any:
        arr = np.asarray(x, dtype=object)
        return np.vectorize(to_interval, otypes=[object])(arr) if arr.size else arr

    @staticmethod
    def mm(a: Any, b: Any) -> Any:
        return np.dot(a, b)

    @staticmethod
    def block(rows: Any) -> Any:
        return np.block(rows)


IV_OPS = _IvOps()
