"""θ-free irrational numbers of the loader's flint pass (``pi/4``, ``sqrt(2)``), without sympy.

A number of the spec (a constant, a parameter bound, a rate, a weight, a pole) that is
not rational is held as an :class:`~lpvtool.numerics.exact.Exact` with θ-free atoms. The
loader needs of it what it needs of a Fraction: ``float()``, comparisons, negation and
subtraction, and the nearest float on either side (the parameter box is rounded outward).
:class:`ExactReal` gives them from arb balls:

* ``float(x)``: the float nearest the ball's midpoint (at 170 bits, sympy's ``float``);
* a comparison is decided on the exact difference when it is rational, else on its arb
  ball at 170, 680 then 2720 bits; a ball that still holds 0 counts as 0 (equal: sympy's
  numeric comparison of such numbers is undecided, and two numbers that agree to 2720
  bits are the same to every float computation that follows);
* :meth:`outward`: the ends of the ball rounded outward (:func:`arb_to_floats`), so the
  box lpvtool certifies contains the declared one.

:func:`rebase` moves a θ-free value to another ring of parameters (a scenario's
``("t",)``, the θ-free ``()``).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from lpvtool.numerics.exact import Atom, Exact, arb_to_floats, exact_number

__all__ = ["ExactReal", "as_number", "rebase"]

_PRECISIONS = (170, 680, 2720)


def _sign(value: Exact) -> int:
    """The sign of a θ-free value: exact when rational, else by arb (0: not told apart)."""
    q = value.rational()
    if q is not None:
        return (q > 0) - (q < 0)
    for bits in _PRECISIONS:
        ball = value.enclose({}, bits)
        if ball > 0:
            return 1
        if ball < 0:
            return -1
    return 0


class ExactReal:
    """A θ-free irrational number, compared and rounded by arb (see the module note)."""

    __slots__ = ("value",)

    def __init__(self, value: Exact) -> None:
        self.value = value

    def _other(self, other: object) -> Exact:
        if isinstance(other, ExactReal):
            return other.value
        if isinstance(other, Fraction | int):
            return exact_number(Fraction(other), self.value.parameters)
        raise TypeError(f"cannot compare an exact number with {type(other).__name__}")

    def _cmp(self, other: object) -> int:
        return _sign(self.value - self._other(other))

    def __lt__(self, other: object) -> bool:
        return self._cmp(other) < 0

    def __le__(self, other: object) -> bool:
        return self._cmp(other) <= 0

    def __gt__(self, other: object) -> bool:
        return self._cmp(other) > 0

    def __ge__(self, other: object) -> bool:
        return self._cmp(other) >= 0

    def __neg__(self) -> ExactReal:
        return ExactReal(-self.value)

    def __sub__(self, other: object) -> ExactReal | Fraction:
        return as_number(self.value - self._other(other))

    def __rsub__(self, other: object) -> ExactReal | Fraction:
        return as_number(self._other(other) - self.value)

    def __float__(self) -> float:
        return float(self.value.enclose({}).mid())

    def outward(self, direction: int) -> float:
        """The float on the ``direction`` side of the number (below for -1, above for +1)."""
        lo, hi = arb_to_floats(self.value.enclose({}))
        return lo if direction < 0 else hi

    def __str__(self) -> str:
        return str(self.value)

    __repr__ = __str__


def as_number(value: Exact) -> ExactReal | Fraction:
    """A θ-free value as a Fraction when rational, else as an :class:`ExactReal`."""
    q = value.rational()
    return q if q is not None else ExactReal(value)


def rebase(value: Exact, parameters: tuple[str, ...]) -> Exact:
    """The θ-free ``value`` over the ring of ``parameters`` (its atoms rebased too)."""
    q = value.rational()
    if q is not None:
        return exact_number(q, parameters)
    if value.free_parameters():
        raise ValueError(f"{value} depends on the parameters")
    import flint

    used = value.used()
    keep = [i for i, a in enumerate(value.atoms) if a.name in used]
    atoms = tuple(_rebased_atom(value.atoms[i], parameters) for i in keep)
    names = parameters + tuple(a.name for a in atoms)
    ctx = flint.fmpq_mpoly_ctx.get(names, "lex")
    old_q = len(value.parameters)
    zeros = (0,) * len(parameters)

    def moved(poly: Any) -> Any:
        terms = {
            zeros + tuple(monom[old_q + i] for i in keep): coeff
            for monom, coeff in zip(poly.monoms(), poly.coeffs(), strict=True)
        }
        return ctx.from_dict(terms) if terms else ctx.from_dict({})

    return Exact(moved(value.num), moved(value.den), parameters, atoms)


def _rebased_atom(atom: Atom, parameters: tuple[str, ...]) -> Atom:
    argument = rebase(atom.argument, parameters) if atom.argument is not None else None
    power = rebase(atom.power, parameters) if atom.power is not None else None
    return Atom(atom.name, atom.function, argument, power)
