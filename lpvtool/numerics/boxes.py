"""Inf-sup interval enclosures of sympy expressions over wide boxes (mpmath's ``iv``).

Used where an expression is bounded over the whole parameter box, not at a point:
the fictitious parameters' bounds (:mod:`lpvtool.plant.cover`) and the rates through
them (:mod:`lpvtool.lmi.pdlf.rate_map`).  Both work on sympy expressions, and sympy
brings mpmath, so mpmath is imported only when one of them runs (never by a check
that needs neither).

Why not arb balls (:mod:`lpvtool.numerics.intervals`) here: a ball's radius carries a
30-bit mantissa, so the ball of a wide range [lo, hi] overshoots each end by about
2⁻³⁰ (hi − lo).  That is still rigorous, but it moves the reported bounds of a
fictitious parameter (1/R over R ∈ [0.1, 3] gives 10.0000003, not 10.000000000000002)
and every number computed from them.  mpmath's intervals hold both endpoints at
170 bits and round each operation outward, so the box is exact and the bounds tight.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import cache
from typing import TYPE_CHECKING, Any

from lpvtool.errors import ModelError

if TYPE_CHECKING:
    import sympy

__all__ = ["IV", "enclose", "enclose_over_box"]

_PREC = 170


@cache
def _iv() -> Any:
    import mpmath

    ctx = mpmath.iv.__class__()  # a private context: no global mpmath setting changes
    ctx.prec = _PREC
    return ctx


class _LazyContext:
    """mpmath's interval context, imported on first use (``IV.mpf([lo, hi])``, ``IV.sqrt`` …)."""

    def __getattr__(self, name: str) -> Any:
        return getattr(_iv(), name)


#: The 170-bit inf-sup interval context (mpmath's ``iv``, private), imported lazily.
IV = _LazyContext()


def enclose_over_box(expr: sympy.Expr, box: Mapping[sympy.Symbol, Any]) -> Any:
    """Enclose a sympy expression over a box of intervals (no eval, no sympify)."""
    import sympy

    iv = _iv()
    if expr in box:
        return box[expr]
    if expr.is_Integer or expr.is_Rational:
        p, q = sympy.fraction(expr)
        return iv.mpf(int(p)) / iv.mpf(int(q))
    if expr.is_Float:
        p, q = sympy.Rational(expr).as_numer_denom()  # the Float's exact binary value
        return iv.mpf(int(p)) / iv.mpf(int(q))
    if expr == sympy.pi:
        return iv.pi
    if expr == sympy.E:
        return iv.e
    if expr.is_Add or expr.is_Mul:
        result = iv.mpf(0) if expr.is_Add else iv.mpf(1)
        for a in expr.args:
            v = enclose_over_box(a, box)
            result = result + v if expr.is_Add else result * v
        return result
    if expr.is_Pow:
        base, exp = expr.args
        b = enclose_over_box(base, box)
        if exp.is_Integer:
            return b ** int(exp)
        if exp == sympy.Rational(1, 2):
            return iv.sqrt(b)
        if exp.is_number:
            return iv.exp(enclose_over_box(exp, box) * iv.log(b))
        raise ModelError(f"cannot bound {expr}: a symbolic exponent")
    funcs = {
        sympy.sin: iv.sin,
        sympy.cos: iv.cos,
        sympy.tan: iv.tan,
        sympy.exp: iv.exp,
        sympy.log: iv.log,
        sympy.Abs: abs,
    }
    for f, g in funcs.items():
        if isinstance(expr, f):
            return g(enclose_over_box(expr.args[0], box))
    raise ModelError(f"cannot bound {expr} with interval arithmetic")


#: The name the callers use (the same function).
enclose = enclose_over_box
