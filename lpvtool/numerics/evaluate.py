"""Numeric code from sympy expressions: the one lambdify-and-broadcast helper of lpvtool.

``sympy.lambdify`` prints every symbol by its name into Python source that runs
in the namespace of numpy (or math). A spec name that is also a name of that
namespace or of sympy's printer then silently takes its place: with a parameter
called ``e`` the code for ``exp(1)*e`` reads ``e*e``, and the plant is simulated
and designed wrongly. Here every symbol is first replaced by a fresh
:class:`sympy.Dummy`, whose printed name (``_Dummy_<n>``) is unique to it, so no
spec name ever reaches the generated code. Integers and rationals too large for
float64 arithmetic are written as float literals (``1e400`` → ``inf``), so that
evaluation gives a non-finite value, which callers report, rather than an
``OverflowError`` deep inside numpy.

Every module that turns expressions into numbers goes through
:func:`lambdify_safe` (one call, like ``sympy.lambdify``) or
:func:`entry_evaluator` (many points at once, constants broadcast).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

if TYPE_CHECKING:
    import sympy

__all__ = ["entry_evaluator", "lambdify_safe"]

# Integers and rationals whose numerator or denominator has more bits than this are
# printed as float literals: Python's int → float conversion overflows above 1024 bits.
_EXACT_BITS = 1000


def _float_literals(expr: sympy.Expr) -> sympy.Expr:
    """Replace the rationals that float64 cannot take exactly-then-round by float literals."""
    import sympy

    big = {
        r: sympy.Float(r, 20)
        for r in expr.atoms(sympy.Rational)
        if max(abs(int(r.p)).bit_length(), int(r.q).bit_length()) > _EXACT_BITS
    }
    return expr.xreplace(big) if big else expr


def lambdify_safe(
    symbols: Sequence[sympy.Symbol],
    expressions: sympy.Expr | Sequence[sympy.Expr],
    *,
    modules: Literal["numpy", "math"] | Sequence[Mapping[str, Callable[..., Any]] | str] = "numpy",
) -> Callable[..., Any]:
    """``sympy.lambdify(symbols, expressions, modules=modules)``, without name collisions.

    Parameters
    ----------
    symbols
        The arguments, in call order (θ_1 … θ_q, or t). Distinct symbols.
    expressions
        One expression, or a sequence of them (the function then returns a list).
    modules
        ``"numpy"`` for array arguments, ``"math"`` for fast scalar calls, or a list
        as for ``sympy.lambdify`` (e.g. ``[{"Heaviside": step}, "math"]``): only
        function names are looked up there, never a spec name.

    Returns
    -------
    Callable
        ``f(*values)``, called with one value per symbol, as ``sympy.lambdify``'s
        function. With numpy, an expression that does not depend on the
        arguments returns a scalar: see :func:`entry_evaluator` for broadcasting.

    Raises
    ------
    ValueError
        If ``symbols`` repeats a symbol, or an expression has a free symbol that
        is not among ``symbols`` (it would be looked up by name in the module).
    """
    import sympy

    args = list(symbols)
    if len(set(args)) != len(args):
        raise ValueError(f"lambdify_safe: repeated symbols in {[str(s) for s in args]}")
    single = isinstance(expressions, sympy.Basic)
    items = [expressions] if single else list(expressions)
    exprs = [_as_expr(e) for e in items]
    known = set(args)
    extra = {s for e in exprs for s in e.free_symbols} - known
    if extra:
        raise ValueError(
            "lambdify_safe: free symbols "
            + ", ".join(sorted(str(s) for s in extra))
            + " are not among the arguments"
        )
    fresh = [sympy.Dummy(f"p{i}") for i in range(len(args))]
    mapping = dict(zip(args, fresh, strict=True))
    renamed = [_float_literals(e.xreplace(mapping)) for e in exprs]
    body: sympy.Expr | list[sympy.Expr] = renamed[0] if single else renamed
    return sympy.lambdify(
        fresh, body, modules=modules if isinstance(modules, str) else list(modules)
    )


def _as_expr(value: object) -> sympy.Expr:
    """A sympy expression from a sympy object or a Python number; nothing else (no text)."""
    import sympy

    if isinstance(value, sympy.Basic):
        return value
    if isinstance(value, bool):
        raise TypeError("lambdify_safe takes sympy expressions or numbers, not booleans")
    if isinstance(value, int):
        return sympy.Integer(value)
    if isinstance(value, float):
        return sympy.Float(value)
    raise TypeError(f"lambdify_safe takes sympy expressions or numbers, not {type(value).__name__}")


def entry_evaluator(
    symbols: Sequence[sympy.Symbol], entries: Sequence[sympy.Expr]
) -> Callable[[np.ndarray], np.ndarray]:
    """Compile entries e_1 … e_k of θ into one vectorised function.

    Parameters
    ----------
    symbols
        θ_1 … θ_q, the columns of the points passed to the returned function.
    entries
        The k expressions (e.g. the entries of a matrix in row-major order).

    Returns
    -------
    Callable
        ``values = f(points)`` with points of shape (M, q) and values of shape
        (M, k), float64; constant entries are broadcast to every point. Floating
        point warnings are silenced: overflow and poles show as non-finite
        values, which the caller must check.
    """
    fn = lambdify_safe(symbols, list(entries), modules="numpy")
    k = len(entries)

    def evaluate(points: np.ndarray) -> np.ndarray:
        th = np.atleast_2d(np.asarray(points, dtype=float))
        m = th.shape[0]
        if k == 0:
            return np.zeros((m, 0))
        with np.errstate(all="ignore"):
            values = fn(*th.T)
            return np.stack(
                [np.broadcast_to(np.asarray(v, dtype=float), (m,)) for v in values], axis=-1
            )

    return evaluate
