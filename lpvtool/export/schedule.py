"""ξ = f(θ): the controller's coordinates computed from the measured parameters θ.

With declared ``scheduling:`` variables or ``--cover``'s fictitious parameters the
controller interpolates over ξ = (kept θ, ρ_1, …) (Remark 2.1.1,
:class:`lpvtool.plant.cover.Covering`), so the exported code computes ξ from θ first.

Each expression is written out once, by :func:`expression_code`, as one tree of
+, −, ×, ÷ in a fixed order, for C and for Python alike: a product is its
numerator's factors multiplied left to right, divided by its denominator's; an
integer power is a repeated product; a rational p/q is the division of two exact
doubles (correctly rounded, as ``float(p/q)``). Numpy evaluates the very Python text
(:meth:`Scheduling.evaluate`), so C, Python and lpvtool's reference give the same
bits. lpvtool's own ξ (``Covering.schedule``, through ``sympy.lambdify``) may order
a product of three or more factors differently; the tests compare the two on the
shipped specs. Anything else (functions, non-integer powers, floats) is refused.
"""

from __future__ import annotations

import functools
import operator
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Literal, cast

import numpy as np

from lpvtool.errors import UsageError
from lpvtool.numerics.arrays import readonly

if TYPE_CHECKING:
    import sympy

__all__ = ["ExpressionCode", "Scheduling", "expression_code"]

Language = Literal["c", "python"]

#: Integers above this are not all exact doubles.
_EXACT_INTEGER = 2**53


@dataclass(frozen=True)
class ExpressionCode:
    """One expression as C and as Python text (the same tree), and its operation count."""

    c: str
    python: str
    flops: int


class _Printer:
    """The fixed tree of one expression; θ_j is ``t[j]`` in both languages."""

    def __init__(self, symbols: Sequence[sympy.Symbol], what: str) -> None:
        self.index = {s: j for j, s in enumerate(symbols)}
        self.what = what
        self.flops = 0

    def refuse(self, part: sympy.Basic) -> UsageError:
        return UsageError(
            f"{self.what}: export writes scheduling expressions of +, −, ×, ÷, integer "
            f"powers and exact numbers only; found {part} (export the spec without this "
            "scheduling variable, or write it without functions or non-integer powers)"
        )

    def number(self, value: int, lang: Language) -> str:
        if abs(value) > _EXACT_INTEGER:
            raise UsageError(f"{self.what}: the integer {value} is not exact in double")
        x = float(value)
        return x.hex() if lang == "c" else repr(x)

    def emit(self, e: sympy.Basic, lang: Language) -> str:
        import sympy

        if isinstance(e, sympy.Symbol):
            if e not in self.index:
                raise self.refuse(e)
            return f"t[{self.index[e]}]"
        if isinstance(e, sympy.Integer):
            return "(" + self.number(int(e), lang) + ")"
        if isinstance(e, sympy.Rational):
            self.flops += 1
            return f"({self.number(int(e.p), lang)} / {self.number(int(e.q), lang)})"
        if isinstance(e, sympy.Add):
            terms = [self.emit(a, lang) for a in e.args]
            self.flops += len(terms) - 1
            return "(" + " + ".join(terms) + ")"
        if isinstance(e, sympy.Mul):
            return self.product(e.args, lang)
        if isinstance(e, sympy.Pow) and e.exp.is_Integer:
            return self.product((e,), lang)
        raise self.refuse(e)

    def power(self, base: sympy.Basic, n: int, lang: Language) -> list[str]:
        if n > 64:
            raise self.refuse(base**n)
        return [self.emit(base, lang)] * n

    def product(self, factors: Sequence[sympy.Basic], lang: Language) -> str:
        import sympy

        num: list[str] = []
        den: list[str] = []
        for f in factors:
            if isinstance(f, sympy.Pow) and f.exp.is_Integer:
                n = int(f.exp)
                (num if n > 0 else den).extend(self.power(f.base, abs(n), lang))
            else:
                num.append(self.emit(f, lang))
        one = self.number(1, lang)
        self.flops += max(len(num) - 1, 0) + max(len(den) - 1, 0) + (1 if den else 0)
        top = " * ".join(num) if num else one
        if not den:
            return f"({top})"
        return f"({top} / ({' * '.join(den)}))"


def expression_code(
    expr: sympy.Expr, symbols: Sequence[sympy.Symbol], *, what: str
) -> ExpressionCode:
    """The C and Python text of ``expr`` in θ_j = ``t[j]`` (``symbols`` in θ order).

    Raises
    ------
    UsageError
        If ``expr`` has a function, a non-integer power, a float or a symbol that is
        not among ``symbols``; the message names ``what``.
    """
    import sympy  # only with a scheduling: ξ(θ) are the covering's sympy expressions

    if expr.atoms(sympy.Float):
        raise _Printer(symbols, what).refuse(next(iter(expr.atoms(sympy.Float))))
    c_printer = _Printer(symbols, what)
    c = c_printer.emit(expr, "c")
    py_printer = _Printer(symbols, what)
    py = py_printer.emit(expr, "python")
    return ExpressionCode(c, py, c_printer.flops)


@dataclass(frozen=True, eq=False)
class Scheduling:
    """θ's names and box, and ξ_k = expressions[k](θ) for the controller's coordinates."""

    parameters: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    coordinates: tuple[str, ...]
    expressions: tuple[sympy.Expr, ...]
    #: The C and Python text of every ξ_k (:func:`expression_code`).
    codes: tuple[ExpressionCode, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        lower = readonly(np.asarray(self.lower, dtype=float).ravel())
        upper = readonly(np.asarray(self.upper, dtype=float).ravel())
        q = len(self.parameters)
        if lower.shape != (q,) or upper.shape != (q,) or not np.all(lower < upper):
            raise UsageError(f"Scheduling: expected {q} bounds with min < max")
        if len(self.coordinates) != len(self.expressions):
            raise UsageError("Scheduling: expected one expression per coordinate")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        if not all(_is_exact(e) for e in self.expressions):
            import sympy

            if not all(isinstance(e, sympy.Expr) for e in self.expressions):
                raise UsageError("Scheduling: expected parsed expressions (never text)")
        # fails early, with the variable's name, on what cannot be exported
        object.__setattr__(
            self, "codes", tuple(self._code(k) for k in range(len(self.coordinates)))
        )

    @property
    def symbols(self) -> tuple[sympy.Symbol, ...]:
        """θ as sympy symbols (real), in order."""
        import sympy

        return tuple(sympy.Symbol(n, real=True) for n in self.parameters)

    @property
    def exact(self) -> bool:
        """Whether the expressions are exact values (python-flint), not sympy's."""
        return all(_is_exact(e) for e in self.expressions)

    @property
    def texts(self) -> tuple[str, ...]:
        """Each ξ_k as sympy's ``str`` prints it (for comments and the lookup form)."""
        if not self.exact:
            return tuple(str(e) for e in self.expressions)
        from lpvtool.numerics.exact_text import factor_text

        return tuple(factor_text(e) for e in self.expressions)

    def _code(self, k: int) -> ExpressionCode:
        what = f"scheduling coordinate {self.coordinates[k]} = {self.texts[k]}"
        if self.exact:
            return exact_expression_code(self.expressions[k], self.parameters, what=what)
        return expression_code(self.expressions[k], self.symbols, what=what)

    def float_errors(self, unit: float) -> np.ndarray:
        """First-order bounds |ξ_k,float − ξ_k| over the box, per coordinate (float build).

        Walks the written Python text of each ξ_k (:func:`float_error_of`): the very
        operations, in the very order, that the generated code runs.
        """
        box = list(zip(self.lower.tolist(), self.upper.tolist(), strict=True))
        return np.array([float_error_of(code.python, box, unit) for code in self.codes])

    def evaluate(self, theta: np.ndarray) -> np.ndarray:
        """ξ at θ (M, q) already clipped onto the box, by numpy, in the written code's order.

        :func:`_value` walks the tree that :class:`_Printer` writes, operation by
        operation (sums and products left to right, one division by the product of the
        denominators), so the result is the generated code's, bit for bit; no text is
        evaluated.
        """
        t = [np.asarray(col, dtype=float) for col in np.atleast_2d(theta).T]
        exact = self.exact
        index = {} if exact else {s: j for j, s in enumerate(self.symbols)}
        columns = []
        with np.errstate(all="ignore"):
            for k, e in enumerate(self.expressions):
                if exact:
                    tree = exact_tree(e, self.parameters, self.coordinates[k])
                    value = tree_value(tree, t)
                else:
                    value = _value(e, t, index)
                columns.append(np.broadcast_to(np.asarray(value, dtype=float), t[0].shape))
        return np.stack(columns, axis=-1)


def _value(e: sympy.Basic, t: Sequence[np.ndarray], index: dict[sympy.Symbol, int]) -> Any:
    """The value of ``e`` at θ = ``t``, in the operation order of :meth:`_Printer.emit`."""
    import sympy

    if isinstance(e, sympy.Symbol):
        return t[index[e]]
    if isinstance(e, sympy.Integer):
        return float(int(e))
    if isinstance(e, sympy.Rational):
        return float(int(e.p)) / float(int(e.q))
    if isinstance(e, sympy.Add):
        return functools.reduce(operator.add, (_value(a, t, index) for a in e.args))
    factors = e.args if isinstance(e, sympy.Mul) else (e,)
    num: list[Any] = []
    den: list[Any] = []
    for f in factors:
        if isinstance(f, sympy.Pow) and f.exp.is_Integer:
            n = int(f.exp)
            (num if n > 0 else den).extend([_value(f.base, t, index)] * abs(n))
        else:
            num.append(_value(f, t, index))
    top = functools.reduce(operator.mul, num) if num else 1.0
    return top / functools.reduce(operator.mul, den) if den else top


def float_error_of(python: str, box: Sequence[tuple[float, float]], unit: float) -> float:
    """A first-order bound on |f_float(t) − f(t)| over the box t ∈ Π [lo_j, hi_j].

    ``python`` is the written text of one coordinate (:class:`_Printer`): +, −, ×, ÷ of
    ``t[j]`` and exact doubles. It is read with :func:`ast.parse` (never evaluated) and
    each node gets an interval of its exact value over the box and an error bound ε
    under the standard model fl(a ∘ b) = (a' ∘ b')(1 + δ), |δ| ≤ u (Higham, §2.2):

    - t_j: ε = u·max|t_j| (the box's bounds rounded to float32 move a clipped θ_j);
    - a constant c: ε = u|c| (rounded to float32), 0 if it is a float32;
    - a ± b: ε_a + ε_b + u·(max|a ± b| + ε_a + ε_b);
    - a·b: |a| ε_b + |b| ε_a + ε_a ε_b, plus u times the result's bound;
    - a / b (0 ∉ b, min|b| > ε_b): (ε_a + max|a/b| ε_b) / (min|b| − ε_b), plus u times the
      result's bound;

    and one u·max|f| more for storing a value computed in double (a double literal
    promotes the operation) into the float ξ. Intervals are float64 interval arithmetic
    widened by 2⁻⁴⁰ relative; the bound is first-order in that sense, as
    :meth:`lpvtool.export.ScheduledLaw.float_error_factor` is.
    """
    import ast

    slack = 1 + 2.0**-40

    def hull(values: Sequence[float]) -> tuple[float, float]:
        lo, hi = min(values), max(values)
        return lo - abs(lo) * 2.0**-40, hi + abs(hi) * 2.0**-40

    def mag(r: tuple[float, float]) -> float:
        return max(abs(r[0]), abs(r[1]))

    def walk(node: ast.AST) -> tuple[tuple[float, float], float]:
        if isinstance(node, ast.Subscript):
            assert isinstance(node.slice, ast.Constant)
            lo, hi = box[int(cast(int, node.slice.value))]
            return (lo, hi), unit * max(abs(lo), abs(hi))
        if isinstance(node, ast.Constant):
            c = float(cast(float, node.value))
            exact = float(np.float32(c)) == c
            return (c, c), 0.0 if exact else unit * abs(c)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            (lo, hi), e = walk(node.operand)
            return (-hi, -lo), e
        if not isinstance(node, ast.BinOp):
            raise UsageError(f"float bound: unexpected {ast.dump(node)} in {python}")
        (al, ah), ea = walk(node.left)
        (bl, bh), eb = walk(node.right)
        if isinstance(node.op, (ast.Add, ast.Sub)):
            r = hull([al + bl, ah + bh] if isinstance(node.op, ast.Add) else [al - bh, ah - bl])
            e = ea + eb
        elif isinstance(node.op, ast.Mult):
            r = hull([al * bl, al * bh, ah * bl, ah * bh])
            e = mag((al, ah)) * eb + mag((bl, bh)) * ea + ea * eb
        elif isinstance(node.op, ast.Div):
            b_min = 0.0 if bl <= 0 <= bh else min(abs(bl), abs(bh))
            if b_min <= eb:
                raise UsageError(
                    f"--precision float: a divisor of {python} comes within its rounding "
                    "error of 0 on the box; no float32 bound, export it in double"
                )
            r = hull([al / bl, al / bh, ah / bl, ah / bh])
            e = (ea + mag(r) * eb) / (b_min - eb)
        else:
            raise UsageError(f"float bound: unexpected operator in {python}")
        return r, (e + unit * (mag(r) + e)) * slack

    tree = ast.parse(python, mode="eval")
    r, e = walk(tree.body)
    return (e + unit * (mag(r) + e)) * slack


# -- ξ_k as exact values (python-flint), without sympy --------------------------

#: A node of the written tree: ("sym", j), ("int", n), ("rat", p, q), ("add", nodes),
#: ("prod", numerator nodes, denominator nodes).
Tree = tuple[Any, ...]


def _is_exact(value: object) -> bool:
    from lpvtool.numerics.exact import Exact

    return isinstance(value, Exact)


def exact_tree(value: Any, parameters: Sequence[str], what: str) -> Tree:
    """The tree sympy's reading of the same value has, where its form is the reduced one.

    A term c·Π θ^a / Π θ^b is sympy's ``Mul``: the coefficient (unless 1), then the
    factors in name order, the negative powers below; a lone parameter is itself; a
    sum lists its terms by total degree, then by the names' exponents, largest first
    (``1 + R + T + E**2``, as sympy's ``Add`` holds them);
    a quotient by a polynomial is its numerator over that sum (``(E + 1)/(R*T)`` as
    written). Where sympy keeps a written form that is not the reduced one (a sum of
    fractions), the tree is the reduced one's: the values agree within rounding, not
    bit for bit. Atoms (functions, non-integer powers) are refused, as by the sympy path.
    """
    if value.used() - set(value.parameters):
        raise UsageError(
            f"{what}: export writes scheduling expressions of +, −, ×, ÷, integer powers and "
            "exact numbers only; found a function or a non-integer power (export the spec "
            "without this scheduling variable, or write it without them)"
        )
    index = {p: parameters.index(p) for p in value.parameters if p in parameters}
    names = value.parameters
    order = sorted(range(len(names)), key=lambda i: names[i])
    den_terms = list(zip(value.den.monoms(), value.den.coeffs(), strict=True))
    num_terms = list(zip(value.num.monoms(), value.num.coeffs(), strict=True))

    def sym(i: int) -> Tree:
        if names[i] not in index:
            raise UsageError(f"{what}: {names[i]} is not a parameter of the box")
        return ("sym", index[names[i]])

    def number(c: Fraction) -> Tree:
        return ("int", c.numerator) if c.denominator == 1 else ("rat", c.numerator, c.denominator)

    def term(monom: Sequence[int], c: Fraction, below: Sequence[int] = ()) -> Tree:
        above = [sym(i) for i in order for _ in range(int(monom[i]))]
        under = [sym(i) for i in order for _ in range(int(below[i]) if below else 0)]
        if c == 1 and len(above) == 1 and not under:
            return above[0]
        if not above and not under:
            return number(c)
        return ("prod", ([] if c == 1 else [number(c)]) + above, under)

    def total(terms: list[tuple[Any, Any]]) -> Tree:
        keyed = sorted(terms, key=lambda t: (sum(t[0]), [-t[0][i] for i in order]))
        nodes = [term(m, _fraction(c)) for m, c in keyed]
        return nodes[0] if len(nodes) == 1 else ("add", nodes)

    if value.den.is_one():
        return total(num_terms)
    if len(den_terms) == 1 and len(num_terms) == 1:
        (m_num, c_num), (m_den, c_den) = num_terms[0], den_terms[0]
        return term(m_num, _fraction(c_num) / _fraction(c_den), m_den)
    top = total(num_terms)
    bottom = total(den_terms)
    monomial = bottom[0] == "prod" and not bottom[2]  # θ_1 θ_2: its factors, as sympy's Pows
    under = list(bottom[1]) if monomial else [bottom]
    if top[0] == "prod" and not top[2]:
        return ("prod", list(top[1]), under)
    return ("prod", [] if top == ("int", 1) else [top], under)


def _fraction(q: Any) -> Fraction:
    return Fraction(int(q.p), int(q.q))


def emit_tree(tree: Tree, printer: _Printer, lang: Language) -> str:
    """The text of a tree, as :meth:`_Printer.emit` writes sympy's (the same rules)."""
    kind = tree[0]
    if kind == "sym":
        return f"t[{tree[1]}]"
    if kind == "int":
        return "(" + printer.number(int(tree[1]), lang) + ")"
    if kind == "rat":
        printer.flops += 1
        return f"({printer.number(int(tree[1]), lang)} / {printer.number(int(tree[2]), lang)})"
    if kind == "add":
        terms = [emit_tree(t, printer, lang) for t in tree[1]]
        printer.flops += len(terms) - 1
        return "(" + " + ".join(terms) + ")"
    num = [emit_tree(t, printer, lang) for t in tree[1]]
    den = [emit_tree(t, printer, lang) for t in tree[2]]
    one = printer.number(1, lang)
    printer.flops += max(len(num) - 1, 0) + max(len(den) - 1, 0) + (1 if den else 0)
    top = " * ".join(num) if num else one
    if not den:
        return f"({top})"
    return f"({top} / ({' * '.join(den)}))"


def tree_value(tree: Tree, t: Sequence[np.ndarray]) -> Any:
    """The value of a tree at θ = ``t``, in the operation order :func:`emit_tree` writes."""
    kind = tree[0]
    if kind == "sym":
        return t[int(tree[1])]
    if kind == "int":
        return float(int(tree[1]))
    if kind == "rat":
        return float(int(tree[1])) / float(int(tree[2]))
    if kind == "add":
        return functools.reduce(operator.add, (tree_value(x, t) for x in tree[1]))
    num = [tree_value(x, t) for x in tree[1]]
    den = [tree_value(x, t) for x in tree[2]]
    top = functools.reduce(operator.mul, num) if num else 1.0
    return top / functools.reduce(operator.mul, den) if den else top


def exact_expression_code(value: Any, parameters: Sequence[str], *, what: str) -> ExpressionCode:
    """:func:`expression_code` of an exact value (no sympy)."""
    tree = exact_tree(value, parameters, what)
    c_printer = _Printer((), what)
    c = emit_tree(tree, c_printer, "c")
    py = emit_tree(tree, _Printer((), what), "python")
    return ExpressionCode(c, py, c_printer.flops)
