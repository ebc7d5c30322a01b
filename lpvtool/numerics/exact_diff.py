"""Exact derivatives of exact entries (python-flint), for bounds of ∂f/∂θ over a box.

d(num/den)/dθ_k = (num'·den − num·den')/den², with num' = Σ_g ∂num/∂g · dg/dθ_k over the
ring's generators g (fmpq_mpoly ``derivative``, exact): dθ_j/dθ_k = [j = k], and an
atom's derivative by the chain rule, itself an exact entry over new atoms
(sin u → cos(u)·u′, sqrt u → u′/(2 sqrt u), exp u → exp(u)·u′, log u → u′/u,
u**y → y·u**y·u′/u for a rational y, tan u → (1 + tan² u)·u′). ``abs`` and
``step`` have no derivative here (:class:`NoDerivative`; the caller assumes nothing).

Used by :mod:`lpvtool.lmi.pdlf.rate_map` (the rates of ξ = f(θ), Remark 2.1.1) and
:mod:`lpvtool.plant.exact_cover` (affine images of factors). No text is parsed.
"""

from __future__ import annotations

from fractions import Fraction

from lpvtool.numerics.exact import Atom, Exact, atom_value, exact_number

__all__ = ["NoDerivative", "derivative", "generator_derivative"]


class NoDerivative(Exception):
    """An atom whose derivative this module does not build (abs, step)."""


def _part(poly: object, like: Exact) -> Exact:
    one = like.den.context().from_dict({}) + 1
    return Exact._reduced(poly, one, like.parameters, like.atoms)


def generator_derivative(entry: Exact, g: int) -> Exact:
    """∂entry/∂(generator g), the atoms held as independent variables (exact)."""
    dn = entry.num.derivative(g)
    dd = entry.den.derivative(g)
    top = dn * entry.den - entry.num * dd
    return Exact._reduced(top, entry.den * entry.den, entry.parameters, entry.atoms)


def derivative(entry: Exact, name: str) -> Exact:
    """D entry / d θ_name, exactly (through the atoms by the chain rule).

    Raises
    ------
    NoDerivative
        If a used atom that depends on θ_name is ``abs`` or ``step``.
    """
    zero = exact_number(Fraction(0), entry.parameters)
    total = zero
    used = entry.used()
    for g, gen in enumerate(entry.names):
        if gen not in used:
            continue
        if g < len(entry.parameters):
            if gen != name:
                continue
            inner: Exact | None = None
        else:
            atom = entry.atoms[g - len(entry.parameters)]
            if not atom.depends_on((name,)):
                continue
            inner = _atom_derivative(atom, name, entry.parameters)
        partial = generator_derivative(entry, g)
        total = total + (partial if inner is None else partial * inner)
    return total


def _atom_derivative(atom: Atom, name: str, parameters: tuple[str, ...]) -> Exact:
    f = atom.function
    if f in ("abs", "step"):
        raise NoDerivative(atom.name)
    assert atom.argument is not None
    u = atom.argument
    du = derivative(u, name)
    self_value = atom_value(atom, parameters)

    def new(fn: str) -> Exact:
        return atom_value(Atom(f"{fn}({u})", fn, u), parameters)

    if f == "sin":
        return new("cos") * du
    if f == "cos":
        return -(new("sin") * du)
    if f == "tan":
        return (exact_number(Fraction(1), parameters) + self_value * self_value) * du
    if f == "exp":
        return self_value * du
    if f == "log":
        return du / u
    if f == "sqrt":
        return du / (exact_number(Fraction(2), parameters) * self_value)
    if f == "pow":
        assert atom.power is not None
        if atom.power.free_parameters():
            raise NoDerivative(atom.name)
        return atom.power * self_value * du / u
    raise NoDerivative(atom.name)
