"""Classification of exact (python-flint) entries: the classes of :mod:`lpvtool.plant.model`.

The same decisions as :func:`lpvtool.plant.model.classify_entries`, made on
:class:`lpvtool.numerics.exact.Exact` values instead of sympy expressions:

- no parameter at all: ``constant``;
- an atom that varies with θ (``sin θ``, ``sqrt θ``): ``other``, not rational;
- every denominator free of θ: ``affine`` (total degree ≤ 1) or ``multi_affine``
  (degree ≤ 1 in each parameter), else ``polynomial`` with its degree per parameter
  when no atom enters at all (rational coefficients: the zoh discretisation's
  interpolants), else ``other``;
- otherwise the least common multiple d of the denominators, scaled to leading
  coefficient 1 in the lexicographic order of the parameters, must be
  multi-affine and make every e·d a multi-affine polynomial:
  ``rational_multi_affine``, with the sign of d at every vertex decided exactly
  (the vertices are floats, hence rationals).

A θ-varying denominator that carries a θ-free atom (``1/(pi*θ)``, ``1/(θ + sqrt(2))``)
is classified ``other``: sympy may find it ``rational_multi_affine`` (it scales ``pi*θ``
to ``θ``), so this class is coarser than sympy's there, never finer
(docs/flint-model-layer.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from lpvtool.numerics.exact import Exact

__all__ = ["ExactDependence", "classify_exact"]


@dataclass(frozen=True)
class ExactDependence:
    """The class of a set of exact entries; ``denominator`` is d (None unless rational)."""

    kind: str
    parameters: tuple[str, ...]
    denominator: Exact | None = None
    denominator_at_vertices: tuple[Fraction, ...] = ()
    exact_sign: int = 1
    reason: str | None = None
    #: ``polynomial`` only: the degree in each parameter of ``parameters`` (jointly).
    degrees: tuple[int, ...] = ()


def _degrees(value: Exact) -> list[int]:
    """Degree of the numerator in each parameter (atoms excluded)."""
    q = len(value.parameters)
    out = [0] * q
    for monom in value.num.monoms():
        for i in range(q):
            out[i] = max(out[i], monom[i])
    return out


def _theta_free(value: Exact) -> bool:
    """Whether the denominator does not involve θ."""
    q = len(value.parameters)
    return all(not any(m[:q]) for m in value.den.monoms())


def _total(value: Exact) -> int:
    q = len(value.parameters)
    return max((sum(m[:q]) for m in value.num.monoms()), default=0)


def _lcm(values: Sequence[Exact]) -> Exact:
    """The monic least common multiple of the denominators, as an entry."""
    first = values[0]
    acc = Exact(first.den, first.den.context().from_dict({}) + 1, first.parameters, first.atoms)
    for v in values[1:]:
        d = Exact(v.den, v.den.context().from_dict({}) + 1, v.parameters, v.atoms)
        a, b = acc._common(d)
        g = a.num.gcd(b.num)
        acc = Exact._reduced((a.num / g) * b.num, a.den, a.parameters, a.atoms)
    lc = acc.num.leading_coefficient()
    return Exact(acc.num / lc, acc.den, acc.parameters, acc.atoms)


def classify_exact(
    entries: Sequence[Exact], parameters: Sequence[str], vertices: np.ndarray
) -> ExactDependence:
    """Classify a collection of exact entries jointly (one common denominator)."""
    free = set().union(*(e.free_parameters() for e in entries)) if entries else set()
    names = tuple(p for p in parameters if p in free)
    if not names:
        return ExactDependence("constant", names)
    if any(e.theta_atoms() for e in entries):
        return ExactDependence("other", names, reason="an entry is not a rational function of θ")
    if all(_theta_free(e) for e in entries):
        degrees = [_degrees(e) for e in entries]
        if all(max(d, default=0) <= 1 for d in degrees):
            total = max(_total(e) for e in entries)
            return ExactDependence("affine" if total <= 1 else "multi_affine", names)
        bad = next(e for e, d in zip(entries, degrees, strict=True) if max(d) > 1)
        if not any(e.used() - set(e.parameters) for e in entries):
            joint = tuple(int(max(d[i] for d in degrees)) for i in range(len(parameters)))
            return ExactDependence(
                "polynomial",
                names,
                reason=f"{bad} has degree > 1 in a parameter: a polynomial of degree "
                + ", ".join(f"{k} in {p}" for k, p in zip(joint, parameters, strict=True)),
                degrees=joint,
            )
        return ExactDependence("other", names, reason=f"{bad} has degree > 1 in a parameter")
    atom_den = _atom_in_denominator(entries)
    if atom_den is not None:  # coarser than sympy's class may be, never finer (module note)
        return ExactDependence(
            "other",
            names,
            reason=f"the denominator of {atom_den} has a non-rational factor",
        )
    d = _lcm(entries)
    if max(_degrees(d)) > 1:
        return ExactDependence(
            "other", names, reason=f"the common denominator {d} is not multi-affine"
        )
    for e in entries:
        n_e = e * d
        if not _theta_free(n_e) or max(_degrees(n_e), default=0) > 1:
            return ExactDependence(
                "other",
                names,
                reason=f"{e} · ({d}) = {n_e} is not multi-affine, so no single "
                "multi-affine denominator works (Remark 2.1.1)",
            )
    exact = tuple(d.value_at(vert) for vert in vertices)
    sign = 1 if all(x > 0 for x in exact) else -1 if all(x < 0 for x in exact) else 0
    return ExactDependence("rational_multi_affine", names, d, exact, exact_sign=sign)


def _atom_in_denominator(entries: Sequence[Exact]) -> Exact | None:
    """The first entry whose θ-varying denominator carries a θ-free atom (``1/(pi*θ)``)."""
    for e in entries:
        q = len(e.parameters)
        if any(any(m[q:]) for m in e.den.monoms()):
            return e
    return None
