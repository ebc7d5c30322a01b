"""Scenario numbers and parameter signals θ(t) read without sympy (the loader's flint pass).

When the loader reads a spec on python-flint (:mod:`lpvtool.spec.load`), the scenarios'
expression strings are read here instead of by sympy:

* a number (``epsilon: 1e-3``) by :func:`lpvtool.spec.exact_expr.parse_exact`, with the
  constants' exact values; it must be rational (else :class:`NotExact`: the loader
  reads the spec with sympy);
* a signal's text is checked by the same parser (with ``step``, the Heaviside step
  with step(0) = 1), then evaluated in float64 on the loader's time grid by walking
  its syntax tree with numpy, to reject a θ(t) that is not finite. The walk follows
  the text as written, so a factored denominator is 0 where the text's is.

Any rejection here is raised as the loader's error and sends the loader to its sympy
pass, which gives the usual message. sympy's own forms of the signals (which
``simulate`` compiles) are built from the same texts when first used.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping, Sequence
from fractions import Fraction
from typing import Any

import numpy as np

from lpvtool.spec.expr import ExpressionError, _parse_tree, parse_expression
from lpvtool.spec.lazy import NotExact, sympy_may_fold

__all__ = [
    "LazySequence",
    "exact_number",
    "exact_signals",
    "signal_is_finite",
    "sympy_table",
]

_NUMPY: dict[str, Callable[[Any], Any]] = {
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "exp": np.exp,
    "log": np.log,
    "sqrt": np.sqrt,
    "abs": np.abs,
    "step": lambda x: np.where(x >= 0, 1.0, np.where(x < 0, 0.0, np.nan)),
}


def exact_number(reader: Any, text: str, path: str) -> float:
    """A scenario's number written as text, from the constants' exact values.

    ``reader`` is the scenario reader (its ``fail``, and ``ctx.constants.exact``).

    Raises
    ------
    SpecError
        As the sympy reading would (the loader then reads the spec with sympy).
    NotExact
        When the number is not rational.
    """
    from lpvtool.numerics import exact
    from lpvtool.spec.exact_expr import ExactNames, parse_exact

    if sympy_may_fold(text):
        raise NotExact(f"{text!r}: sympy may fold it")
    table = {k: exact.exact_number(q, ()) for k, q in reader.ctx.constants.exact.items()}
    try:
        q = parse_exact(text, ExactNames.of((), table)).rational()
    except ExpressionError as exc:
        raise reader.fail(f"in {text!r}: {exc}", path) from None
    if q is None:
        raise NotExact(f"{text!r} is not a rational number")
    return float(q)


def exact_signals(
    reader: Any, names: tuple[str, ...], value: Mapping[str, Any], path: str, t_final: float
) -> tuple[tuple[str, ...], Any, tuple[Any, ...]]:
    """The texts, (lazy) sympy expressions and exact values of a scenario's signals.

    Each text is checked and found finite on the grid the sympy reading uses; the sympy
    expressions are parsed from the same texts when first used. The exact values
    (:class:`~lpvtool.numerics.exact.Exact` over ``("t",)``) are what ``simulate``
    compiles (:mod:`lpvtool.numerics.exact_code`).

    Raises
    ------
    SpecError
        A text that is not a number or a valid, finite signal (the loader then reads
        the spec with sympy, for sympy's message).
    """
    constants = reader.ctx.constants.exact
    times = np.linspace(0.0, t_final, 2001)
    texts, values = [], []
    for n in names:
        raw, p = value[n], f"{path}.{n}"
        if isinstance(raw, bool) or not isinstance(raw, int | float | str):
            raise reader.fail(f"expected a number or an expression of t, found {raw!r}", p)
        text = str(raw)
        try:
            finite, exact_value = _finite_signal(text, constants, times)
        except ExpressionError as exc:
            raise reader.fail(f"in {text!r}: {exc}", p) from None
        if not finite:
            raise reader.fail(f"{n}(t) = {text!r} is not finite", p)
        texts.append(text)
        values.append(exact_value)

    def sympy_forms() -> tuple[Any, ...]:
        table = {**reader.constants, "t": sympy_table("T_SYMBOL")}
        functions = sympy_table("STEP_FUNCTIONS")
        return tuple(parse_expression(t, table, functions=functions) for t in texts)

    return tuple(texts), LazySequence(len(texts), sympy_forms), tuple(values)


def signal_is_finite(text: str, constants: Mapping[str, Fraction], times: np.ndarray) -> bool:
    """Whether θ(t) = ``text`` is a valid signal, finite at every time of ``times``.

    Raises
    ------
    ExpressionError
        When the text is not a valid expression of t (as the sympy reading).
    """
    return _finite_signal(text, constants, times)[0]


def _finite_signal(
    text: str, constants: Mapping[str, Fraction], times: np.ndarray
) -> tuple[bool, Any]:
    """:func:`signal_is_finite`, and the signal's exact value."""
    from lpvtool.numerics.exact import exact_number, exact_symbol
    from lpvtool.spec.exact_expr import ExactNames, parse_exact

    table = {k: exact_number(q, ("t",)) for k, q in constants.items()}
    table["t"] = exact_symbol("t", ("t",))
    value = parse_exact(text, ExactNames.of(("t",), table), extra_functions=("step",))
    atoms = _atoms_within(value)
    for i, a in enumerate(atoms):
        for b in atoms[i + 1 :]:
            if a.function == b.function and (a.argument == -b.argument):
                raise NotExact(f"{text!r}: sympy folds {a.name} and {b.name} into one")
    floats = {k: float(q) for k, q in constants.items()}
    tree, _, _ = _parse_tree(text)
    if _sympy_may_differ(tree.body) or sympy_may_fold(text):
        raise NotExact(f"{text!r}: sympy may evaluate part of it exactly")
    source = text.replace("\r", " ").replace("\n", " ").lstrip()
    tt = np.asarray(times, dtype=float)
    with np.errstate(all="ignore"):
        values = np.broadcast_to(_value(tree.body, source, floats, tt), tt.shape)
        return bool(np.all(np.isfinite(values))), value


def _atoms_within(value: Any) -> list[Any]:
    """The atoms a value uses, and those of their arguments (function atoms only)."""
    used = value.used()
    out = []
    for atom in value.atoms:
        if atom.name in used and atom.argument is not None:
            out.append(atom)
            out.extend(_atoms_within(atom.argument))
    return out


def _value(node: ast.expr, source: str, constants: Mapping[str, float], tt: np.ndarray) -> Any:
    """The float64 value of a checked expression node at the times ``tt`` (numpy).

    Every intermediate value must be finite, as in the sympy reading's scalar code
    (Python's math raises on a division by zero or an overflow, where numpy would go
    on with inf, and 1/inf is finite again): a value that is not is nan where it
    occurs, and stays so.
    """
    value = _node_value(node, source, constants, tt)
    return np.where(np.isfinite(value), value, np.nan)


def _node_value(node: ast.expr, source: str, constants: Mapping[str, float], tt: np.ndarray) -> Any:
    if isinstance(node, ast.Constant):
        segment = ast.get_source_segment(source, node) or repr(node.value)
        try:
            return float(Fraction(segment.replace("_", "")))
        except (ValueError, OverflowError):
            return float(node.value)  # type: ignore[arg-type]  # a number, checked
    if isinstance(node, ast.Name):
        if node.id == "t":
            return tt
        if node.id in constants:
            return constants[node.id]
        return math.pi  # the only other name parse_exact accepts
    if isinstance(node, ast.UnaryOp):
        operand = _value(node.operand, source, constants, tt)
        return -operand if isinstance(node.op, ast.USub) else operand
    if isinstance(node, ast.BinOp):
        left = np.asarray(_value(node.left, source, constants, tt), dtype=float)
        right = np.asarray(_value(node.right, source, constants, tt), dtype=float)
        if isinstance(node.op, ast.Add):
            return left + right
        if isinstance(node.op, ast.Sub):
            return left - right
        if isinstance(node.op, ast.Mult):
            return left * right
        if isinstance(node.op, ast.Div):
            return left / right
        return np.power(left, right)
    assert isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
    argument = np.asarray(_value(node.args[0], source, constants, tt), dtype=float)
    return _NUMPY[node.func.id](argument)


def _names(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def _irrational(node: ast.AST) -> bool:
    """Whether a t-free subtree may be irrational: pi, a call, or a non-integer power."""
    return "pi" in _names(node) or any(
        isinstance(n, ast.Call) or (isinstance(n, ast.BinOp) and isinstance(n.op, ast.Pow))
        for n in ast.walk(node)
    )


def _integer_literal(node: ast.AST) -> bool:
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        node = node.operand
    return isinstance(node, ast.Constant) and isinstance(node.value, int)


def _sympy_may_differ(tree: ast.AST) -> bool:
    """Whether sympy may evaluate part of a signal exactly where float64 does not.

    sympy evaluates a function of a number (``sin(pi)`` is 0, ``sqrt(2)**2`` is 2) and
    moves multiples of pi out of a trigonometric argument (``cos(t + pi/2)`` is
    ``-sin(t)``, ``tan(t + pi/2)`` is ``-1/tan(t)``), which can put a division by an
    exact 0 where float64 has a tiny number; the flint pass leaves such a signal to the
    sympy reading.
    """
    for sub in ast.walk(tree):
        if isinstance(sub, ast.Call) and sub.args:
            arg = sub.args[0]
            if "t" not in _names(arg) and _irrational(arg):
                return True
            if isinstance(sub.func, ast.Name) and sub.func.id in ("sin", "cos", "tan"):
                for n in ast.walk(arg):
                    if isinstance(n, ast.BinOp) and isinstance(n.op, ast.Add | ast.Sub):
                        for side in (n.left, n.right):
                            if "t" not in _names(side) and "pi" in _names(side):
                                return True
        if isinstance(sub, ast.BinOp) and isinstance(sub.op, ast.Pow):
            if "t" not in _names(sub.left) and (
                _irrational(sub.left) or not _integer_literal(sub.right)
            ):
                return True
    return False


def _step(argument: Any) -> Any:
    """Heaviside step with step(0) = 1, so ``15 - 2*step(t - 0.005)`` is 13 from t = 0.005 on."""
    import sympy

    return sympy.Heaviside(argument, 1)


_SYMPY_TABLES: dict[str, Any] = {}


def sympy_table(name: str) -> Any:
    """A sympy object of the scenarios, made on first use.

    ``T_SYMBOL`` (time t, real) or ``STEP_FUNCTIONS`` (the spec's functions and ``step``).
    """
    if not _SYMPY_TABLES:
        import sympy

        from lpvtool.spec.expr import DEFAULT_FUNCTIONS

        _SYMPY_TABLES["T_SYMBOL"] = sympy.Symbol("t", real=True)
        _SYMPY_TABLES["STEP_FUNCTIONS"] = {**DEFAULT_FUNCTIONS, "step": _step}
    return _SYMPY_TABLES[name]


class LazySequence(Sequence[Any]):
    """A tuple built on first access (the signals' sympy expressions)."""

    def __init__(self, size: int, build: Callable[[], Sequence[Any]]) -> None:
        self._size = size
        self._build: Callable[[], Sequence[Any]] | None = build
        self._items: tuple[Any, ...] | None = None

    def _data(self) -> tuple[Any, ...]:
        if self._items is None:
            assert self._build is not None
            self._items = tuple(self._build())
            self._build = None
        return self._items

    def __getitem__(self, index: Any) -> Any:
        return self._data()[index]

    def __iter__(self) -> Any:
        return iter(self._data())

    def __len__(self) -> int:
        return self._size

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Sequence):
            return tuple(self._data()) == tuple(other)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self._data())

    def __reduce__(self) -> tuple[Any, ...]:
        return (tuple, (self._data(),))
