"""Coverings by subdivision (issue 19, item 3): cells of θ, each with its own box of ξ.

Under ``--cover`` the LMIs run on the covering model over ξ = (kept θ, ρ_1, …), ρ_k =
s_k(θ) (:mod:`lpvtool.plant.cover`), on the box Ξ of the rigorous bounds of each ρ_k.
The box contains many points (θ, ρ) that no θ reaches: the proven γ pays for them.

**Cells of θ.**  Subdivide the original box Θ into cells C.  On each cell, the
fictitious parameters have their own rigorous interval bounds ρ_k ∈ [lo_k(C), hi_k(C)]
(interval arithmetic on the sub-box, as :func:`lpvtool.plant.cover.interval_bounds`
does for Θ, intersected with Ξ's), so ξ(C) lies in the sub-box

    Ξ(C) = Π_{kept} C_k × Π_k [lo_k(C), hi_k(C)] ⊆ Ξ.                           (C1)

The covering LMIs are imposed on every Ξ(C) by the Bernstein coefficients of the
closed loop restricted to Ξ(C) (de Casteljau, :mod:`lpvtool.lmi.relaxations.subdivide`;
exact, in outward-rounded interval arithmetic), one Q for all cells.  Every admissible
θ(t) has ξ(θ(t)) ∈ Ξ(C) for the cell C that holds θ(t); F(Q; ξ) ≺ 0 on each Ξ(C) then
gives the condition along the trajectory, however fast θ moves (the cells overlap in
ξ, which does no harm).  The controller is the one scheduled on ξ, unchanged: K(ξ) is
multi-affine on Ξ, hence on each Ξ(C), so its Bernstein coefficients there are exact.

As the cells shrink, Ξ(C) shrinks to the curve {ξ(θ)} that the plant follows, and the
proven γ tends to what one common Q can prove on that curve: the floor on the grid.

**Rounding.**  Each Ξ(C) is taken in Ξ's normalised coordinates λ ∈ [0, 1] with dyadic
bounds (multiples of 2^-:data:`DYADIC_BITS`), rounded outward from the exact rational
image of the float bounds, then clamped to [0, 1]: a larger sub-box, so still a cover.
The θ sub-box whose ρ-bounds are computed is rounded outward to float64 first.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from lpvtool.analysis.results import TruePlant
from lpvtool.lmi.relaxations.subdivide import Cell
from lpvtool.plant.cover import interval_bounds
from lpvtool.plant.model import LPVModel
from lpvtool.plant.polytope import Polytope

__all__ = ["DYADIC_BITS", "CoverMap", "cover_map"]

#: The sub-boxes Ξ(C) have bounds that are multiples of 2^-DYADIC_BITS (normalised).
DYADIC_BITS = 24


@dataclass(frozen=True, eq=False)
class CoverMap:
    """θ-cells (normalised to Θ, with ξ's elevation) → their ξ-cells (normalised to Ξ)."""

    truth: TruePlant
    model: LPVModel
    #: For each ξ coordinate: the index of the θ it keeps, or None for a fictitious one.
    kept_index: tuple[int | None, ...]
    _xi: dict[Cell, Cell] = field(default_factory=dict, repr=False)
    _images: dict[Cell, frozenset[tuple[int | None, ...]]] = field(default_factory=dict, repr=False)

    @property
    def q_theta(self) -> int:
        """Number of the plant's own parameters θ (the axes cells are bisected along)."""
        return len(self.truth.model.symbols)

    @property
    def lower(self) -> tuple[float, ...]:
        """Θ's lower corner (the θ-cells' coordinates)."""
        return tuple(float(x) for x in self.truth.model.polytope.lower)

    @property
    def upper(self) -> tuple[float, ...]:
        """Θ's upper corner."""
        return tuple(float(x) for x in self.truth.model.polytope.upper)

    def whole(self, elevation: Sequence[int]) -> Cell:
        """Θ as one θ-cell, with ξ's elevation."""
        one = (Fraction(0), Fraction(1))
        return Cell(tuple(one for _ in range(self.q_theta)), tuple(int(k) for k in elevation))

    def xi_cell(self, cell: Cell) -> Cell:
        """The ξ-cell Ξ(C) of (C1) for a θ-cell, in Ξ's normalised coordinates (memoised)."""
        if cell not in self._xi:
            self._xi[cell] = _xi_cell(self, cell.bounds, cell.elevation)
        return self._xi[cell]

    def corner_images(self, cell: Cell, tol: float = 1e-6) -> frozenset[tuple[int | None, ...]]:
        """Where the θ-cell's corners land on its ξ-cell, per ξ axis: 0, 1 or None.

        0: at the ξ-cell's lower bound, 1: at its upper one, None: neither (within
        ``tol`` of Ξ's normalised width).  In float64 (the controller's schedule ξ(θ)):
        it only chooses refinements (:func:`lpvtool.analysis.refine._refinable`), it
        proves nothing.
        """
        if cell not in self._images:
            xi = self.xi_cell(cell)
            lo, hi = np.array(self.lower), np.array(self.upper)
            a = np.array([[float(x) for x in b] for b in cell.bounds])
            corners = np.array(
                [
                    [lo[k] + (hi[k] - lo[k]) * a[k, bit] for k, bit in enumerate(bits)]
                    for bits in np.ndindex(*([2] * self.q_theta))
                ]
            )
            xlo, xhi = self.model.polytope.lower, self.model.polytope.upper
            lam = (np.asarray(self.truth.schedule(corners), dtype=float) - xlo) / (xhi - xlo)
            out = set()
            for point in lam:
                sig: list[int | None] = []
                for x, (b0, b1) in zip(point, xi.bounds, strict=True):
                    at0, at1 = abs(x - float(b0)) <= tol, abs(x - float(b1)) <= tol
                    sig.append(0 if at0 else 1 if at1 else None)
                out.add(tuple(sig))
            self._images[cell] = frozenset(out)
        return self._images[cell]


def cover_map(model: LPVModel, truth: TruePlant) -> CoverMap:
    """The map of (C1) for the covering ``model`` of ``truth``."""
    names = list(truth.model.parameter_names)
    fict = {f.name for f in truth.covering.fictitious}
    kept: list[int | None] = []
    for name in model.parameter_names:
        kept.append(None if name in fict else names.index(name))
    return CoverMap(truth, model, tuple(kept))


def _theta_box(m: CoverMap, bounds: Sequence[tuple[Fraction, Fraction]]) -> Polytope:
    """The θ sub-box of normalised ``bounds``, rounded outward to float64, inside Θ."""
    lo_t, hi_t = m.truth.model.polytope.lower, m.truth.model.polytope.upper
    lo, hi = [], []
    for (a, b), l0, h0 in zip(bounds, lo_t, hi_t, strict=True):
        x = float(Fraction(l0) + a * (Fraction(h0) - Fraction(l0)))
        y = float(Fraction(l0) + b * (Fraction(h0) - Fraction(l0)))
        lo.append(max(float(l0), float(np.nextafter(x, -np.inf))) if a > 0 else float(l0))
        hi.append(min(float(h0), float(np.nextafter(y, np.inf))) if b < 1 else float(h0))
    return Polytope(m.truth.model.parameter_names, np.array(lo), np.array(hi))


def _dyadic(x: Fraction, up: bool) -> Fraction:
    scale = 2**DYADIC_BITS
    v = x * scale
    n = math.ceil(v) if up else math.floor(v)
    return min(max(Fraction(n, scale), Fraction(0)), Fraction(1))


def _xi_cell(
    m: CoverMap, bounds: Sequence[tuple[Fraction, Fraction]], elevation: Sequence[int]
) -> Cell:
    box = _theta_box(m, bounds)
    fict = {f.name: f for f in m.truth.covering.fictitious}
    xi_lo, xi_hi = m.model.polytope.lower, m.model.polytope.upper
    out: list[tuple[Fraction, Fraction]] = []
    for j, name in enumerate(m.model.parameter_names):
        k = m.kept_index[j]
        if k is not None:  # a kept θ: Ξ's coordinate is Θ's, the cell's bounds exactly
            out.append(bounds[k])
            continue
        f = fict[name]
        lo, hi = interval_bounds(f.expression, box, m.truth.model.symbols)
        lo, hi = max(lo, float(xi_lo[j])), min(hi, float(xi_hi[j]))
        width = Fraction(float(xi_hi[j])) - Fraction(float(xi_lo[j]))
        a = _dyadic((Fraction(lo) - Fraction(float(xi_lo[j]))) / width, up=False)
        b = _dyadic((Fraction(hi) - Fraction(float(xi_lo[j]))) / width, up=True)
        if not a < b:  # a sub-box of one dyadic step at least
            a, b = (
                (a, a + Fraction(1, 2**DYADIC_BITS))
                if a < 1
                else (b - Fraction(1, 2**DYADIC_BITS), b)
            )
        out.append((a, b))
    return Cell(tuple(out), tuple(int(k) for k in elevation))
