"""Exact values printed as sympy's ``str`` prints them, without sympy.

:func:`factor_text` prints monomials, flat polynomials
(:func:`lpvtool.numerics.exact.sympy_sum_text`), quotients c·m/(sum), (sum)/monomial,
(sum)/(sum), and one function of such a value as sympy's ``str`` does (checked against
sympy in ``tests/peers/test_exact_cover_peer.py``); any other form prints in the exact
layer's own reduced form, flint's ``(num)/(den)``. Used by the covering's report, the
exported schedulings and ``LPVModel.entry_texts``.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from lpvtool.numerics.exact import Exact, atom_value, sympy_sum_text, sympy_text

__all__ = ["factor_text", "sympy_like"]


def _one(like: Exact) -> Any:
    return like.den.context().from_dict({}) + 1


def factor_text(value: Exact) -> str:
    """The value as sympy's ``str`` prints it, for the forms of the module note; else flint's."""
    text = sympy_like(value)
    return text if text is not None else str(value)


def sympy_like(value: Exact) -> str | None:
    """Sympy's ``str`` of ``value`` for the forms of the module note, else None."""
    text = sympy_text(value) or sympy_sum_text(value)
    if text is not None:
        return text
    atoms = value.used() - set(value.parameters)
    if not atoms and not value.den.is_one():  # a quotient: sympy prints top/bottom
        one = _one(value)
        num = Exact(value.num, one, value.parameters, value.atoms)
        den = Exact(value.den, one, value.parameters, value.atoms)
        if len(value.num) == 1 and len(value.den) > 1:
            return _over_sum(value, den)
        if len(value.num) == 1:
            top = sympy_text(num)
        else:
            top = None if sympy_sum_text(num) is None else f"({sympy_sum_text(num)})"
        below = sympy_sum_text(den) if len(value.den) > 1 else sympy_text(den)
        if top is None or below is None:
            return None
        if len(value.den) > 1 or "*" in below.replace("**", ""):  # E*R, not E**2
            below = f"({below})"
        return f"{top}/{below}"
    if len(atoms) == 1 and value.num.is_constant() and len(value.den) == 1:  # c/atom
        inverse = Exact(value.den, _one(value), value.parameters, value.atoms)
        below = sympy_like(inverse) if inverse.used() == atoms else None
        c = value.num.leading_coefficient()
        if below is not None and "*" not in below.replace("**", "") and c in (1, -1):
            return f"{'-' if c == -1 else ''}1/{below}"
        return None
    if len(atoms) == 1 and len(value.num) == 1 and value.den.is_one():
        (atom,) = [a for a in value.atoms if a.name in atoms]
        if value.num.monoms()[0][value.names.index(atom.name)] != 1:
            return None
        if value != atom_value(atom, value.parameters) or atom.argument is None:
            return None
        if atom.function in ("sin", "cos", "tan", "exp", "log", "sqrt"):
            inner = sympy_like(atom.argument)
            return None if inner is None else f"{atom.function}({inner})"
    return None


def _over_sum(value: Exact, den: Exact) -> str | None:
    """c·m / (sum) as sympy's ``Mul`` prints it: p·m / (q·(sum)), the integers first."""
    below = sympy_sum_text(den)
    if below is None:
        return None
    coeff = value.num.leading_coefficient()
    c = Fraction(int(coeff.p), int(coeff.q))
    one = _one(value)
    ctx = value.num.context()
    monomial = Exact(ctx.from_dict({value.num.monoms()[0]: 1}), one, value.parameters, value.atoms)
    factors = sympy_text(monomial)
    if factors is None:
        return None
    above = [str(abs(c.numerator))] if abs(c.numerator) != 1 else []
    above += [] if factors == "1" else [factors]
    under = ([str(c.denominator)] if c.denominator != 1 else []) + [f"({below})"]
    bottom = under[0] if len(under) == 1 else f"({'*'.join(under)})"
    return f"{'-' if c < 0 else ''}{'*'.join(above) or '1'}/{bottom}"
