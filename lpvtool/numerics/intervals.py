"""Rigorous interval enclosures (python-flint's arb balls) for data and certificates.

Two uses:

- bounds of fictitious parameters over the box (:mod:`lpvtool.plant.cover`);
- verification: the vertex matrices, the closed-loop terms G_ij = A_i − B_i K_j
  and the LMI matrices F(Q) are enclosed, so that neither the evaluation of the
  spec's expressions in float64 nor the subtraction A_i − B_i K_j can flip a sign
  unnoticed.

An enclosure is an arb ball ``[m ± r]`` (python-flint, :class:`flint.arb`), held in
numpy object arrays.  Why arb, and why it is rigorous:

- every arb operation (``+ − × /``, integer powers, sqrt, exp, log, sin, cos, tan,
  abs) returns a ball that contains the exact result for every real point of its
  operands' balls: arb rounds the midpoint to the working precision and adds the
  rounding error, and the propagated error, to the radius, whose own arithmetic
  rounds up (Johansson, "Arb: efficient arbitrary-precision midpoint-radius
  interval arithmetic", IEEE Trans. Computers 66 (2017) 1281–1292).  A result that
  cannot be bounded (a division by a ball containing 0, the log or sqrt of a ball
  reaching below 0) is not finite, and :func:`mid_rad` turns it into an infinite
  radius, so nothing is proven from it;
- floats and integers become exact balls (radius 0); a rational is divided at the
  working precision, outward;
- comparisons of balls (``x > 0``) are true only when they hold for every point of
  the ball, so a sign is never taken from a ball that straddles 0.

The working precision decides only how tight the balls are, never whether they are
enclosures.  The functions here compute at :data:`PREC` = 170 bits (as the mpmath
intervals they replace, which cost over a second of the buck check and 80 ms of
imports) inside ``flint.ctx.workprec``, so no global flint setting changes;
arithmetic that callers do on the balls directly runs at flint's current precision
(at least 53 bits): still rigorous, at worst a few ulps wider.  Callers that combine
many balls wrap the work in :func:`working_precision`.

The float64 interface to :mod:`lpvtool.numerics.interval64` is :func:`mid_rad`:
float midpoints and float radii rounded up, so |x − mid| ≤ rad for every x a ball
holds.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Iterable, Mapping
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import flint
import numpy as np

from lpvtool.errors import ModelError
from lpvtool.numerics.precision import PREC, working_precision

if TYPE_CHECKING:
    import sympy

__all__ = [
    "IV",
    "IV_OPS",
    "PREC",
    "enclose",
    "enclose_matrix",
    "enclose_matrix_at",
    "from_arb",
    "from_fraction",
    "interval",
    "is_interval",
    "lower",
    "mid_rad",
    "to_interval",
    "upper",
    "working_precision",
]

_ARB = flint.arb


def is_interval(x: Any) -> bool:
    """Whether x is an enclosure of this module (an arb ball)."""
    return isinstance(x, _ARB)


def to_interval(x: Any) -> Any:
    """A number (or ball) as a ball: a float or integer exactly, a rational outward."""
    if isinstance(x, _ARB):
        return x
    if isinstance(x, (int, np.integer)):
        return _ARB(int(x))
    if isinstance(x, Fraction):
        return from_fraction(x)
    return _ARB(float(x))  # exact: a float64 is a binary number


def from_fraction(value: Any) -> Any:
    """The ball of an exact rational (a Fraction, or anything with numerator/denominator)."""
    with working_precision():
        return _ARB(int(value.numerator)) / _ARB(int(value.denominator))


def from_arb(ball: Any) -> Any:
    """An arb ball (python-flint) as an enclosure of this module: the ball itself."""
    return ball


def interval(lo: Any, hi: Any) -> Any:
    """A ball containing every real in [lo, hi] (the bounds' balls included)."""
    a, b = to_interval(lo), to_interval(hi)
    with working_precision():
        return a.union(b)


def lower(x: Any) -> float:
    """A float ≤ every point of the ball (−inf if it is not finite)."""
    return _bounds(x)[0]


def upper(x: Any) -> float:
    """A float ≥ every point of the ball (+inf if it is not finite)."""
    return _bounds(x)[1]


def _bounds(x: Any) -> tuple[float, float]:
    from lpvtool.numerics.exact import arb_to_floats

    lo, hi = arb_to_floats(to_interval(x))
    # arb_to_floats clips a finite bound beyond float64 to ±max; here that is ±inf
    return (-math.inf if lo == -_MAX else lo), (math.inf if hi == _MAX else hi)


_MAX = float(np.finfo(float).max)


class _ArbContext:
    """The interval constructors and functions the enclosures use, on arb at :data:`PREC`.

    ``mpf(x)`` is a number's ball (:func:`to_interval`) or, for a pair ``[lo, hi]``, the
    ball of that range (:func:`interval`); the functions are arb's, at :data:`PREC` bits.
    """

    prec = PREC

    @staticmethod
    def mpf(x: Any) -> Any:
        if isinstance(x, (list, tuple)):
            lo, hi = x
            return interval(lo, hi)
        return to_interval(x)

    @staticmethod
    def _call(f: Callable[[Any], Any], x: Any) -> Any:
        with working_precision():
            return f(to_interval(x))

    def sqrt(self, x: Any) -> Any:
        return self._call(lambda b: b.sqrt(), x)

    def sin(self, x: Any) -> Any:
        return self._call(lambda b: b.sin(), x)

    def cos(self, x: Any) -> Any:
        return self._call(lambda b: b.cos(), x)

    def tan(self, x: Any) -> Any:
        return self._call(lambda b: b.tan(), x)

    def exp(self, x: Any) -> Any:
        return self._call(lambda b: b.exp(), x)

    def log(self, x: Any) -> Any:
        return self._call(lambda b: b.log(), x)

    @property
    def pi(self) -> Any:
        with working_precision():
            return _ARB.pi()

    @property
    def e(self) -> Any:
        with working_precision():
            return _ARB(1).exp()


#: The interval context (arb balls at 170 bits).
IV = _ArbContext()


def enclose(expr: sympy.Expr, box: Mapping[sympy.Symbol, Any]) -> Any:
    """Enclose a sympy expression over a box of balls (no eval, no sympify)."""
    with working_precision():
        return _enclose(expr, box)


def _enclose(expr: sympy.Expr, box: Mapping[sympy.Symbol, Any]) -> Any:
    import sympy

    if expr in box:
        return box[expr]
    if expr.is_Integer or expr.is_Rational:
        p, q = sympy.fraction(expr)
        return _ARB(int(p)) / _ARB(int(q))
    if expr.is_Float:
        p, q = sympy.Rational(expr).as_numer_denom()  # the Float's exact binary value
        return _ARB(int(p)) / _ARB(int(q))
    if expr == sympy.pi:
        return _ARB.pi()
    if expr == sympy.E:
        return _ARB(1).exp()
    if expr.is_Add or expr.is_Mul:
        return _fold(bool(expr.is_Add), (_enclose(a, box) for a in expr.args))
    if expr.is_Pow:
        base, exp = expr.args
        b = _enclose(base, box)
        if exp.is_Integer:
            k = int(exp)
            return b**k if k >= 0 else _ARB(1) / b ** (-k)
        if exp == sympy.Rational(1, 2):
            return b.sqrt()
        if exp.is_number:
            return (_enclose(exp, box) * b.log()).exp()
        raise ModelError(f"cannot bound {expr}: a symbolic exponent")
    funcs: dict[Any, Callable[[Any], Any]] = {
        sympy.sin: lambda x: x.sin(),
        sympy.cos: lambda x: x.cos(),
        sympy.tan: lambda x: x.tan(),
        sympy.exp: lambda x: x.exp(),
        sympy.log: lambda x: x.log(),
        sympy.Abs: abs,
    }
    for f, g in funcs.items():
        if isinstance(expr, f):
            return g(_enclose(expr.args[0], box))
    raise ModelError(f"cannot bound {expr} with interval arithmetic")


def enclose_matrix(
    matrix: sympy.MatrixBase, symbols: tuple[sympy.Symbol, ...], theta: np.ndarray
) -> np.ndarray:
    """Object array of balls enclosing matrix(θ) at one point θ (floats, exact)."""
    box = {s: _ARB(float(v)) for s, v in zip(symbols, theta, strict=True)}
    rows, cols = matrix.shape
    out = np.empty((rows, cols), dtype=object)
    for i in range(rows):
        for j in range(cols):
            out[i, j] = enclose(matrix[i, j], box)
    return out


Plan = Callable[[Mapping[Any, Any]], Any]  # box: sympy symbol → ball


def _fold(add: bool, values: Iterable[Any]) -> Any:
    """Σ (``add``) or Π of balls, left to right from 0 or 1: one rule for both evaluations."""
    result, op = (_ARB(0), operator.add) if add else (_ARB(1), operator.mul)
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
        value = _enclose(expr, {})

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
            return _enclose(e, box)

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
    out = []
    with working_precision():
        plans = [[_compile(matrix[i, j], syms, memo) for j in range(cols)] for i in range(rows)]
        for theta in np.atleast_2d(np.asarray(thetas, dtype=float)):
            box = {s: _ARB(float(v)) for s, v in zip(symbols, theta, strict=True)}
            m = np.empty((rows, cols), dtype=object)
            for i in range(rows):
                for j in range(cols):
                    m[i, j] = plans[i][j](box)
            out.append(m)
    return out


def _mid_rad_one(x: Any) -> tuple[float, float]:
    """Float midpoint m and radius r of one ball with |x − m| ≤ r for every x in it.

    m is the ball's midpoint converted to float64; the distance ball x − m is computed
    in arb (outward), its upper bound of |x − m| is an exact binary number, converted to
    float and moved up one ulp (an upper bound whatever the conversion's rounding).  A
    ball that is exactly a float gives r = 0.  A ball that is not finite, or whose
    midpoint is beyond float64, gives r = inf.
    """
    if not isinstance(x, _ARB):
        x = to_interval(x)
    if not x.is_finite():
        return 0.0, math.inf
    m = float(x.mid())
    if not math.isfinite(m):
        return m, math.inf
    d = (x - _ARB(m)).abs_upper()
    if d.is_zero():
        return m, 0.0
    return m, math.nextafter(float(d), math.inf)


def mid_rad(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Float midpoints and rigorous float radii: |F_true − mid| ≤ rad entrywise."""
    F = np.asarray(F, dtype=object)
    mid = np.empty(F.shape, dtype=float)
    rad = np.empty(F.shape, dtype=float)
    with working_precision():
        for idx, x in np.ndenumerate(F):
            mid[idx], rad[idx] = _mid_rad_one(x)
    return mid, rad


class _IvOps:
    """The primitives of :mod:`lpvtool.lmi.families` on object arrays of balls."""

    @staticmethod
    def const(x: Any) -> Any:
        arr = np.asarray(x, dtype=object)
        if not arr.size:
            return arr
        out = np.empty(arr.shape, dtype=object)
        for idx, v in np.ndenumerate(arr):
            out[idx] = to_interval(v)
        return out

    @staticmethod
    def mm(a: Any, b: Any) -> Any:
        with working_precision():
            return np.dot(a, b)

    @staticmethod
    def block(rows: Any) -> Any:
        return np.block(rows)


IV_OPS = _IvOps()
