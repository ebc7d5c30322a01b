"""Safe arithmetic expressions for spec entries, read with :mod:`ast` into sympy.

A spec entry such as ``"-1/(R*C)"`` is parsed with ``ast.parse(text, mode="eval")``
and the tree is walked node by node; each allowed node is turned into the sympy
object it denotes. The text is never executed and never handed to sympy's own
string parser, so nothing but the constructs listed below can be reached:

* int and float literals, read as *exact* sympy numbers from their decimal text
  (``47e-6`` is ``Rational(47, 10**6)``), so that later symbolic classification
  (polynomial degree, denominators) is exact;
* names from the caller's table and the constant ``pi``;
* ``+ - * / **``, unary ``-`` and ``+``, parentheses;
* calls of the functions in ``functions`` (by default ``sin cos tan exp log sqrt
  abs``) with exactly one positional argument.

Resources are bounded: the text length (:data:`MAX_EXPRESSION_LENGTH`), the
nesting depth (:data:`MAX_NESTING_DEPTH`), the exponent of a power
(:data:`MAX_EXPONENT`, which must be a number) and the size of exact rationals
(:data:`MAX_RATIONAL_BITS`). Because sympy combines nested powers
(``((x+1)**64)**64`` is ``(x+1)**4096``), the *whole* expression is bounded too:
its total degree in the names (:data:`MAX_TOTAL_DEGREE`) and the number of terms
it has once expanded (:data:`MAX_EXPANDED_TERMS`), both estimated from above
without expanding. A numeric (sub)expression must stay finite, real and within
float64 range, so ``1/0``, ``log(0)`` and ``sqrt(-1)`` are rejected, and so is a
coefficient outside float64 range (``theta*1e200*1e160``).

Identifiers must be written as they are meant: Python folds identifiers to
Unicode NFKC, so fullwidth ``ｔｈｅｔａ`` would silently read as ``theta``; such a
name is rejected.

Every rejection is an :class:`ExpressionError` carrying a message that names the
construct and the 1-based character position inside the text.

:func:`check_syntax` walks the same tree without building anything, so that the loader
can report every structural error of a spec before sympy is imported; sympy is
imported by the first expression actually built.
"""

from __future__ import annotations

import ast
import difflib
import math
import sys
import warnings
from collections.abc import Callable, Collection, Iterable, Mapping
from fractions import Fraction
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, cast

from lpvtool.errors import LpvError

if TYPE_CHECKING:
    import sympy

__all__ = [
    "BUILTIN_CONSTANTS",  # noqa: F822 (built on first use, see __getattr__)
    "DEFAULT_FUNCTIONS",  # noqa: F822
    "MAX_EXPANDED_TERMS",
    "MAX_EXPONENT",
    "MAX_EXPRESSION_LENGTH",
    "MAX_NESTING_DEPTH",
    "MAX_RATIONAL_BITS",
    "MAX_TOTAL_DEGREE",
    "BUILTIN_CONSTANT_NAMES",
    "DEFAULT_FUNCTION_NAMES",
    "ExpressionError",
    "check_syntax",
    "did_you_mean",
    "parse_expression",
]

#: Longest expression text accepted, in characters.
MAX_EXPRESSION_LENGTH = 1000
#: Deepest nesting accepted: brackets in the text, and operators/calls in the tree
#: (a flat chain such as ``a + b - c + d`` counts as one level).
MAX_NESTING_DEPTH = 50
#: Largest |p| accepted in a power ``x**p``; p must be a numeric constant.
MAX_EXPONENT = 64
#: Largest bit length of the numerator or denominator of an exact rational.
MAX_RATIONAL_BITS = 16384
#: Largest total degree of an expression in its names (a quotient counts both parts).
MAX_TOTAL_DEGREE = 64
#: Largest number of terms an expression may have once fully expanded (an upper bound
#: computed without expanding: products multiply, powers count monomials).
MAX_EXPANDED_TERMS = 2048

#: The names of the constants every expression may use (:data:`BUILTIN_CONSTANTS`).
BUILTIN_CONSTANT_NAMES: tuple[str, ...] = ("pi",)
#: The names of the functions an expression may call by default (:data:`DEFAULT_FUNCTIONS`).
DEFAULT_FUNCTION_NAMES: tuple[str, ...] = ("abs", "cos", "exp", "log", "sin", "sqrt", "tan")

# BUILTIN_CONSTANTS (name → sympy constant) and DEFAULT_FUNCTIONS (name → sympy function
# of one argument) are built on first use (PEP 562): a spec's structural errors are
# reported before sympy is imported.
_SYMPY_TABLES: dict[str, Mapping[str, Any]] = {}


def _sympy_tables() -> dict[str, Mapping[str, Any]]:
    if not _SYMPY_TABLES:
        import sympy

        _SYMPY_TABLES["BUILTIN_CONSTANTS"] = MappingProxyType({"pi": sympy.pi})
        _SYMPY_TABLES["DEFAULT_FUNCTIONS"] = MappingProxyType(
            {
                name: getattr(sympy, "Abs" if name == "abs" else name)
                for name in DEFAULT_FUNCTION_NAMES
            }
        )
    return _SYMPY_TABLES


def __getattr__(name: str) -> Any:
    if name in ("BUILTIN_CONSTANTS", "DEFAULT_FUNCTIONS"):
        return _sympy_tables()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_FLOAT_MAX = sys.float_info.max

# What a rejected node is called in messages.
_CONSTRUCT_NAMES: dict[type[ast.AST], str] = {
    ast.Attribute: "attribute access ('.')",
    ast.Subscript: "subscript ('[...]')",
    ast.Slice: "slice (':')",
    ast.Lambda: "lambda",
    ast.List: "list ('[...]')",
    ast.Tuple: "tuple (',')",
    ast.Set: "set ('{...}')",
    ast.Dict: "dict ('{...}')",
    ast.ListComp: "list comprehension",
    ast.SetComp: "set comprehension",
    ast.DictComp: "dict comprehension",
    ast.GeneratorExp: "generator expression",
    ast.IfExp: "conditional expression ('... if ... else ...')",
    ast.Compare: "comparison",
    ast.BoolOp: "boolean operator ('and'/'or')",
    ast.NamedExpr: "assignment expression (':=')",
    ast.Starred: "starred expression ('*')",
    ast.JoinedStr: "f-string",
    ast.FormattedValue: "f-string",
    ast.Await: "await",
    ast.Yield: "yield",
    ast.YieldFrom: "yield from",
}

_OPERATOR_SYMBOLS: dict[type[ast.operator], str] = {
    ast.Add: "+",
    ast.Sub: "-",
    ast.Mult: "*",
    ast.Div: "/",
    ast.Pow: "**",
    ast.FloorDiv: "//",
    ast.Mod: "%",
    ast.MatMult: "@",
    ast.BitXor: "^",
    ast.BitOr: "|",
    ast.BitAnd: "&",
    ast.LShift: "<<",
    ast.RShift: ">>",
}

_REJECTED_OPERATORS: dict[type[ast.operator], str] = {
    ast.FloorDiv: "floor division '//'",
    ast.Mod: "modulo '%'",
    ast.MatMult: "matrix product '@'",
    ast.BitXor: "bitwise xor '^' (write a power as '**')",
    ast.BitOr: "bitwise or '|'",
    ast.BitAnd: "bitwise and '&'",
    ast.LShift: "shift '<<'",
    ast.RShift: "shift '>>'",
}

# Operators whose left-nested chains count as one nesting level.
_ADDITIVE = (ast.Add, ast.Sub)
_MULTIPLICATIVE = (ast.Mult, ast.Div)


class ExpressionError(LpvError):
    """An expression text was rejected.

    Parameters
    ----------
    message
        What is wrong, naming the construct (e.g. ``unknown name 'Rr'; did you
        mean 'R'?``).
    column
        1-based character position of the offending construct inside ``text``.
    text
        The expression text.
    name
        The unknown name, when the error is an unknown name (callers use it to
        explain why a known name is not allowed in their context).
    """

    def __init__(self, message: str, column: int, *, text: str, name: str | None = None) -> None:
        self.message = message
        self.column = column
        self.text = text
        self.name = name
        super().__init__(f"{message} (character {column} of {_shorten(text, 60)!r})")


def did_you_mean(word: str, candidates: Iterable[str]) -> str:
    """Return ``"; did you mean 'x'?"`` for the closest candidate, or ``""``.

    Matching ignores case first (``r`` → ``R``), then uses :mod:`difflib`.
    """
    pool = sorted(set(candidates))
    same_case = [c for c in pool if c.lower() == word.lower() and c != word]
    close = same_case or difflib.get_close_matches(word, pool, n=2, cutoff=0.6)
    if not close:
        return ""
    return "; did you mean " + " or ".join(repr(c) for c in close) + "?"


def parse_expression(
    text: str,
    names: Mapping[str, sympy.Expr],
    *,
    functions: Mapping[str, Callable[[sympy.Expr], sympy.Expr]] | None = None,
) -> sympy.Expr:
    """Parse an arithmetic expression into a sympy expression, without evaluating code.

    Parameters
    ----------
    text
        The expression, e.g. ``"-1/(R*C)"`` or ``"47e-6"``.
    names
        The names the expression may use and what they stand for: sympy numbers
        for constants, sympy symbols for parameters. ``pi`` is always known.
    functions
        The functions the expression may call, name → sympy function of one
        argument (None: :data:`DEFAULT_FUNCTIONS`). Extend :data:`DEFAULT_FUNCTIONS`
        to allow more.

    Returns
    -------
    sympy.Expr
        The expression; numbers are exact (``Integer``/``Rational``).

    Raises
    ------
    ExpressionError
        When the text is not a valid expression, uses a construct that is not
        allowed, an unknown name or function, exceeds a bound, or is not finite
        and real.
    """
    tree, source, lead = _parse_tree(text)
    if functions is None:
        functions = _sympy_tables()["DEFAULT_FUNCTIONS"]
    walker = _Walker(text, source, lead, names, functions)
    return cast("sympy.Expr", walker.build(tree.body, 1))


def check_syntax(
    text: str,
    names: Collection[str],
    *,
    functions: Collection[str] = DEFAULT_FUNCTION_NAMES,
) -> None:
    """Check an expression as :func:`parse_expression` would, but build nothing (no sympy).

    The text's syntax, the constructs it uses, its names and function calls, and its
    nesting are checked with the same messages; what needs the values (division by
    zero, finiteness, sizes, a numeric exponent) is left to :func:`parse_expression`.

    Parameters
    ----------
    text
        The expression.
    names
        The names it may use (``pi`` is always known).
    functions
        The names of the functions it may call.

    Raises
    ------
    ExpressionError
        As :func:`parse_expression`, for the errors that do not need the values.
    """
    tree, source, lead = _parse_tree(text)
    table = dict.fromkeys(names)
    walker = _Walker(text, source, lead, table, dict.fromkeys(functions), build=False)
    walker.build(tree.body, 1)


def _parse_tree(text: str) -> tuple[ast.Expression, str, int]:
    """The ``ast`` tree of an expression text, its source without leading blanks, their count."""
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise ExpressionError(
            f"expression has {len(text)} characters, at most {MAX_EXPRESSION_LENGTH} are allowed",
            MAX_EXPRESSION_LENGTH + 1,
            text=text,
        )
    # Line breaks (from YAML block scalars) are plain whitespace here; replacing
    # them one-for-one keeps every character offset.
    flat = text.replace("\r", " ").replace("\n", " ")
    lead = len(flat) - len(flat.lstrip())
    source = flat[lead:]
    if not source.strip():
        raise ExpressionError("expected an expression, found an empty text", 1, text=text)
    _check_bracket_depth(text)
    try:
        with warnings.catch_warnings():
            # "2x" parses as 2 then x with a SyntaxWarning; the walker rejects it anyway.
            warnings.simplefilter("error", SyntaxWarning)
            tree = ast.parse(source, mode="eval")
    except SyntaxWarning as exc:
        raise ExpressionError(f"invalid syntax: {exc}", lead + 1, text=text) from None
    except SyntaxError as exc:
        offset = exc.offset if exc.offset and exc.offset > 0 else len(source) + 1
        column = lead + min(offset, len(source) + 1)
        raise ExpressionError(f"invalid syntax: {exc.msg}", column, text=text) from None
    except (ValueError, RecursionError, MemoryError) as exc:
        raise ExpressionError(f"cannot be parsed: {exc}", lead + 1, text=text) from None
    return tree, source, lead


def _check_bracket_depth(text: str) -> None:
    depth = 0
    for index, char in enumerate(text):
        if char in "([{":
            depth += 1
            if depth > MAX_NESTING_DEPTH:
                raise ExpressionError(
                    f"brackets are nested more than {MAX_NESTING_DEPTH} deep",
                    index + 1,
                    text=text,
                )
        elif char in ")]}":
            depth -= 1


class _Walker:
    """Build sympy objects from an ``ast`` tree, rejecting everything not allowed.

    With ``build=False`` only what needs no value is checked and nothing is built
    (every ``build`` returns None): :func:`check_syntax`, without sympy.
    """

    def __init__(
        self,
        text: str,
        source: str,
        lead: int,
        names: Mapping[str, Any],
        functions: Mapping[str, Any],
        *,
        build: bool = True,
    ) -> None:
        self.text = text
        self.source = source
        self.lead = lead
        self.names = names
        self.functions = functions
        self.building = build
        self.size_memo: dict[sympy.Basic, tuple[int, int]] = {}

    # -- positions ---------------------------------------------------------

    def _char_index(self, col_offset: int) -> int:
        """0-based index in ``source`` of an ast column (a UTF-8 byte offset)."""
        prefix = self.source.encode("utf-8")[:col_offset]
        return len(prefix.decode("utf-8", errors="ignore"))

    def column(self, node: ast.AST) -> int:
        """1-based character column of a node inside the original text."""
        return self.lead + self._char_index(getattr(node, "col_offset", 0)) + 1

    def operator_column(self, node: ast.BinOp) -> int:
        """1-based column of a binary operator symbol (falls back to the node start)."""
        end = node.left.end_col_offset
        start = self._char_index(end if end is not None else node.left.col_offset)
        symbol = _OPERATOR_SYMBOLS.get(type(node.op), "")
        found = self.source.find(symbol, start) if symbol else -1
        return self.lead + found + 1 if found >= 0 else self.column(node)

    def segment(self, node: ast.AST) -> str:
        """Return the source text of a node, shortened for messages."""
        return _shorten(ast.get_source_segment(self.source, node) or "")

    def fail(self, message: str, column: int, *, name: str | None = None) -> ExpressionError:
        return ExpressionError(message, column, text=self.text, name=name)

    # -- building ----------------------------------------------------------

    def build(self, node: ast.expr, depth: int) -> Any:
        if depth > MAX_NESTING_DEPTH:
            raise self.fail(
                f"expression is nested more than {MAX_NESTING_DEPTH} levels deep",
                self.column(node),
            )
        if isinstance(node, ast.Constant):
            return self._constant(node)
        if isinstance(node, ast.Name):
            return self._name(node)
        if isinstance(node, ast.UnaryOp):
            return self._unary(node, depth)
        if isinstance(node, ast.BinOp):
            return self._binary(node, depth)
        if isinstance(node, ast.Call):
            return self._call(node, depth)
        construct = _CONSTRUCT_NAMES.get(type(node), type(node).__name__)
        raise self.fail(f"{construct} is not allowed", self.column(node))

    def _constant(self, node: ast.Constant) -> Any:
        value = node.value
        column = self.column(node)
        if isinstance(value, bool):
            raise self.fail(f"boolean {value} is not allowed; expected a number", column)
        if isinstance(value, int):
            if not self.building:
                return None
            import sympy

            return self._checked(sympy.Integer(value), node, column)
        if isinstance(value, float):
            segment = ast.get_source_segment(self.source, node) or repr(value)
            if not math.isfinite(value):
                raise self.fail(f"number {segment} is outside the float64 range", column)
            if not self.building:
                return None
            return self._checked(_exact_rational(segment, value), node, column)
        if isinstance(value, complex):
            raise self.fail(f"complex number {value!r} is not allowed", column)
        if isinstance(value, str | bytes):
            raise self.fail(f"string {value!r} is not allowed; expected a number", column)
        raise self.fail(f"constant {value!r} is not allowed", column)

    def _name(self, node: ast.Name) -> Any:
        ident = node.id
        self._check_written(node, ident)
        if ident in self.names:
            return self.names[ident]
        if ident in BUILTIN_CONSTANT_NAMES:
            return _sympy_tables()["BUILTIN_CONSTANTS"][ident] if self.building else None
        column = self.column(node)
        if ident in self.functions:
            raise self.fail(f"function '{ident}' must be called, e.g. '{ident}(x)'", column)
        known = [*self.names, *BUILTIN_CONSTANT_NAMES]
        listed = ", ".join(sorted(known)[:12]) + (", ..." if len(known) > 12 else "")
        raise self.fail(
            f"unknown name '{ident}' (known: {listed})" + did_you_mean(ident, known),
            column,
            name=ident,
        )

    def _unary(self, node: ast.UnaryOp, depth: int) -> Any:
        column = self.column(node)
        if isinstance(node.op, ast.USub):
            operand = self.build(node.operand, depth + 1)
            return self._checked(-operand, node, column) if self.building else None
        if isinstance(node.op, ast.UAdd):
            return self.build(node.operand, depth + 1)
        symbol = "not" if isinstance(node.op, ast.Not) else "~"
        raise self.fail(f"unary operator '{symbol}' is not allowed", column)

    def _binary(self, node: ast.BinOp, depth: int) -> Any:
        # A flat chain a + b - c + … (or a * b / c …) is nested on the left in the AST;
        # walk it iteratively, so that its length is bounded by the text length alone
        # and never by Python's recursion limit.
        chain = [node]
        while _same_chain(chain[-1].op, chain[-1].left):
            chain.append(chain[-1].left)  # type: ignore[arg-type]
        for link in chain:
            if type(link.op) in _REJECTED_OPERATORS:
                raise self.fail(
                    f"{_REJECTED_OPERATORS[type(link.op)]} is not allowed",
                    self.operator_column(link),
                )
        result = self.build(chain[-1].left, depth + 1)
        for link in reversed(chain):
            right = self.build(link.right, depth + 1)
            if self.building:
                result = self._combine(link, result, right)
        return result

    def _combine(self, node: ast.BinOp, left: sympy.Expr, right: sympy.Expr) -> sympy.Expr:
        op = node.op
        column = self.operator_column(node)
        if isinstance(op, ast.Add):
            result = left + right
        elif isinstance(op, ast.Sub):
            result = left - right
        elif isinstance(op, ast.Mult):
            result = left * right
        elif isinstance(op, ast.Div):
            if right == 0:
                raise self.fail("division by zero", column)
            result = left / right
        elif isinstance(op, ast.Pow):
            result = self._power(left, right, column)
        else:  # pragma: no cover - every ast.operator is listed above
            raise self.fail(f"operator {type(op).__name__} is not allowed", column)
        return self._checked(result, node, column)

    def _power(self, base: sympy.Expr, exponent: sympy.Expr, column: int) -> sympy.Expr:
        import sympy

        if not exponent.is_number:
            raise self.fail(
                "the exponent of '**' must be a numeric constant, "
                f"found '{_shorten(str(exponent))}'",
                column,
            )
        size = abs(float(exponent.evalf(30)))
        if size > MAX_EXPONENT:
            raise self.fail(
                f"exponent {_shorten(str(exponent))} is too large: |exponent| must be at most "
                f"{MAX_EXPONENT}",
                column,
            )
        if base.is_Rational and exponent.is_Rational:
            bits = max(_bits(base), 1) * size
            if bits > MAX_RATIONAL_BITS:
                raise self.fail(
                    f"power {_shorten(str(base))}**{exponent} is too large to hold exactly "
                    f"(more than {MAX_RATIONAL_BITS} bits)",
                    column,
                )
            if base == 0 and exponent.is_negative:
                raise self.fail("division by zero (0 to a negative power)", column)
        return sympy.Pow(base, exponent)

    def _call(self, node: ast.Call, depth: int) -> Any:
        column = self.column(node)
        allowed = ", ".join(sorted(self.functions))
        if not isinstance(node.func, ast.Name):
            construct = _CONSTRUCT_NAMES.get(type(node.func), type(node.func).__name__)
            raise self.fail(
                f"only the functions {allowed} may be called, by name; found a call of an "
                f"expression ({construct})",
                column,
            )
        ident = node.func.id
        self._check_written(node.func, ident)
        if ident not in self.functions:
            if ident in self.names or ident in BUILTIN_CONSTANT_NAMES:
                raise self.fail(f"'{ident}' is not a function (functions: {allowed})", column)
            raise self.fail(
                f"unknown function '{ident}' (functions: {allowed})"
                + did_you_mean(ident, self.functions),
                column,
                name=ident,
            )
        if node.keywords:
            keyword = node.keywords[0]
            label = f"'{keyword.arg}='" if keyword.arg else "'**'"
            raise self.fail(
                f"keyword argument {label} is not allowed in '{ident}(...)'",
                self.column(keyword),
            )
        if len(node.args) != 1:
            raise self.fail(f"'{ident}' takes exactly one argument, found {len(node.args)}", column)
        argument = self.build(node.args[0], depth + 1)
        if not self.building:
            return None
        return self._checked(self.functions[ident](argument), node, column)

    def _check_written(self, node: ast.AST, ident: str) -> None:
        """Reject an identifier that Python's NFKC folding changed (``ｔｈｅｔａ`` → ``theta``)."""
        written = ast.get_source_segment(self.source, node)
        if written is not None and written != ident:
            raise self.fail(
                f"the name {written!r} is not written in plain characters: Python would read "
                f"it as {ident!r} (Unicode NFKC folding); write {ident!r} if that is meant",
                self.column(node),
            )

    def _check_size(self, value: sympy.Expr, node: ast.AST, column: int) -> None:
        """Bound the whole expression: its total degree and its expanded size."""
        import sympy

        degree, terms = _size_bound(value, self.size_memo)
        if degree > MAX_TOTAL_DEGREE:
            raise self.fail(
                f"'{self.segment(node)}' has total degree {_shorten(str(degree))} in the "
                f"parameters, at most {MAX_TOTAL_DEGREE} is allowed (nested powers multiply "
                "their exponents, products add degrees)",
                column,
            )
        if terms > MAX_EXPANDED_TERMS:
            shown = f"{terms}" if terms < 10**12 else "more than 10^12"
            raise self.fail(
                f"'{self.segment(node)}' would have {shown} terms once expanded, at most "
                f"{MAX_EXPANDED_TERMS} are allowed; write it in a smaller form or use fewer "
                "parameters in it",
                column,
            )
        for number in value.atoms(sympy.Rational):
            if abs(number) > _FLOAT_MAX:
                raise self.fail(
                    f"'{self.segment(node)}' has the coefficient {sympy.N(number, 4)}, which "
                    "is outside the float64 range (about 1.8e308)",
                    column,
                )

    def _checked(self, value: sympy.Expr, node: ast.AST, column: int) -> sympy.Expr:
        """Reject results that are not finite and real, or too large to hold."""
        import sympy

        self._check_size(value, node, column)
        if value.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
            raise self.fail(f"'{self.segment(node)}' is not finite", column)
        if value.has(sympy.I):
            raise self.fail(f"'{self.segment(node)}' is not real", column)
        if value.is_Rational:
            if _bits(value) > MAX_RATIONAL_BITS:
                raise self.fail(
                    f"'{self.segment(node)}' is too large to hold exactly "
                    f"(more than {MAX_RATIONAL_BITS} bits)",
                    column,
                )
            if abs(value) > _FLOAT_MAX:
                raise self.fail(f"'{self.segment(node)}' is outside the float64 range", column)
        elif value.is_number:
            real, imag = value.evalf(30).as_real_imag()
            if imag != 0:
                raise self.fail(f"'{self.segment(node)}' is not real", column)
            if not real.is_finite or abs(float(real)) > _FLOAT_MAX:
                raise self.fail(f"'{self.segment(node)}' is outside the float64 range", column)
        return value


def _monomials(terms: int, power: int) -> int:
    """Number of monomials of degree ``power`` in ``terms`` variables, capped above."""
    if terms <= 1 or power == 0:
        return 1
    if power > MAX_EXPANDED_TERMS or terms > MAX_EXPANDED_TERMS:
        return max(power + 1, terms) * (MAX_EXPANDED_TERMS + 1)
    return math.comb(terms + power - 1, power)


def _size_bound(expr: sympy.Basic, memo: dict[sympy.Basic, tuple[int, int]]) -> tuple[int, int]:
    """Upper bounds of (total degree, number of expanded terms) of an expression.

    Numbers and number symbols (pi) have degree 0 and one term, names degree 1;
    a sum adds terms, a product multiplies them and adds degrees, an integer power
    p counts the monomials of degree |p|; a function call is one term whose
    argument was bounded when it was built. Numbers are capped so that the bound
    stays cheap: anything above the limits is simply "too large".
    """
    import sympy

    if expr in memo:
        return memo[expr]
    cap = (MAX_TOTAL_DEGREE + 1) * (MAX_EXPANDED_TERMS + 1)
    if expr.is_Atom:
        result = (1 if expr.is_Symbol else 0, 1)
    elif isinstance(expr, sympy.Add):
        parts = [_size_bound(a, memo) for a in expr.args]
        result = (max(d for d, _ in parts), min(cap, sum(t for _, t in parts)))
    elif isinstance(expr, sympy.Mul):
        degree, terms = 0, 1
        for a in expr.args:
            d, t = _size_bound(a, memo)
            degree, terms = min(cap, degree + d), min(cap, terms * t)
        result = (degree, terms)
    elif isinstance(expr, sympy.Pow):
        d, t = _size_bound(expr.base, memo)
        exponent = expr.exp
        if exponent.is_Rational:
            whole = abs(int(exponent.p)) // int(exponent.q)
            fraction = whole * int(exponent.q) != abs(int(exponent.p))
            power = whole + (1 if fraction else 0)
            terms = min(cap, _monomials(t, whole) * (t if fraction else 1))
            result = (min(cap, d * power), terms)
        else:  # a constant exponent such as pi: bounded by its size when it was checked
            result = (min(cap, d * (MAX_EXPONENT + 1)), min(cap, t * (MAX_EXPONENT + 1)))
    else:  # a function call: one term; its argument was bounded when it was built
        result = (1 if expr.free_symbols else 0, 1)
    memo[expr] = result
    return result


def _same_chain(op: ast.operator, left: ast.expr) -> bool:
    """Whether ``left`` continues a flat ``+ -`` or ``* /`` chain of ``op``."""
    if not isinstance(left, ast.BinOp):
        return False
    return (isinstance(op, _ADDITIVE) and isinstance(left.op, _ADDITIVE)) or (
        isinstance(op, _MULTIPLICATIVE) and isinstance(left.op, _MULTIPLICATIVE)
    )


def _bits(value: sympy.Expr) -> int:
    """Bit length of the larger of numerator and denominator of a rational."""
    return max(abs(int(value.p)).bit_length(), int(value.q).bit_length())


def _exact_rational(segment: str, value: float) -> sympy.Rational:
    """Return the exact rational a float literal writes (``47e-6`` → 47/10**6)."""
    try:
        exact = Fraction(segment.replace("_", ""))
    except ValueError:
        exact = Fraction(repr(value))
    import sympy

    return sympy.Rational(exact.numerator, exact.denominator)


def _shorten(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."
