"""Exact model entries on python-flint: rational functions of θ with opaque atoms.

An entry of a spec matrix is held as a quotient ``num/den`` of two ``fmpq_mpoly``
(multivariate polynomials with rational coefficients) over one ring whose
generators are the parameters θ_1 … θ_q followed by *atoms*: the non-rational
factors such as ``sin(θ_1)``, ``sqrt(2)`` or ``pi``. flint has no rational-function
type and no symbolic sin or exp, so

* a quotient is kept reduced: ``gcd(num, den) = 1`` and ``den`` monic in the
  ring's monomial order (so two equal rational functions have equal parts);
* an atom is a generator named by its canonical text (``sin(theta)``); its
  definition (the function and its argument, itself an :class:`Exact`) is carried
  with every value that uses it, and it is enclosed with arb and evaluated with
  numpy from that definition.

Nothing here reads text: the spec's own parser (:mod:`lpvtool.spec.exact_expr`)
builds these values from its syntax tree.

Numbers come out of an :class:`Exact` three ways:

* :func:`compile_entries`: float64 evaluation at many points through numpy
  coefficient arrays (the exponents and float coefficients of each part);
* :meth:`Exact.enclose`: a rigorous arb ball at a point of floats (every
  operation of arb is outward rounded), at :data:`ARB_PREC` bits;
* :func:`arb_to_floats`: the ball as a float64 interval ``[lo, hi]``, rounded
  outward from the ball's exact binary midpoint and radius.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import flint
import numpy as np

__all__ = [
    "ARB_PREC",
    "Atom",
    "Exact",
    "arb_to_floats",
    "atom_value",
    "compile_entries",
    "exact_number",
    "exact_rational",
    "exact_symbol",
    "sympy_sum_text",
    "sympy_text",
]

#: Working precision of arb enclosures, in bits (as the 170-bit mpmath intervals).
ARB_PREC = 170

#: The functions an atom may apply: name → (numpy function, arb function).
_FUNCTIONS: dict[str, tuple[Callable[[Any], Any], Callable[[Any], Any]]] = {
    "sin": (np.sin, lambda x: x.sin()),
    "cos": (np.cos, lambda x: x.cos()),
    "tan": (np.tan, lambda x: x.tan()),
    "exp": (np.exp, lambda x: x.exp()),
    "log": (np.log, lambda x: x.log()),
    "sqrt": (np.sqrt, lambda x: x.sqrt()),
    "abs": (np.abs, abs),
    "step": (lambda x: np.heaviside(x, 1.0), lambda x: _arb_step(x)),
}


def _arb_step(x: Any) -> Any:
    """The Heaviside step (step(0) = 1) of a ball: 1 or 0 where decided, else [0, 1]."""
    if x > 0 or x == 0:
        return flint.arb(1)
    if x < 0:
        return flint.arb(0)
    return flint.arb(0.5, 0.5)


@dataclass(frozen=True)
class Atom:
    """An opaque non-rational factor: ``function(argument)``, or ``pi`` (no argument).

    ``power`` is set for ``base**exponent`` with a non-integer exponent: the
    function is then ``"pow"``, ``argument`` the base and ``power`` the exponent.
    """

    name: str
    function: str
    argument: Exact | None = None
    power: Exact | None = None

    def depends_on(self, parameters: Sequence[str]) -> bool:
        """Whether the atom varies with θ (its argument or exponent does)."""
        return any(
            part is not None and part.depends_on(parameters) for part in (self.argument, self.power)
        )


def _ctx(names: tuple[str, ...]) -> Any:
    return flint.fmpq_mpoly_ctx.get(names, "lex")


class Exact:
    """An exact entry ``num/den`` over Q[θ, atoms] (see the module note)."""

    __slots__ = ("atoms", "den", "num", "parameters")

    def __init__(
        self, num: Any, den: Any, parameters: tuple[str, ...], atoms: tuple[Atom, ...]
    ) -> None:
        self.num = num
        self.den = den
        self.parameters = parameters
        self.atoms = atoms

    # -- construction --------------------------------------------------------

    @property
    def names(self) -> tuple[str, ...]:
        """The ring's generators: the parameters, then the atoms."""
        return self.parameters + tuple(a.name for a in self.atoms)

    @classmethod
    def _reduced(
        cls, num: Any, den: Any, parameters: tuple[str, ...], atoms: tuple[Atom, ...]
    ) -> Exact:
        if den.is_zero():
            raise ZeroDivisionError("division by zero")
        if num.is_zero():
            return cls(num, den.context().from_dict({}) + 1, parameters, atoms)
        g = num.gcd(den)
        if not g.is_one():
            num, den = num / g, den / g
        lc = den.leading_coefficient()
        if lc != 1:
            num, den = num / lc, den / lc
        return cls(num, den, parameters, atoms)

    def _lift(self, names: tuple[str, ...], atoms: tuple[Atom, ...]) -> Exact:
        if names == self.names:
            return self
        ctx = _ctx(names)
        return Exact(
            self.num.project_to_context(ctx),
            self.den.project_to_context(ctx),
            self.parameters,
            atoms,
        )

    def _common(self, other: Exact) -> tuple[Exact, Exact]:
        if other.names == self.names:
            return self, other
        if self.parameters != other.parameters:
            raise ValueError("exact entries over different parameters")
        have = {a.name for a in self.atoms}
        atoms = self.atoms + tuple(a for a in other.atoms if a.name not in have)
        names = self.parameters + tuple(a.name for a in atoms)
        return self._lift(names, atoms), other._lift(names, atoms)

    # -- arithmetic ----------------------------------------------------------

    def __add__(self, other: Exact) -> Exact:
        a, b = self._common(other)
        if a.den == b.den:
            return Exact._reduced(a.num + b.num, a.den, a.parameters, a.atoms)
        return Exact._reduced(a.num * b.den + b.num * a.den, a.den * b.den, a.parameters, a.atoms)

    def __sub__(self, other: Exact) -> Exact:
        return self + (-other)

    def __neg__(self) -> Exact:
        return Exact(-self.num, self.den, self.parameters, self.atoms)

    def __mul__(self, other: Exact) -> Exact:
        a, b = self._common(other)
        return Exact._reduced(a.num * b.num, a.den * b.den, a.parameters, a.atoms)

    def __truediv__(self, other: Exact) -> Exact:
        a, b = self._common(other)
        return Exact._reduced(a.num * b.den, a.den * b.num, a.parameters, a.atoms)

    def __pow__(self, exponent: int) -> Exact:
        if exponent >= 0:
            return Exact(self.num**exponent, self.den**exponent, self.parameters, self.atoms)
        return Exact._reduced(
            self.den ** (-exponent), self.num ** (-exponent), self.parameters, self.atoms
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Exact):
            return NotImplemented
        a, b = self._common(other)
        return bool(a.num == b.num and a.den == b.den)

    def __hash__(self) -> int:
        return hash(str(self))

    def __str__(self) -> str:
        num, den = (str(p).replace("^", "**") for p in (self.num, self.den))
        return num if self.den.is_one() else f"({num})/({den})"

    __repr__ = __str__

    # -- structure -----------------------------------------------------------

    def rational(self) -> Fraction | None:
        """The value as a Fraction, when the entry is a rational number."""
        if not (self.num.is_constant() and self.den.is_constant()):
            return None
        n = self.num.leading_coefficient() if not self.num.is_zero() else flint.fmpq(0)
        d = self.den.leading_coefficient()
        return Fraction(int(n.p), int(n.q)) / Fraction(int(d.p), int(d.q))

    def used(self) -> set[str]:
        """The generators that occur in num or den."""
        names = self.names
        out: set[str] = set()
        for part in (self.num, self.den):
            for monom in part.monoms():
                out.update(names[i] for i, e in enumerate(monom) if e)
        return out

    def depends_on(self, parameters: Sequence[str]) -> bool:
        """Whether the entry varies with any of ``parameters`` (directly or in an atom)."""
        return bool(self.free_parameters() & set(parameters))

    def free_parameters(self) -> set[str]:
        """The parameters the entry depends on, through atoms too."""
        used = self.used()
        out = {p for p in self.parameters if p in used}
        for atom in self.atoms:
            if atom.name in used:
                for part in (atom.argument, atom.power):
                    if part is not None:
                        out |= part.free_parameters()
        return out

    def theta_atoms(self) -> list[Atom]:
        """The used atoms that vary with θ (they make the entry non-rational in θ)."""
        used = self.used()
        return [a for a in self.atoms if a.name in used and a.depends_on(self.parameters)]

    def value_at(self, vertex: Sequence[float]) -> Fraction:
        """The exact value at a point of floats (read as the rationals they are).

        Only for an entry rational in θ with rational coefficients (no atom used).
        """
        if self.used() - set(self.parameters):
            raise ValueError(f"{self} has a non-rational factor: enclose it instead")
        return self.value_at_exact([exact_rational(v) for v in vertex])

    def value_at_exact(self, point: Sequence[Any]) -> Fraction:
        """:meth:`value_at` at a point given as flint rationals (:func:`exact_rational`).

        The caller has checked that the entry uses no atom (:meth:`used`).
        """
        full = list(point) + [flint.fmpq(0)] * len(self.atoms)
        r = self.num(*full) / self.den(*full)
        return Fraction(int(r.p), int(r.q))

    # -- enclosures ----------------------------------------------------------

    def enclose(self, point: Mapping[str, Any], prec: int = ARB_PREC) -> Any:
        """A rigorous arb ball of the entry at ``point`` (parameter → float or arb).

        ``prec``: the working precision in bits, of the atoms' arguments too.
        """
        with flint.ctx.workprec(prec):
            values = _arb_generators(self, point, prec)
            n = _arb_poly(self.num, values)
            d = _arb_poly(self.den, values)
            return n / d

    def is_finite_number(self) -> bool:
        """Whether a θ-free entry encloses to a finite real ball."""
        ball = self.enclose({})
        return bool(ball.is_finite())


def _arb_generators(value: Exact, point: Mapping[str, Any], prec: int = ARB_PREC) -> list[Any]:
    out = [flint.arb(point[p]) if p in point else flint.arb("nan") for p in value.parameters]
    for atom in value.atoms:
        out.append(_arb_atom(atom, point, prec))
    return out


def _arb_atom(atom: Atom, point: Mapping[str, Any], prec: int = ARB_PREC) -> Any:
    if atom.function == "pi":
        return flint.arb.pi()
    assert atom.argument is not None
    x = atom.argument.enclose(point, prec)
    if atom.function == "pow":
        assert atom.power is not None
        return (atom.power.enclose(point, prec) * x.log()).exp()
    return _FUNCTIONS[atom.function][1](x)


def _arb_poly(poly: Any, values: list[Any]) -> Any:
    total = flint.arb(0)
    for monom, coeff in zip(poly.monoms(), poly.coeffs(), strict=True):
        term = flint.arb(coeff.p) / flint.arb(coeff.q)
        for v, e in zip(values, monom, strict=True):
            if e:
                term = term * v**e
        total = total + term
    return total


def exact_rational(value: float) -> Any:
    """A float as the flint rational it is exactly (a float64 is a binary fraction)."""
    return flint.fmpq(*Fraction(float(value)).as_integer_ratio())


def arb_to_floats(ball: Any) -> tuple[float, float]:
    """A float64 interval ``[lo, hi]`` containing the arb ``ball`` (outward rounding)."""
    if not ball.is_finite():
        return -math.inf, math.inf
    m_man, m_exp = ball.mid().man_exp()
    r_man, r_exp = ball.rad().man_exp()
    mid = Fraction(int(m_man)) * Fraction(2) ** int(m_exp)
    rad = Fraction(int(r_man)) * Fraction(2) ** int(r_exp)
    return _float_down(mid - rad), _float_up(mid + rad)


def _float_down(x: Fraction) -> float:
    try:
        f = float(x)
    except OverflowError:
        return -math.inf if x < 0 else sys_max()
    if math.isinf(f):
        return f if f < 0 else sys_max()
    return math.nextafter(f, -math.inf) if Fraction(f) > x else f


def _float_up(x: Fraction) -> float:
    return -_float_down(-x)


def sys_max() -> float:
    """The largest finite float64."""
    return float(np.finfo(float).max)


def exact_number(value: Fraction, parameters: tuple[str, ...]) -> Exact:
    """A rational constant over the ring of ``parameters``."""
    ctx = _ctx(parameters)
    num = ctx.from_dict({}) + flint.fmpq(value.numerator, value.denominator)
    return Exact(num, ctx.from_dict({}) + 1, parameters, ())


def exact_symbol(name: str, parameters: tuple[str, ...]) -> Exact:
    """The parameter ``name`` as an entry."""
    ctx = _ctx(parameters)
    return Exact(ctx.gens()[parameters.index(name)], ctx.from_dict({}) + 1, parameters, ())


def atom_value(atom: Atom, parameters: tuple[str, ...]) -> Exact:
    """The atom as an entry (one generator after the parameters)."""
    atoms = (atom,)
    ctx = _ctx(parameters + (atom.name,))
    return Exact(ctx.gens()[len(parameters)], ctx.from_dict({}) + 1, parameters, atoms)


# -- sympy's text of an entry, without sympy ----------------------------------


def sympy_text(entry: Exact) -> str | None:
    """The entry as sympy's ``str`` prints it, when it is one term: c·θ^a / θ^b (else None).

    A rational number prints as ``p`` or ``p/q``; a term as sympy's ``Mul`` does: the
    sign, the numerator's integer and the parameters with positive powers, then ``/``
    and the denominator's integer and parameters (in parentheses when there are two
    or more), each group in the order of the parameters' names (sympy's sort key of
    symbols). Sums and atoms are not printed here (None): sympy orders the terms of a
    sum by rules of its own, which the caller leaves to sympy.
    """
    if entry.atoms and entry.used() - set(entry.parameters):
        return None
    if len(entry.num) > 1 or len(entry.den) != 1:
        return None
    q = entry.rational()
    if q is not None:
        return str(q)
    (num_monom,) = entry.num.monoms()
    (den_monom,) = entry.den.monoms()
    coeff = entry.num.leading_coefficient() / entry.den.leading_coefficient()
    c = Fraction(int(coeff.p), int(coeff.q))
    sign = "-" if c < 0 else ""
    c = abs(c)
    factors = sorted(
        (name, e_num - e_den)
        for name, e_num, e_den in zip(entry.names, num_monom, den_monom, strict=True)
        if e_num != e_den
    )
    if c == 1 and not sign and len(factors) == 1 and factors[0][1] < -1:
        return f"{factors[0][0]}**({factors[0][1]})"  # a Pow, not a Mul
    above = [str(c.numerator)] if c.numerator != 1 else []
    below = [str(c.denominator)] if c.denominator != 1 else []
    for name, power in factors:
        text = name if abs(power) == 1 else f"{name}**{abs(power)}"
        (above if power > 0 else below).append(text)
    top = "*".join(above or ["1"])
    if not below:
        return sign + top
    if len(below) == 1:
        return f"{sign}{top}/{below[0]}"
    return f"{sign}{top}/({'*'.join(below)})"


def sympy_sum_text(entry: Exact) -> str | None:
    """A polynomial entry of two or more terms as sympy's ``str`` prints its expanded form.

    sympy's ``Add`` printer (``Expr.as_ordered_terms``, order None): the terms sorted
    by their exponent vectors over the parameters in name order, largest first
    (``lex``), the constant last, each printed as a ``Mul`` (:func:`sympy_text`) and
    joined by `` + `` / `` - ``; except sympy's one special case, a positive number
    and a negative multiple of one factor, which keeps the number first
    (``1 - 2*theta``). Only for an entry with no atom and denominator 1 (else None);
    the caller must know that sympy's form is the expanded one (a flat sum).
    """
    if entry.used() - set(entry.parameters) or not entry.den.is_one() or len(entry.num) < 2:
        return None
    order = sorted(range(len(entry.parameters)), key=lambda i: entry.parameters[i])
    one = entry.den
    terms = []
    for monom, coeff in zip(entry.num.monoms(), entry.num.coeffs(), strict=True):
        key = tuple(monom[i] for i in order)
        ctx = entry.num.context()
        term = Exact(ctx.from_dict({tuple(monom): coeff}), one, entry.parameters, entry.atoms)
        text = sympy_text(term)
        if text is None:
            return None
        c = Fraction(int(coeff.p), int(coeff.q))
        terms.append((key, c, text))
    terms.sort(key=lambda t: t[0], reverse=True)
    if len(terms) == 2:
        (k1, c1, _), (k0, c0, _) = terms
        if not any(k0) and c0 > 0 and c1 < 0 and sum(1 for e in k1 if e) == 1:
            terms.reverse()
    out = ""
    for i, (_, _, text) in enumerate(terms):
        negative = text.startswith("-")
        body = text[1:] if negative else text
        if i == 0:
            out = ("-" if negative else "") + body
        else:
            out += (" - " if negative else " + ") + body
    return out


# -- float evaluation through coefficient arrays ------------------------------


@dataclass(frozen=True)
class _PolyArrays:
    exponents: np.ndarray  # (terms, generators) int
    coefficients: np.ndarray  # (terms,) float64

    @classmethod
    def of(cls, poly: Any, generators: int) -> _PolyArrays:
        monoms = list(poly.monoms())
        exps = np.array(monoms, dtype=np.int64).reshape(len(monoms), generators)
        coeffs = np.array([_to_float(c) for c in poly.coeffs()], dtype=float)
        return cls(exps, coeffs)

    def __call__(self, columns: np.ndarray) -> np.ndarray:
        # columns: (M, generators); the value Σ_t c_t Π_g x_g^e_tg at every point
        if self.coefficients.size == 0:
            return np.zeros(columns.shape[0])
        powers = np.ones((columns.shape[0], self.coefficients.size))
        for g in range(self.exponents.shape[1]):
            e = self.exponents[:, g]
            if np.any(e):
                powers = powers * columns[:, g : g + 1] ** e
        return powers @ self.coefficients


def _to_float(q: Any) -> float:
    """A rational coefficient rounded to float64 (inf when it overflows)."""
    try:
        return float(Fraction(int(q.p), int(q.q)))
    except OverflowError:
        return math.inf if q > 0 else -math.inf


def compile_entries(
    entries: Sequence[Exact], centre: Sequence[float] | np.ndarray | None = None
) -> Callable[[np.ndarray], np.ndarray]:
    """Compile entries e_1 … e_k of θ into one vectorised float64 function.

    ``f(points)`` with points of shape (M, q) returns shape (M, k); constant entries
    are broadcast. Floating point warnings are silenced: overflow and poles show
    as non-finite values, which the caller must check.

    With a ``centre`` c (the box's, say), each part is expanded exactly in δ = θ − c
    before its coefficients are rounded to float64: on a small box the expanded form in
    θ itself can cancel catastrophically (``(R − p)(E − q) − δ`` near its zero), the
    centred one does not.
    """
    shift = None if centre is None else [Fraction(float(c)) for c in centre]
    plans = [_compile_one(e, shift) for e in entries]
    k = len(plans)

    def evaluate(points: np.ndarray) -> np.ndarray:
        th = np.atleast_2d(np.asarray(points, dtype=float))
        if k == 0:
            return np.zeros((th.shape[0], 0))
        with np.errstate(all="ignore"):
            return np.stack([plan(th) for plan in plans], axis=-1)

    return evaluate


def _shifted(poly: Any, shift: list[Fraction], q: int) -> Any:
    """The polynomial in δ = θ − c: θ_k ↦ δ_k + c_k, exactly (atoms unchanged)."""
    gens = poly.context().gens()
    args = [g + flint.fmpq(c.numerator, c.denominator) for g, c in zip(gens, shift, strict=False)]
    return poly.compose(*args, *gens[q:]) if gens else poly


def _compile_one(entry: Exact, shift: list[Fraction] | None) -> Callable[[np.ndarray], np.ndarray]:
    generators = len(entry.names)
    q = len(entry.parameters)
    num_p, den_p = entry.num, entry.den
    if shift is not None and any(shift):
        num_p, den_p = _shifted(num_p, shift, q), _shifted(den_p, shift, q)
    num = _PolyArrays.of(num_p, generators)
    den = None if den_p.is_one() else _PolyArrays.of(den_p, generators)
    atoms = [_compile_atom(a, shift) for a in entry.atoms]
    offset = None if shift is None else np.array([float(c) for c in shift])

    def evaluate(th: np.ndarray) -> np.ndarray:
        columns = th if offset is None else th - offset
        if atoms:
            columns = np.column_stack([columns, *(f(th) for f in atoms)])
        value = num(columns)
        return value if den is None else value / den(columns)

    return evaluate


def _compile_atom(atom: Atom, shift: list[Fraction] | None) -> Callable[[np.ndarray], np.ndarray]:
    if atom.function == "pi":
        return lambda th: np.full(th.shape[0], math.pi)
    assert atom.argument is not None
    arg = _compile_one(atom.argument, shift)
    if atom.function == "pow":
        assert atom.power is not None
        power = _compile_one(atom.power, shift)
        return lambda th: np.power(arg(th), power(th))
    fn = _FUNCTIONS[atom.function][0]
    return lambda th: fn(arg(th))
