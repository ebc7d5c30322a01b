"""The covering of Remark 2.1.1 on exact entries (python-flint): no sympy, no mpmath.

The same construction as :mod:`lpvtool.plant.cover` (whose docstring states the two
facts soundness rests on), on the model's :class:`~lpvtool.numerics.exact.Exact`
entries:

* **Factors.** An entry ``num/den`` (reduced) is split into the terms of ``num``,
  each over ``den``: when ``den`` is a monomial, each term is one monomial with
  negative powers, c·Π g^e over the ring's generators (parameters and atoms);
  otherwise the term is c·Π g^e · 1/den. A factor is offending when it depends on θ
  and is not a bare parameter: θ^e (e ≠ 1), an atom of θ to any power, 1/den. This is
  what ``sympy.expand`` gives (it distributes the numerator and expands the
  denominator); its term and factor order is sympy's own, here the ring's (monomials
  in lex order, generators parameters first, 1/den last), so on an entry with several
  offending factors the numbering ρ_1, ρ_2 … may differ from sympy's.
* **Affine images** (s_j = c·s_k + d, rational c ≠ 0 and d), decided exactly with the
  atoms held as independent variables: c = ∂s_j/∂g / ∂s_k/∂g for a generator g on which
  s_k depends, and s_j − c·s_k must reduce to a rational number. An identity in free
  variables holds for every value of the atoms, so a merge is sound; it can miss one
  that needs an identity between atoms (√(2x) = √2·√x), which then keeps its own ρ.
* **Declared scheduling variables.** A definition that is one monomial c·Π g^a is
  substituted into each term as sympy's ``subs`` does (the largest power m with
  e − m·a of the same signs); another (1/(E + R), √(…)) replaces the factors equal to
  it or to one of its integer powers. A term left with an offending factor that
  matches nothing is not rewritten here (:class:`NotCovered`; the sympy path does it).
* **Bounds** of each ρ_k: :func:`lpvtool.numerics.boxes.exact_float_bounds` (exact
  rational interval arithmetic, arb for the atoms), widened by one ulp.

The report prints a factor as sympy's ``str`` does (:func:`factor_text`) for the forms
the shipped specs use (monomials, 1/polynomial, one function of a polynomial); others
print in the ring's own form.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING, Any

import flint
import numpy as np

from lpvtool.errors import ModelError
from lpvtool.numerics.exact import (
    Atom,
    Exact,
    exact_number,
    exact_symbol,
)
from lpvtool.numerics.exact_text import factor_text
from lpvtool.plant.polytope import Polytope

if TYPE_CHECKING:
    from lpvtool.plant.model import LPVModel

__all__ = [
    "ExactCovering",
    "NotCovered",
    "exact_affine_image",
    "exact_auto_cover",
    "exact_factors",
    "exact_interval_bounds",
    "exact_schedule_model",
    "factor_text",
]


class NotCovered(Exception):
    """What this module does not rewrite exactly (the sympy path of ``cover`` does)."""


@dataclass(frozen=True)
class ExactCovering:
    """The rewritten model and what :class:`lpvtool.plant.cover.Covering` records of it."""

    model: LPVModel
    #: (name, definition in θ, lower, upper), rigorous bounds.
    fictitious: tuple[tuple[str, Exact, float, float], ...]
    declared: bool
    kept: tuple[str, ...]
    dropped: tuple[str, ...]
    coordinates: tuple[str, ...]
    original_vertices: int
    merged: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class _Term:
    """One term of an entry: constant × bare parameters × offending factors."""

    constant: Exact  # θ-free: a rational, or θ-free atoms
    bare: tuple[str, ...]  # parameters to the power 1
    factors: tuple[Exact, ...]  # offending, in the ring's order
    rhos: tuple[tuple[str, int], ...] = ()  # one-monomial definitions taken out: (ρ, power)


def _one(like: Exact) -> Any:
    return like.den.context().from_dict({}) + 1


def _monomial(entry: Exact, exps: Sequence[int], coeff: Any) -> Exact:
    ctx = entry.num.context()
    return Exact._reduced(
        ctx.from_dict({tuple(abs(e) if e > 0 else 0 for e in exps): coeff}),
        ctx.from_dict({tuple(-e if e < 0 else 0 for e in exps): 1}),
        entry.parameters,
        entry.atoms,
    )


#: A one-monomial definition ρ = c0·Π g^a: (ρ, a over the entry's ring, c0).
_Monomial = tuple[str, tuple[int, ...], Fraction]


def _terms(entry: Exact, monomials: Sequence[_Monomial] = ()) -> list[_Term]:
    """The terms of the expanded entry (see the module note), the ``monomials`` taken out.

    With a polynomial denominator and a numerator of higher degree, the entry is also
    split as quotient + remainder/den (num = quotient·den + remainder, flint's divmod),
    as a written sum p + 1/(p + 1) has it; that split is used when it needs fewer
    distinct offending factors, then fewer bare parameters (ties: the plain split).
    """
    plain = _split(entry, monomials, False)
    if len(entry.den) == 1 or entry.num.total_degree() <= entry.den.total_degree():
        return plain
    divided = _split(entry, monomials, True)

    def cost(terms: list[_Term]) -> tuple[int, int]:
        found: list[Exact] = []
        for t in terms:
            found += [f for f in t.factors if not any(f == g for g in found)]
        return len(found), len({p for t in terms for p in t.bare})

    return divided if cost(divided) < cost(plain) else plain


def _split(entry: Exact, monomials: Sequence[_Monomial], divide: bool) -> list[_Term]:
    """The terms of num over den (``divide``: of quotient, then of remainder over den)."""
    q = len(entry.parameters)
    den_monomial = len(entry.den) == 1
    den_exps = list(entry.den.monoms()[0]) if den_monomial else [0] * len(entry.names)
    theta_atoms = {a.name for a in entry.theta_atoms()}
    inverse = None
    if not den_monomial:
        inverse = Exact._reduced(_one(entry), entry.den, entry.parameters, entry.atoms)
    parts = [(entry.num, inverse)]
    if divide:
        quotient, remainder = divmod(entry.num, entry.den)
        parts = [(quotient, None), (remainder, inverse)]
    listed = [
        (monom, coeff, over)
        for poly, over in parts
        for monom, coeff in zip(poly.monoms(), poly.coeffs(), strict=True)
    ]
    out = []
    for monom, coeff, over in listed:
        exps = [int(a) - int(b) for a, b in zip(monom, den_exps, strict=True)]
        taken: list[tuple[str, int]] = []
        for rho, a, c0 in monomials:  # sympy's subs of a monomial: its largest power m
            powers = [e // x if e * x > 0 else 0 for e, x in zip(exps, a, strict=True) if x]
            m = min(powers) if powers else 0
            if m >= 1:
                exps = [e - m * x for e, x in zip(exps, a, strict=True)]
                coeff = coeff / flint.fmpq(c0.numerator, c0.denominator) ** m
                taken.append((rho, m))
        const = [0] * len(exps)
        bare: list[str] = []
        factors: list[Exact] = []
        for g, e in enumerate(exps):
            if not e:
                continue
            name = entry.names[g]
            if g < q and e == 1:
                bare.append(name)
            elif g < q or name in theta_atoms:
                unit = [0] * len(exps)
                unit[g] = e
                factors.append(_monomial(entry, unit, 1))
            else:
                const[g] = e
        constant = _monomial(entry, const, coeff)
        if over is not None:
            if over.free_parameters():
                factors.append(over)
            else:
                constant = constant * over
        out.append(_Term(constant, tuple(bare), tuple(factors), tuple(taken)))
    return out


def _entries(model: LPVModel) -> list[tuple[str, int, Exact]]:
    assert model.exact is not None
    return [(n, k, e) for n in model.matrices for k, e in enumerate(model.exact[n])]


def exact_factors(model: LPVModel) -> list[tuple[Exact, tuple[str, int]]]:
    """The offending factors, first-seen, each with the first (matrix, index) using it."""
    found: list[tuple[Exact, tuple[str, int]]] = []
    for name, k, entry in _entries(model):
        for term in _terms(entry):
            for f in term.factors:
                if not any(f == g for g, _ in found):
                    found.append((f, (name, k)))
    return found


def exact_affine_image(factor: Exact, base: Exact) -> tuple[Fraction, Fraction] | None:
    """Rationals (c, d), c ≠ 0, with factor = c·base + d identically (atoms free), or None."""
    from lpvtool.numerics.exact_diff import generator_derivative

    f, b = factor._common(base)
    for g in range(len(b.names)):
        slope = generator_derivative(b, g)
        if slope.num.is_zero():
            continue
        c = (generator_derivative(f, g) / slope).rational()
        if c is None or c == 0:
            return None
        d = (f - exact_number(c, f.parameters) * b).rational()
        return None if d is None else (c, d)
    return None


def _atom_exact(atom: Atom, parameters: tuple[str, ...]) -> Exact:
    from lpvtool.numerics.exact import atom_value

    return atom_value(atom, parameters)


# -- moving values onto the ξ ring -------------------------------------------


def _onto(value: Exact, parameters: tuple[str, ...], rename: Mapping[str, str]) -> Exact:
    """``value`` over the ring of ``parameters`` (its own parameters renamed by ``rename``).

    Only the atoms the value uses are carried over (an unused one may be of a θ that is
    not a coordinate).
    """
    used = value.used()
    atoms = tuple(_atom_onto(a, parameters, rename) for a in value.atoms if a.name in used)
    names = parameters + tuple(a.name for a in atoms)
    ctx = flint.fmpq_mpoly_ctx.get(names, "lex")
    q = len(value.parameters)
    where = []
    for g, gen in enumerate(value.names):
        if gen not in used:
            where.append(0)  # its exponents are all 0
            continue
        target = rename.get(gen, gen) if g < q else gen
        if target not in names:
            raise NotCovered(f"{gen} is not a coordinate")
        where.append(names.index(target))

    def move(poly: Any) -> Any:
        terms: dict[tuple[int, ...], Any] = {}
        for monom, coeff in zip(poly.monoms(), poly.coeffs(), strict=True):
            exps = [0] * len(names)
            for g, e in enumerate(monom):
                if e:
                    exps[where[g]] += int(e)
            terms[tuple(exps)] = coeff
        return ctx.from_dict(terms) if terms else ctx.from_dict({})

    return Exact._reduced(move(value.num), move(value.den), parameters, atoms)


def _atom_onto(atom: Atom, parameters: tuple[str, ...], rename: Mapping[str, str]) -> Atom:
    arg = None if atom.argument is None else _onto(atom.argument, parameters, rename)
    power = None if atom.power is None else _onto(atom.power, parameters, rename)
    return Atom(atom.name, atom.function, arg, power)


# -- bounds --------------------------------------------------------------------


def exact_interval_bounds(value: Exact, polytope: Polytope) -> tuple[float, float]:
    """Rigorous float64 bounds of value(θ) over the box (one ulp outward), as the sympy path."""
    from lpvtool.numerics.boxes import exact_float_bounds

    box = {
        n: (float(lo), float(hi))
        for n, lo, hi in zip(polytope.names, polytope.lower, polytope.upper, strict=True)
    }
    used = sorted(value.free_parameters(), key=polytope.names.index)
    ranges = ", ".join(f"{n} ∈ [{box[n][0]:.12g}, {box[n][1]:.12g}]" for n in used)
    text = factor_text(value)
    try:
        lo, hi = exact_float_bounds(value, box)
    except (ModelError, ZeroDivisionError, ArithmeticError, ValueError) as exc:
        raise ModelError(f"{text} is not defined everywhere on the box ({ranges}): {exc}") from None
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ModelError(
            f"{text} is unbounded on the box ({ranges}): interval arithmetic gives "
            f"[{lo:g}, {hi:g}], so no fictitious parameter can cover it; shrink the range of "
            f"{', '.join(used)} away from the singularity"
        )
    return float(np.nextafter(lo, -np.inf)), float(np.nextafter(hi, np.inf))


# -- the covering --------------------------------------------------------------


def _fresh_name(base: str, taken: set[str]) -> str:
    k = 1
    while f"{base}_{k}" in taken:
        k += 1
    return f"{base}_{k}"


def exact_auto_cover(model: LPVModel) -> ExactCovering:
    """:func:`lpvtool.plant.cover.auto_cover` on the exact entries."""
    found = exact_factors(model)
    factors = [f for f, _ in found]
    reps: list[Exact] = []
    images: list[tuple[Exact, int, Fraction, Fraction]] = []
    for f in factors:
        for k, rep in enumerate(reps):
            hit = exact_affine_image(f, rep)
            if hit is not None:
                images.append((f, k, *hit))
                break
        else:
            reps.append(f)
    if images:  # two members of one class in one product would give ρ_k²: keep them apart
        klass = [(rep, k) for k, rep in enumerate(reps)] + [(f, k) for f, k, _, _ in images]
        split: set[int] = set()
        for _, _, entry in _entries(model):
            for term in _terms(entry):
                seen = [k for f in term.factors for g, k in klass if f == g]
                split |= {k for k in seen if seen.count(k) > 1}
        kept_images = []
        for f, k, c, d in images:
            if k in split:
                reps.append(f)
            else:
                kept_images.append((f, k, c, d))
        images = kept_images
    taken = {*model.parameter_names, *model.states, *model.inputs}
    names: list[str] = []
    for _ in reps:
        names.append(_fresh_name("rho", taken))
        taken.add(names[-1])
    definitions = dict(zip(names, reps, strict=True))
    where = {id(f): w for f, w in found}
    located = {n: where.get(id(f)) for n, f in definitions.items()}
    return _rewrite(
        model,
        definitions,
        declared=False,
        images=[(f, names[k], c, d) for f, k, c, d in images],
        located=located,
    )


def exact_schedule_model(model: LPVModel, definitions: Mapping[str, Exact]) -> ExactCovering:
    """:func:`lpvtool.plant.cover.schedule_model` (declared) on the exact entries."""
    return _rewrite(model, dict(definitions), declared=True, images=[], located={})


def _rewrite(
    model: LPVModel,
    definitions: dict[str, Exact],
    *,
    declared: bool,
    images: list[tuple[Exact, str, Fraction, Fraction]],
    located: Mapping[str, tuple[str, int] | None],
) -> ExactCovering:
    fict = []
    for name, value in definitions.items():
        try:
            lo, hi = exact_interval_bounds(value, model.polytope)
        except ModelError as exc:
            raise ModelError(f"{_where(model, name, declared, located.get(name))}{exc}") from None
        if not lo < hi:
            raise ModelError(
                f"scheduling variable {name} = {factor_text(value)} is constant on the box"
            )
        fict.append((name, value, lo, hi))
    rewritten = {
        n: [_rewrite_entry(e, definitions, images, declared) for e in model.exact[n]]  # type: ignore[index]
        for n in model.matrices
    }
    used: set[str] = set()
    for entries in rewritten.values():
        for _, bare, rhos in (t for e in entries for t in e):
            used |= set(bare) | {r for r, _ in rhos if r}
            for r, how in rhos:
                if not r:  # a factor kept in θ: its parameters stay coordinates
                    used |= set(how.used()) & set(model.parameter_names)
    kept = tuple(p for p in model.parameter_names if p in used)
    dropped = tuple(p for p in model.parameter_names if p not in used)
    coords = kept + tuple(definitions)
    exact = {n: tuple(_assemble(t, coords) for t in entries) for n, entries in rewritten.items()}
    p = model.polytope
    idx = {n: i for i, n in enumerate(p.names)}
    lower = np.array([p.lower[idx[s]] for s in kept] + [f[2] for f in fict], dtype=float)
    upper = np.array([p.upper[idx[s]] for s in kept] + [f[3] for f in fict], dtype=float)
    new = _model(model, Polytope(coords, lower, upper), exact)
    merged = tuple((factor_text(f), factor_text(_image(r, c, d, coords))) for f, r, c, d in images)
    return ExactCovering(new, tuple(fict), declared, kept, dropped, coords, p.n_vertices, merged)


#: One rewritten term: (constant, bare parameters, ((ρ name, power or (c, d)), …)).
_Rewritten = tuple[Exact, tuple[str, ...], tuple[tuple[str, Any], ...]]


def _rewrite_entry(
    entry: Exact,
    definitions: Mapping[str, Exact],
    images: list[tuple[Exact, str, Fraction, Fraction]],
    declared: bool,
) -> list[_Rewritten]:
    monomials: list[_Monomial] = []
    if declared:
        single = {n: v for n, v in definitions.items() if len(v.num) == 1 and len(v.den) == 1}
        for value in single.values():  # first onto one ring holding every atom
            entry, _ = entry._common(value)
        for name, value in single.items():
            _, lifted = entry._common(value)
            top, bottom = lifted.num.monoms()[0], lifted.den.monoms()[0]
            a = tuple(int(x) - int(y) for x, y in zip(top, bottom, strict=True))
            c = lifted.num.leading_coefficient() / lifted.den.leading_coefficient()
            monomials.append((name, a, Fraction(int(c.p), int(c.q))))
    out = []
    for term in _terms(entry, monomials):
        rhos: list[tuple[str, Any]] = list(term.rhos)
        rhos += [_match(f, definitions, images, declared) for f in term.factors]
        out.append((term.constant, term.bare, tuple(rhos)))
    return out


def _match(
    f: Exact,
    definitions: Mapping[str, Exact],
    images: list[tuple[Exact, str, Fraction, Fraction]],
    declared: bool,
) -> tuple[str, Any]:
    for name, value in definitions.items():
        if f == value:
            return name, 1
        if declared:
            for m in range(2, 5):
                if f == value**m:
                    return name, m
    for g, name, c, d in images:
        if f == g:
            return name, (c, d)
    if declared:  # as the sympy path: an affine image c·ξ + d of a declared variable,
        for name, value in definitions.items():  # else the factor stays in θ
            hit = exact_affine_image(f, value)
            if hit is not None:
                return name, hit
        if _multi_affine(f):
            return "", f
    raise NotCovered(f"the factor {factor_text(f)} matches no scheduling variable")


def _multi_affine(f: Exact) -> bool:
    """Whether num and den have degree ≤ 1 in each parameter and no atom (1/R, E·R, 1/(E+R))."""
    q = len(f.parameters)
    if f.used() - set(f.parameters):
        return False
    return all(max(p.degrees()[:q], default=0) <= 1 for p in (f.num, f.den))


def _assemble(terms: list[_Rewritten], coords: tuple[str, ...]) -> Exact:
    total = exact_number(Fraction(0), coords)
    for constant, bare, rhos in terms:
        value = _onto(constant, coords, {})
        for p in bare:
            value = value * exact_symbol(p, coords)
        for name, how in rhos:
            if not name:  # a factor kept in θ (declared variables only)
                value = value * _onto(how, coords, {})
            elif isinstance(how, tuple):
                value = value * _image(name, how[0], how[1], coords)
            else:
                value = value * exact_symbol(name, coords) ** int(how)
        total = total + value
    return total


def _image(name: str, c: Fraction, d: Fraction, coords: tuple[str, ...]) -> Exact:
    return exact_number(c, coords) * exact_symbol(name, coords) + exact_number(d, coords)


def _where(model: LPVModel, name: str, declared: bool, at: tuple[str, int] | None) -> str:
    """``file:line:col: key.path: `` of a declared variable, or of the first entry using it."""
    from lpvtool.errors import SpecError

    origin = model.origin
    if origin is None:
        return ""
    if declared:
        path = f"scheduling.{name}"
        line, column = origin.locations.get(path, (None, None))
        located = SpecError("-", file=origin.file, path=path, line=line, column=column)
        return located.format()[: -len("-")]
    if at is None:
        return ""
    matrix, k = at
    row, col = divmod(k, model.shape(matrix)[1])
    text = origin.text(matrix, row, col)
    shown = f"{text!r}: " if text is not None else ""
    return f"{origin.where(matrix, row, col)}: {shown}"


def _model(model: LPVModel, polytope: Polytope, exact: dict[str, tuple[Exact, ...]]) -> LPVModel:
    from lpvtool.plant.model import LPVModel
    from lpvtool.spec.lazy import LazyMatrices, LazySymbols

    names = polytope.names
    shapes = {n: model.shape(n) for n in model.matrices}

    def sympy_matrices() -> dict[str, Any]:
        import sympy

        from lpvtool.spec.expr import parse_expression

        symbols = {n: sympy.Symbol(n, real=True) for n in names}
        out = {}
        for n, entries in exact.items():
            rows, cols = shapes[n]
            values = [parse_expression(factor_text(e), symbols) for e in entries]
            out[n] = sympy.ImmutableMatrix(rows, cols, values)
        return out

    matrices = LazyMatrices(shapes, sympy_matrices)
    matrices.expanded = True  # type: ignore[attr-defined]  # sympy's forms: expanded sums
    return LPVModel(
        name=model.name,
        polytope=polytope,
        symbols=LazySymbols(names),  # type: ignore[arg-type]
        matrices=matrices,
        states=model.states,
        inputs=model.inputs,
        outputs=model.outputs,
        disturbances=model.disturbances,
        origin=model.origin,
        domain=model.domain,
        exact=exact,
    )
