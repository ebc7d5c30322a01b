"""Spec expressions read into python-flint (:class:`lpvtool.numerics.exact.Exact`), no sympy.

The same walk of the same :mod:`ast` tree as :func:`lpvtool.spec.expr.parse_expression`
(the same constructs, names, functions, positions and messages), but each node
builds an exact rational function of the parameters: ``+ - * /`` and integer
powers are done in flint's ``fmpq_mpoly`` (a quotient is kept reduced), and what
is not rational (``sin θ``, ``sqrt(2)``, ``pi``, ``θ**0.5``) becomes an opaque
atom. The text is never executed or handed to another parser.

The resource bounds are checked on the exact values as they are built: the
exponent of a power (before it is computed), the total degree (before a power
is computed, and after every operation), the number of terms, the size of the
rational coefficients, and finiteness of every θ-free value (enclosed with arb).
A number that sympy would simplify (``abs(-3)``, ``sqrt(4)``, ``exp(0)``) is
simplified the same way, so both readings classify an entry alike.
"""

from __future__ import annotations

import ast
import math
import sys
from collections.abc import Mapping, Sequence
from fractions import Fraction
from typing import Any

from lpvtool.numerics.exact import Atom, Exact, atom_value, exact_number, exact_symbol
from lpvtool.spec.expr import (
    DEFAULT_FUNCTION_NAMES,
    MAX_EXPANDED_TERMS,
    MAX_EXPONENT,
    MAX_RATIONAL_BITS,
    MAX_TOTAL_DEGREE,
    ExpressionError,
    _monomials,
    _parse_tree,
    _shorten,
    _Walker,
)

__all__ = ["ExactNames", "flat_sum", "parse_exact"]

_FLOAT_MAX = sys.float_info.max


class ExactNames:
    """The names an exact expression may use: parameters (symbols) and constants (values)."""

    def __init__(self, parameters: tuple[str, ...], constants: Mapping[str, Exact] | None = None):
        self.parameters = parameters
        self.table: dict[str, Exact] = {p: exact_symbol(p, parameters) for p in parameters}
        for name, value in (constants or {}).items():
            self.table[name] = value

    @classmethod
    def of(cls, parameters: tuple[str, ...], table: Mapping[str, Exact]) -> ExactNames:
        """The names of ``table`` exactly (no parameter symbol added)."""
        names = cls.__new__(cls)
        names.parameters = parameters
        names.table = dict(table)
        return names

    def number(self, value: Fraction) -> Exact:
        """A rational constant over these parameters."""
        return exact_number(value, self.parameters)


def parse_exact(text: str, names: ExactNames, *, extra_functions: Sequence[str] = ()) -> Exact:
    """Parse an expression text into an :class:`Exact`, without evaluating code.

    ``extra_functions`` may add ``step`` (the Heaviside step with step(0) = 1, which a
    scenario's parameter signal may call).

    Raises
    ------
    ExpressionError
        As :func:`lpvtool.spec.expr.parse_expression`.
    """
    tree, source, lead = _parse_tree(text)
    walker = _ExactWalker(text, source, lead, names.table, {})
    walker.exact_names = names
    allowed = (*DEFAULT_FUNCTION_NAMES, *extra_functions)
    walker.functions = {name: walker.function(name) for name in allowed}
    return walker.build(tree.body, 1)


class _ExactWalker(_Walker):
    """The walker of :mod:`lpvtool.spec.expr`, building :class:`Exact` values."""

    exact_names: ExactNames

    def _constant(self, node: ast.Constant) -> Any:
        value = node.value
        if isinstance(value, int) and not isinstance(value, bool):
            return self._checked(self.exact_names.number(Fraction(value)), node, self.column(node))
        if isinstance(value, float) and math.isfinite(value):
            segment = ast.get_source_segment(self.source, node) or repr(value)
            try:
                exact = Fraction(segment.replace("_", ""))
            except ValueError:
                exact = Fraction(repr(value))
            return self._checked(self.exact_names.number(exact), node, self.column(node))
        return super()._constant(node)  # the rejections

    def _name(self, node: ast.Name) -> Any:
        if node.id == "pi" and node.id not in self.names:
            self._check_written(node, node.id)
            return atom_value(Atom("pi", "pi"), self.exact_names.parameters)
        return super()._name(node)

    def _combine(self, node: ast.BinOp, left: Any, right: Any) -> Any:
        op = node.op
        column = self.operator_column(node)
        if isinstance(op, ast.Add):
            result = left + right
        elif isinstance(op, ast.Sub):
            result = left - right
        elif isinstance(op, ast.Mult):
            self._check_product(left, right, node, column)
            result = left * right
        elif isinstance(op, ast.Div):
            if right.num.is_zero():
                raise self.fail("division by zero", column)
            self._check_product(left, right, node, column)
            result = left / right
        elif isinstance(op, ast.Pow):
            result = self._power(left, right, column)
        else:  # pragma: no cover - every ast.operator is listed in spec.expr
            raise self.fail(f"operator {type(op).__name__} is not allowed", column)
        return self._checked(result, node, column)

    def _check_product(self, left: Exact, right: Exact, node: ast.AST, column: int) -> None:
        degree = _degree(left) + _degree(right)
        if degree > MAX_TOTAL_DEGREE:
            self._too_high(degree, node, column)

    def _too_high(self, degree: int, node: ast.AST, column: int) -> None:
        raise self.fail(
            f"'{self.segment(node)}' has total degree {degree} in the parameters, at most "
            f"{MAX_TOTAL_DEGREE} is allowed (nested powers multiply their exponents, products "
            "add degrees)",
            column,
        )

    def _power(self, base: Exact, exponent: Exact, column: int) -> Exact:
        if exponent.free_parameters():
            raise self.fail(
                "the exponent of '**' must be a numeric constant, "
                f"found '{_shorten(str(exponent))}'",
                column,
            )
        q = exponent.rational()
        size = abs(q) if q is not None else abs(float(exponent.enclose({}).mid()))
        if size > MAX_EXPONENT:
            raise self.fail(
                f"exponent {_shorten(str(exponent))} is too large: |exponent| must be at most "
                f"{MAX_EXPONENT}",
                column,
            )
        b = base.rational()
        if b is not None and q is not None:
            bits = max(_fraction_bits(b), 1) * float(size)
            if bits > MAX_RATIONAL_BITS:
                raise self.fail(
                    f"power {_shorten(str(base))}**{exponent} is too large to hold exactly "
                    f"(more than {MAX_RATIONAL_BITS} bits)",
                    column,
                )
            if b == 0 and q < 0:
                raise self.fail("division by zero (0 to a negative power)", column)
        if q is not None and q.denominator == 1:
            p = int(q)
            degree = _degree(base) * abs(p)
            if degree > MAX_TOTAL_DEGREE:
                raise self.fail(
                    f"'{_shorten(str(base))}**{p}' has total degree {degree} in the parameters, "
                    f"at most {MAX_TOTAL_DEGREE} is allowed (nested powers multiply their "
                    "exponents, products add degrees)",
                    column,
                )
            terms = max(len(base.num), len(base.den))
            if _monomials(terms, abs(p)) > MAX_EXPANDED_TERMS:
                raise self.fail(
                    f"'{_shorten(str(base))}**{p}' would have more than {MAX_EXPANDED_TERMS} "
                    "terms once expanded; write it in a smaller form or use fewer parameters in it",
                    column,
                )
            return base**p
        if b is not None and q is not None:
            root = _rational_root(b, q)
            if root is not None:
                return self.exact_names.number(root)
        if q == Fraction(1, 2):
            return self._atom("sqrt", base)
        atom = Atom(f"({base})**({exponent})", "pow", base, exponent)
        return atom_value(atom, self.exact_names.parameters)

    def function(self, name: str) -> Any:
        """The builder of ``name(argument)``."""
        return lambda argument: self._apply(name, argument)

    def _apply(self, name: str, argument: Exact) -> Exact:
        q = argument.rational()
        if q is not None:
            simple = _simplified(name, q)
            if simple is not None:
                return self.exact_names.number(simple)
        return self._atom(name, argument)

    def _atom(self, name: str, argument: Exact) -> Exact:
        return atom_value(Atom(f"{name}({argument})", name, argument), self.exact_names.parameters)

    def _checked(self, value: Any, node: ast.AST, column: int) -> Any:
        """Reject results that are not finite and real, or too large to hold."""
        degree = _degree(value)
        if degree > MAX_TOTAL_DEGREE:
            self._too_high(degree, node, column)
        terms = max(len(value.num), len(value.den))
        if terms > MAX_EXPANDED_TERMS:
            raise self.fail(
                f"'{self.segment(node)}' would have {terms} terms once expanded, at most "
                f"{MAX_EXPANDED_TERMS} are allowed; write it in a smaller form or use fewer "
                "parameters in it",
                column,
            )
        for coeff in [*value.num.coeffs(), *value.den.coeffs()]:
            c = Fraction(int(coeff.p), int(coeff.q))
            if _fraction_bits(c) > MAX_RATIONAL_BITS:
                raise self.fail(
                    f"'{self.segment(node)}' is too large to hold exactly "
                    f"(more than {MAX_RATIONAL_BITS} bits)",
                    column,
                )
            if abs(c) > _FLOAT_MAX:
                raise self.fail(
                    f"'{self.segment(node)}' has the coefficient {float(c):.4g}, which is outside "
                    "the float64 range (about 1.8e308)",
                    column,
                )
        if not value.free_parameters() and value.rational() is None:
            ball = value.enclose({})
            if not ball.is_finite():
                raise self.fail(f"'{self.segment(node)}' is not finite, or not real", column)
            if abs(float(ball.mid())) > _FLOAT_MAX:
                raise self.fail(f"'{self.segment(node)}' is outside the float64 range", column)
        return value


def _degree(value: Exact) -> int:
    """Total degree of num plus den in θ (an atom of θ counts 1, a θ-free atom 0)."""
    q = len(value.parameters)
    counted = [True] * q + [a.depends_on(value.parameters) for a in value.atoms]
    total = 0
    for part in (value.num, value.den):
        total += max(
            (sum(e for e, c in zip(m, counted, strict=True) if c) for m in part.monoms()),
            default=0,
        )
    return total


def _fraction_bits(value: Fraction) -> int:
    return max(abs(value.numerator).bit_length(), value.denominator.bit_length())


def _rational_root(base: Fraction, exponent: Fraction) -> Fraction | None:
    """base**exponent when it is rational (``4**0.5`` → 2), else None."""
    if base < 0 or exponent.denominator > 64:
        return None
    k = exponent.denominator
    num, den = _int_root(base.numerator, k), _int_root(base.denominator, k)
    if num is None or den is None:
        return None
    return Fraction(num, den) ** exponent.numerator


def _int_root(n: int, k: int) -> int | None:
    r = round(n ** (1.0 / k)) if n.bit_length() < 1000 else None
    if r is None:
        return None
    for c in (r - 1, r, r + 1):
        if c >= 0 and c**k == n:
            return c
    return None


def _simplified(name: str, q: Fraction) -> Fraction | None:
    """What sympy makes of a function at a rational number, when that is rational."""
    if name == "abs":
        return abs(q)
    if name == "sqrt":
        return _rational_root(q, Fraction(1, 2))
    if q == 0 and name in ("sin", "tan"):
        return Fraction(0)
    if q == 0 and name in ("cos", "exp"):
        return Fraction(1)
    if q == 1 and name == "log":
        return Fraction(0)
    if name == "step":
        return Fraction(1 if q >= 0 else 0)
    return None


def flat_sum(text: str) -> bool:
    """Whether sympy reads ``text`` as its expanded polynomial: a sum of monomials.

    A flat sum of terms, each a product or quotient of numbers and names (and names
    or numbers to integer powers), with no sum inside a term and no function: sympy's
    form of such a text is the sum of its collected monomials, which
    :func:`lpvtool.numerics.exact.sympy_sum_text` prints without sympy. Anything else
    (``2*(1 - theta)``, ``(theta + 1)**2``) is left to sympy's printer.
    """
    try:
        tree, _, _ = _parse_tree(text)
    except ExpressionError:
        return False

    def term(node: ast.AST) -> bool:
        if isinstance(node, ast.Constant):
            return isinstance(node.value, int | float) and not isinstance(node.value, bool)
        if isinstance(node, ast.Name):
            return node.id != "pi"
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
            return term(node.operand)
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult | ast.Div):
            return term(node.left) and term(node.right)
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            exponent = node.right
            if isinstance(exponent, ast.UnaryOp) and isinstance(exponent.op, ast.USub):
                exponent = exponent.operand
            whole = isinstance(exponent, ast.Constant) and type(exponent.value) is int
            return whole and isinstance(node.left, ast.Name | ast.Constant) and term(node.left)
        return False

    def total(node: ast.AST) -> bool:
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub):
            return total(node.left) and term(node.right)
        return term(node)

    return total(tree.body)
