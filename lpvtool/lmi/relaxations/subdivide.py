"""Exact subdivision of tensor Bernstein forms: each cell of the box its own coefficients.

A polynomial of degree d on [0, 1] in the Bernstein basis, restricted to [0, t] and to
[t, 1] and written again in the Bernstein basis of each half (in the half's own
normalised coordinate), has the coefficients of de Casteljau's algorithm
(Prautzsch, Boehm and Paluszny 2002, §2.5; Farin, *Curves and Surfaces for CAGD*, ch. 4):

    left_i  = Σ_{j ≤ i} C(i, j) t^j (1 − t)^{i−j} F_j,                          (S1)
    right_i = Σ_{j ≥ i} C(d − i, j − i) t^{j−i} (1 − t)^{d−j} F_j.               (S2)

Along one axis of a tensor form the same maps act on that axis only.  For a rational
t (1/2 for bisection) every weight is a rational number, so the cell coefficients are
exact in exact arithmetic and enclosed in interval arithmetic (each weight is an
enclosed p/q, as for (B2)–(B4) of :mod:`lpvtool.lmi.relaxations.bernstein`).  A
cell's LMIs are then (B1) on the cell: its basis is ≥ 0 and sums to 1 on the cell, so
its coefficients ≺ 0 prove F ≺ 0 there, and cells that cover the box prove it on the
box, with one common Q for all of them (arbitrarily fast parameters).  In the rational
case the numerators d·X and the denominator d subdivide by the same maps; the
denominator's cell coefficients are convex combinations of its box coefficients, so
they keep its sign, and the sign is checked again on each cell.

A :class:`Cell` is a sub-box in the normalised coordinates λ ∈ [0, 1]^q, given by exact
rational bounds, with its own degree elevation per axis.

:func:`lpvtool.lmi.relaxations.cells.cells_loop` is the same union for a model that
carries its own cells (``LPVModel.cells``, the zoh discretisation's).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from fractions import Fraction
from math import comb

from lpvtool.lmi.relaxations.bernstein import (
    BernsteinForm,
    BernsteinLoop,
    ClosedLoopForms,
    _apply_along_axis,
    loop_from_forms,
)

__all__ = ["Cell", "bisect", "cell_loop", "restrict", "split", "whole_box"]


def _left_matrix(d: int, t: Fraction) -> list[list[Fraction]]:
    """(S1): the coefficients on [0, t] from those on [0, 1]."""
    return [
        [
            Fraction(comb(i, j)) * t**j * (1 - t) ** (i - j) if j <= i else Fraction(0)
            for j in range(d + 1)
        ]
        for i in range(d + 1)
    ]


def _right_matrix(d: int, t: Fraction) -> list[list[Fraction]]:
    """(S2): the coefficients on [t, 1] from those on [0, 1]."""
    return [
        [
            Fraction(comb(d - i, j - i)) * t ** (j - i) * (1 - t) ** (d - j)
            if j >= i
            else Fraction(0)
            for j in range(d + 1)
        ]
        for i in range(d + 1)
    ]


def split(form: BernsteinForm, axis: int, t: Fraction) -> tuple[BernsteinForm, BernsteinForm]:
    """The forms of the same polynomial on λ_axis ∈ [0, t] and on [t, 1], by (S1), (S2)."""
    t = Fraction(t)
    if not 0 < t < 1:
        raise ValueError(f"split point {t} is not inside (0, 1)")
    d = form.degree[axis]
    left = _apply_along_axis(form.coefficients, axis, _left_matrix(d, t), form.arithmetic)
    right = _apply_along_axis(form.coefficients, axis, _right_matrix(d, t), form.arithmetic)
    return BernsteinForm(left, form.arithmetic), BernsteinForm(right, form.arithmetic)


def bisect(form: BernsteinForm, axis: int) -> tuple[BernsteinForm, BernsteinForm]:
    """The two halves at λ_axis = 1/2 (weights C(·,·)/2^d: exact, and exact in binary)."""
    return split(form, axis, Fraction(1, 2))


def restrict(form: BernsteinForm, bounds: Sequence[tuple[Fraction, Fraction]]) -> BernsteinForm:
    """The form of the same polynomial on the sub-box Π_k [a_k, b_k] ⊆ [0, 1]^q.

    Per axis: split at b (keep [0, b]), then split that at a/b (keep [a, b]); both are
    (S1)/(S2) with rational t, so the result is exact (enclosed, for intervals).
    """
    out = form
    for axis, (a, b) in enumerate(bounds):
        a, b = Fraction(a), Fraction(b)
        if not 0 <= a < b <= 1:
            raise ValueError(f"cell bounds [{a}, {b}] are not inside [0, 1]")
        if b < 1:  # split's left part alone (the right one would be thrown away)
            left = _left_matrix(out.degree[axis], b)
            out = BernsteinForm(
                _apply_along_axis(out.coefficients, axis, left, out.arithmetic), out.arithmetic
            )
        if a > 0:  # and its right part
            right = _right_matrix(out.degree[axis], a / b)
            out = BernsteinForm(
                _apply_along_axis(out.coefficients, axis, right, out.arithmetic), out.arithmetic
            )
    return out


@dataclass(frozen=True)
class Cell:
    """A sub-box of [0, 1]^q (normalised coordinates) with its degree elevation per axis."""

    bounds: tuple[tuple[Fraction, Fraction], ...]
    elevation: tuple[int, ...]

    def bisected(self, axis: int) -> tuple[Cell, Cell]:
        """The two halves along ``axis`` (each keeps this cell's elevation)."""
        a, b = self.bounds[axis]
        m = (a + b) / 2
        lo = list(self.bounds)
        hi = list(self.bounds)
        lo[axis], hi[axis] = (a, m), (m, b)
        return replace(self, bounds=tuple(lo)), replace(self, bounds=tuple(hi))

    def elevated(self, axis: int, by: int) -> Cell:
        """The same cell with the degree along ``axis`` raised by ``by``."""
        ks = list(self.elevation)
        ks[axis] += by
        return replace(self, elevation=tuple(ks))

    def n_lmis(self, base_degree: Sequence[int]) -> int:
        """Number of coefficient LMIs of this cell, Π_k (d_k + k_k + 1)."""
        out = 1
        for d, k in zip(base_degree, self.elevation, strict=True):
            out *= d + k + 1
        return out

    def as_dict(self, lower: Sequence[float], upper: Sequence[float]) -> dict[str, object]:
        """JSON-ready: the cell's bounds in θ, and its elevation."""
        box = [
            [float(lo + (hi - lo) * a), float(lo + (hi - lo) * b)]
            for (a, b), lo, hi in zip(self.bounds, lower, upper, strict=True)
        ]
        return {"box": box, "elevation": list(self.elevation)}


def whole_box(q: int, elevation: Sequence[int] | None = None) -> Cell:
    """The box [0, 1]^q as one cell (elevation 0 unless given)."""
    ks = tuple(elevation) if elevation is not None else (0,) * q
    return Cell(tuple((Fraction(0), Fraction(1)) for _ in range(q)), ks)


def cell_loop(forms: ClosedLoopForms, cell: Cell) -> BernsteinLoop:
    """The coefficient LMIs' data of one cell: the forms restricted, then elevated (B3).

    The denominator (rational plants) is restricted by the same exact maps, and its
    cell coefficients are checked for one strict sign by :func:`loop_from_forms`.
    """
    parts = {
        k: (restrict(v, cell.bounds) if v is not None else None) for k, v in forms.parts.items()
    }
    den = restrict(forms.denominator, cell.bounds) if forms.denominator is not None else None
    return loop_from_forms(replace(forms, parts=parts, denominator=den), cell.elevation)
