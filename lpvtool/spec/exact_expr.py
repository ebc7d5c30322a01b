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

__all__ = ["ExactNames", "flat_sum", "parse_exact", "sympy_digits4"]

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
            result = fold(left * right)
        elif isinstance(op, ast.Div):
            if right.num.is_zero() or _indistinguishable_from_zero(right):
                raise self.fail("division by zero", column)
            self._check_product(left, right, node, column)
            result = fold(left / right)
        elif isinstance(op, ast.Pow):
            result = fold(self._exact_power(left, right, node, column))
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

    def _exact_power(self, base: Exact, exponent: Exact, node: ast.AST, column: int) -> Exact:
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
        scaled = _scaled_atom(base)
        if scaled is not None and scaled[0] == 1 and scaled[1].function == "exp":
            assert scaled[1].argument is not None  # sympy: exp(x)**c is exp(c*x)
            return self._apply("exp", scaled[1].argument * exponent)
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
        if b is None and q is not None and q < 0 and _indistinguishable_from_zero(base):
            raise self.fail("division by zero (0 to a negative power)", column)  # sin(pi)**-1
        if (q is None or q.denominator != 1) and base.free_parameters():
            # sympy's bound (spec.expr._size_bound): base degree × ⌈|q|⌉, or × 65 for an
            # irrational exponent, so θ**pi is refused as sympy refuses it; a monomial's
            # power sympy folds first ((θ**2)**32.5 is |θ|**65)
            d = int(_degree(base))
            powers = base.num.monoms()[0] if len(base.num) == 1 and base.den.is_one() else ()
            if q is None and sum(1 for e in powers[: len(base.parameters)] if e) == 1:
                bound = MAX_EXPONENT + 1  # (θ**2)**pi is |θ|**(2*pi) to sympy
            elif q is None:
                bound = d * (MAX_EXPONENT + 1)
            elif len(base.num) == 1 and base.den.is_one():
                bound = math.ceil(d * abs(q))
            else:
                bound = d * math.ceil(abs(q))
            if bound > MAX_TOTAL_DEGREE:
                self._too_high(bound, node, column)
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
        if b is not None and q is None and b in (0, 1):  # sympy: 0**pi is 0, 1**pi is 1
            if b == 1 or _finite_ball(exponent) > 0:
                return self.exact_names.number(b)
            raise self.fail(f"'{self.segment(node)}' is not finite", column)  # 0**(-pi): zoo
        if q == Fraction(1, 2):
            return self._atom("sqrt", base)
        atom = Atom(f"({base})**({exponent})", "pow", base, exponent)
        return atom_value(atom, self.exact_names.parameters)

    def function(self, name: str) -> Any:
        """The builder of ``name(argument)``."""
        return lambda argument: self._apply(name, argument)

    def _apply(self, name: str, argument: Exact) -> Exact:
        scaled = _scaled_atom(argument)
        if scaled is not None and scaled[1].argument is not None:
            # sympy's own inverses: exp(log(x)) is x, exp(c*log(x)) is x**c (an integer c
            # here); log(exp(x)) is x for x real (all are)
            c, inner = scaled
            x = inner.argument
            assert x is not None
            if (name, inner.function, c) == ("log", "exp", 1):
                return x
            if name == "exp" and inner.function == "log" and c.denominator == 1:
                if abs(c) <= MAX_EXPONENT and _degree(x) * abs(c) <= MAX_TOTAL_DEGREE:
                    return x ** int(c)
            if name == "exp" and inner.function == "log" and c == Fraction(1, 2):
                root = x.rational()
                exact_root = _rational_root(root, c) if root is not None else None
                if exact_root is not None:
                    return self.exact_names.number(exact_root)
                return self._atom("sqrt", x)
        q = argument.rational()
        if q is not None:
            simple = _simplified(name, q)
            if simple is not None:
                return self.exact_names.number(simple)
            if q < 0 and name in ("sin", "tan", "cos"):  # sympy's parity: sin(-x) = -sin(x)
                atom = self._atom(name, -argument)
                return atom if name == "cos" else -atom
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
        coefficients = [
            Fraction(int(c.p), int(c.q)) for c in (*value.num.coeffs(), *value.den.coeffs())
        ]
        for c in coefficients:  # sympy's order: the coefficients' range, then their size
            if abs(c) > _FLOAT_MAX:
                raise self.fail(
                    f"'{self.segment(node)}' has the coefficient {sympy_digits4(c)}, which is "
                    "outside the float64 range (about 1.8e308)",
                    column,
                )
        for c in coefficients:
            if _fraction_bits(c) > MAX_RATIONAL_BITS:
                raise self.fail(
                    f"'{self.segment(node)}' is too large to hold exactly "
                    f"(more than {MAX_RATIONAL_BITS} bits)",
                    column,
                )
        if not value.free_parameters() and value.rational() is None:
            ball = _finite_ball(value)
            if not ball.is_finite():
                raise self.fail(f"'{self.segment(node)}' is {_not_finite_why(value)}", column)
            if abs(float(ball.mid())) > _FLOAT_MAX:
                raise self.fail(f"'{self.segment(node)}' is outside the float64 range", column)
        return value


def _scaled_atom(value: Exact) -> tuple[Fraction, Atom] | None:
    """(c, a) when ``value`` is exactly c·a for a rational c and one atom a, else None."""
    if not value.den.is_one() or len(value.num) != 1:
        return None
    monom = value.num.monoms()[0]
    q = len(value.parameters)
    if any(monom[:q]) or sum(monom[q:]) != 1:
        return None
    coeff = value.num.coeffs()[0]
    return Fraction(int(coeff.p), int(coeff.q)), value.atoms[list(monom[q:]).index(1)]


def _square_root_of(atom: Atom) -> Exact | None:
    """X when the atom is sqrt(x) (or x**(1/2)): its square is x, as sympy makes it."""
    if atom.function == "sqrt":
        return atom.argument
    if (
        atom.function == "pow"
        and atom.power is not None
        and atom.power.rational() == Fraction(1, 2)
    ):
        return atom.argument
    return None


def fold(value: Exact) -> Exact:
    """Fold powers of atoms as sympy does: sqrt(x)**2 → x, abs(x)**2 → x**2.

    A monomial with sqrt(x)^e (e ≥ 2) becomes x^(e // 2) · sqrt(x)^(e % 2), and one
    with abs(x)^e, e ≥ 2, x^(e − e % 2) · abs(x)^(e % 2) (x is real: every value is),
    in the numerator and the denominator. Other products of atoms (exp(a)·exp(b),
    sqrt(2)·sqrt(3)) are kept, where sympy may fold them: docs/flint-model-layer.md.
    """
    q = len(value.parameters)
    rules: dict[int, tuple[Exact, int]] = {}
    for i, atom in enumerate(value.atoms):
        root = _square_root_of(atom)
        if root is not None:
            rules[q + i] = (root, 2)
        elif atom.function == "abs" and atom.argument is not None:
            rules[q + i] = (atom.argument, 1)
    if not rules:
        return value
    if not any(m[g] >= 2 for part in (value.num, value.den) for m in part.monoms() for g in rules):
        return value
    from lpvtool.numerics.exact import exact_number

    one = exact_number(Fraction(1), value.parameters)
    gens = [
        Exact(g, g.context().from_dict({}) + 1, value.parameters, value.atoms)
        for g in value.num.context().gens()
    ]

    def rewritten(part: Any) -> Exact:
        total = exact_number(Fraction(0), value.parameters)
        for monom, coeff in zip(part.monoms(), part.coeffs(), strict=True):
            term = exact_number(Fraction(int(coeff.p), int(coeff.q)), value.parameters)
            for g, e in enumerate(monom):
                if not e:
                    continue
                if g in rules and e >= 2:
                    inner, kind = rules[g]
                    if kind == 2:  # sqrt(x)^e = x^(e//2) · sqrt(x)^(e%2)
                        term = term * inner ** (e // 2) * (gens[g] if e % 2 else one)
                    else:  # abs(x)^e = x^(e − e%2) · abs(x)^(e%2)
                        term = term * inner ** (e - e % 2) * (gens[g] if e % 2 else one)
                else:
                    term = term * gens[g] ** e
            total = total + term
        return total

    return rewritten(value.num) / rewritten(value.den)


def _indistinguishable_from_zero(value: Exact) -> bool:
    """A θ-free, non-rational value whose arb ball holds 0 at 2720 bits (``sin(pi)``).

    sympy evaluates such numbers to an exact 0 (``1/sin(pi)`` is its division by zero).
    """
    if value.free_parameters() or value.rational() is not None:
        return False
    from lpvtool.spec.exact_real import ExactReal

    return ExactReal(value)._cmp(0) == 0


def _finite_ball(value: Exact) -> Any:
    """The arb ball of a θ-free value at 170 bits, or at 680 or 2720 while it is not finite.

    A wide argument (``sin(1e300)`` at 170 bits) encloses to nan; more bits decide it.
    """
    ball = value.enclose({})
    for bits in (680, 2720):
        if ball.is_finite():
            break
        ball = value.enclose({}, bits)
    return ball


def _not_finite_why(value: Exact) -> str:
    """What sympy says of a θ-free value whose ball is not finite, after ``is``.

    ``not real``: a square root, non-integer power or logarithm of a negative number
    (the innermost one decides); ``outside the float64 range``: an exponential of a
    finite number (sympy evaluates ``exp(1e300)``, a finite number); ``not finite``
    otherwise (``log(0)``, ``tan(pi/2)``).
    """
    used = value.used()
    for atom in value.atoms:
        if atom.name not in used or atom.argument is None:
            continue
        inner = _finite_ball(atom.argument)
        if not inner.is_finite():
            return _not_finite_why(atom.argument)
        if atom.function in ("sqrt", "pow", "log") and inner < 0:
            return "not real"
        if atom.function == "exp" or (atom.function == "pow" and inner > 0):
            return "outside the float64 range"
    return "not finite"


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
    return int(total)


def sympy_digits4(value: Any) -> str:
    """``value`` to 4 significant digits as sympy's ``N(value, 4)`` prints a large number.

    ``value`` is a Fraction, or an :class:`~lpvtool.spec.exact_real.ExactReal` (its
    ball's midpoint is rounded).

    ``1.000E+360`` (sympy formats its Float as a Decimal): decimal rounding of the
    exact value, half to even (sympy rounds through 17 bits first, which may differ in
    the last digit on a tie).
    """
    from decimal import Context, Decimal

    if not isinstance(value, Fraction):
        man, exp = value.value.enclose({}).mid().man_exp()
        value = Fraction(int(man)) * Fraction(2) ** int(exp)
    context = Context(prec=4, Emax=10**9, Emin=-(10**9))
    d = context.divide(Decimal(value.numerator), Decimal(value.denominator))
    sign, digits, exponent = d.as_tuple()
    text = "".join(map(str, digits)).ljust(4, "0")
    power = len(digits) - 1 + int(exponent)
    mark = "+" if power >= 0 else "-"
    return f"{'-' if sign else ''}{text[0]}.{text[1:]}E{mark}{abs(power)}"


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
    """The exact integer k-th root of n ≥ 0, or None (Newton's method on integers)."""
    if n < 2:
        return n
    if n.bit_length() > MAX_RATIONAL_BITS * k:
        return None
    r = 1 << -(-n.bit_length() // k)  # ≥ the root
    while True:
        s = ((k - 1) * r + n // r ** (k - 1)) // k
        if s >= r:
            break
        r = s
    return r if r**k == n else None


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
