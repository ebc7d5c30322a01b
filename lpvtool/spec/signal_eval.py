"""Scenario numbers and parameter signals θ(t) read without sympy (the loader's flint pass).

When the loader reads a spec on python-flint (:mod:`lpvtool.spec.load`), the scenarios'
expression strings are read here instead of by sympy:

* a number (``epsilon: 1e-3``) by :func:`lpvtool.spec.exact_expr.parse_exact`, with the
  constants' exact values (an irrational one, ``pi/1000``, is rounded to the nearest
  float of its arb ball, as sympy's ``float``);
* a signal's text is checked by the same parser (with ``step``, the Heaviside step
  with step(0) = 1), then evaluated in float64 on the loader's time grid (2001 times on
  [0, t_final]) twice: by the float function of its exact value, which ``simulate``
  runs (:mod:`lpvtool.numerics.exact_code`), and by walking its syntax tree *as
  written* with numpy, so that a factored denominator is 0 where the text's is. A
  signal not finite in either at a time of the grid is refused, with sympy's message
  (the first such time, then the first such parameter).

sympy folds a few texts that the exact layer keeps (``(t - 1)/(t - 1)`` is 1 to sympy,
the text is 0/0 at t = 1; ``1/cos(t + pi/2)`` is ``-1/sin(t)``, infinite at 0, to
sympy, about 1.6e16 in float64): the first is refused here where sympy accepts it, the
second accepted where sympy refuses it (docs/flint-model-layer.md). sympy's own forms
of the signals are built from the same texts only when first asked for.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable, Mapping, Sequence
from fractions import Fraction
from typing import Any

import numpy as np

from lpvtool.spec.expr import ExpressionError, _parse_tree, parse_expression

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


def _constant_table(constants: Mapping[str, Any], parameters: tuple[str, ...]) -> dict[str, Any]:
    """The constants (Fractions or θ-free Exact values) as exact values over ``parameters``."""
    from lpvtool.numerics.exact import Exact, exact_number
    from lpvtool.spec.exact_real import rebase

    return {
        k: rebase(v, parameters) if isinstance(v, Exact) else exact_number(Fraction(v), parameters)
        for k, v in constants.items()
    }


def _float_of(value: Any) -> float:
    """A constant's float: a Fraction's, or the nearest float of an irrational's ball."""
    from lpvtool.numerics.exact import Exact
    from lpvtool.spec.exact_real import as_number

    return float(as_number(value) if isinstance(value, Exact) else value)


def exact_number(reader: Any, text: str, path: str) -> float:
    """A scenario's number written as text, from the constants' exact values.

    ``reader`` is the scenario reader (its ``fail``, and ``ctx.constants.exact``).

    Raises
    ------
    SpecError
        As the sympy reading would.
    """
    from lpvtool.spec.exact_expr import ExactNames, parse_exact

    table = _constant_table(reader.ctx.constants.exact, ())
    try:
        value = parse_exact(text, ExactNames.of((), table))
    except ExpressionError as exc:
        raise reader.fail(f"in {text!r}: {exc}", path) from None
    return _float_of(value)


def exact_signals(
    reader: Any, names: tuple[str, ...], value: Mapping[str, Any], path: str, t_final: float
) -> tuple[tuple[str, ...], Any, tuple[Any, ...]]:
    """The texts, (lazy) sympy expressions and exact values of a scenario's signals.

    Each text is checked, then found finite on the grid the sympy reading uses (see the
    module note); the sympy expressions are parsed from the same texts when first used.
    The exact values (:class:`~lpvtool.numerics.exact.Exact` over ``("t",)``) are what
    ``simulate`` compiles (:mod:`lpvtool.numerics.exact_code`).

    Raises
    ------
    SpecError
        A text that is not a number or a valid, finite signal (sympy's messages).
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
            values.append(_signal_value(text, constants))
        except ExpressionError as exc:
            raise reader.fail(f"in {text!r}: {exc}", p) from None
        texts.append(text)
    bad = _first_nonfinite_once(texts, values, constants, times)
    if bad is not None:
        t_bad, j = bad
        raise reader.fail(
            f"{names[j]}(t) = {texts[j]!r} is not finite at t = {t_bad:g}", f"{path}.{names[j]}"
        )

    def sympy_forms() -> tuple[Any, ...]:
        table = {**reader.constants, "t": sympy_table("T_SYMBOL")}
        functions = sympy_table("STEP_FUNCTIONS")
        return tuple(parse_expression(t, table, functions=functions) for t in texts)

    return tuple(texts), LazySequence(len(texts), sympy_forms), tuple(values)


def signal_is_finite(text: str, constants: Mapping[str, Any], times: np.ndarray) -> bool:
    """Whether θ(t) = ``text`` is a valid signal, finite at every time of ``times``.

    ``constants`` maps names to Fractions or θ-free exact values.

    Raises
    ------
    ExpressionError
        When the text is not a valid expression of t (as the sympy reading).
    """
    value = _signal_value(text, constants)
    return _first_nonfinite([text], [value], constants, times) is None


def _signal_value(text: str, constants: Mapping[str, Any]) -> Any:
    """The exact value of a signal's text over ``("t",)``."""
    from lpvtool.numerics.exact import exact_symbol
    from lpvtool.spec.exact_expr import ExactNames, parse_exact

    table = _constant_table(constants, ("t",))
    table["t"] = exact_symbol("t", ("t",))
    return parse_exact(text, ExactNames.of(("t",), table), extra_functions=("step",))


#: The last scenarios' answers: a spec's scenarios often share their signals (a YAML
#: anchor), and the same texts over the same constants and times have the same values.
#: Each entry keeps its constants alive, so an ``id`` names one mapping while it is here.
_CHECKED: list[tuple[tuple[str, ...], Mapping[str, Any], bytes, tuple[float, int] | None]] = []
_CHECKED_KEPT = 4


def _first_nonfinite_once(
    texts: Sequence[str], values: Sequence[Any], constants: Mapping[str, Any], times: np.ndarray
) -> tuple[float, int] | None:
    """:func:`_first_nonfinite`, once per texts, constants (the same mapping) and times."""
    key, grid = tuple(texts), np.asarray(times, dtype=float).tobytes()
    for k, c, g, bad in _CHECKED:
        if k == key and c is constants and g == grid:
            return bad
    bad = _first_nonfinite(texts, values, constants, times)
    _CHECKED.append((key, constants, grid, bad))
    del _CHECKED[:-_CHECKED_KEPT]
    return bad


def _first_nonfinite(
    texts: Sequence[str], values: Sequence[Any], constants: Mapping[str, Any], times: np.ndarray
) -> tuple[float, int] | None:
    """The first (t, signal index) of the grid where a signal is not finite, or None.

    Not finite: its exact value's float function (math module, as ``simulate`` and the
    sympy reading's scalar code: a math domain or overflow error counts) or the walk of
    its text as written.
    """
    from lpvtool.numerics.exact_code import entry_functions

    floats = {k: _float_of(v) for k, v in constants.items()}
    tt = np.asarray(times, dtype=float)
    walks = []
    for text in texts:
        tree, _, _ = _parse_tree(text)
        source = text.replace("\r", " ").replace("\n", " ").lstrip()
        with np.errstate(all="ignore"):
            walks.append(np.broadcast_to(_value(tree.body, source, floats, tt), tt.shape))
    scalar = entry_functions(values, ("t",), module="math")
    singles: list[Any] = []  # one function per signal, built when the joint one raises

    def alone(j: int, t: float) -> Any:
        """Signal j at t by itself: which signal raised, not the first one named."""
        if not singles:
            singles.extend(entry_functions([v], ("t",), module="math") for v in values)
        try:
            return singles[j](t)[0]
        except (ArithmeticError, ValueError):
            return None

    for i, t in enumerate(tt.tolist()):
        try:
            at = scalar(float(t))
        except (ArithmeticError, ValueError):
            at = None
        for j in range(len(texts)):
            value = at[j] if at is not None else alone(j, float(t))
            try:
                ok = value is not None and math.isfinite(float(value))
            except (TypeError, ValueError, OverflowError):
                ok = False
            if not (ok and math.isfinite(float(walks[j][i]))):
                return float(t), j
    return None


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
