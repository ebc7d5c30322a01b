"""Refinement of γ_min on a model with its own cells (a zoh discretisation): sub-cells.

A model with cells (``LPVModel.cells``, :mod:`lpvtool.lmi.relaxations.cells`) is proven
on every cell's own polynomial, widened by that cell's own remainder, one Q for all.  The
refinement of :mod:`lpvtool.analysis.refine` bisects and elevates cells of the box; here
every refinement cell lies inside one model cell (the refinement starts from the model's
cells, in the box's normalised coordinates, and only bisects or elevates), and its
coefficient LMIs are **that model cell's** polynomial restricted exactly to it (de
Casteljau (S1)/(S2), rational maps of the model cell's own coordinates), elevated to the
joint degree, for the box's K(θ) restricted exactly as well, and widened by **that model
cell's** remainder.  Sound: the remainder bounds the true plant on the whole model cell,
hence on each of its sub-cells, and the sub-cells cover the box (bisection keeps a cover),
so the argument of the cells' conditions (one Q, θ(t) in some cell at every t) holds as it
is.  The split does not tighten the remainder; it removes the Bernstein hull's slack (on
the buck, the E-direction coefficient where B(E)K(E) vanishes: an open loop with half the
disturbance gain, which held γ_min at 456).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from lpvtool.errors import ModelError
from lpvtool.lmi.relaxations.bernstein import (
    BernsteinLoop,
    ClosedLoopForms,
    closed_loop_forms,
    from_vertex_values,
)
from lpvtool.lmi.relaxations.cells import normalised_cell
from lpvtool.lmi.relaxations.conditions import cells_cover, polynomial_degree
from lpvtool.lmi.relaxations.subdivide import Cell, cell_loop, restrict
from lpvtool.plant.model import LPVModel

__all__ = ["CellForms", "cell_forms"]

Bounds = tuple[tuple[Fraction, Fraction], ...]


@dataclass(frozen=True, eq=False)
class CellForms:
    """Each model cell's closed-loop forms, with its bounds in the box's coordinates.

    ``degree`` is the joint degree of the cells' coefficient LMIs (what an un-elevated
    refinement cell has), as ``ClosedLoopForms.degree`` is for one polynomial.
    """

    degree: tuple[int, ...]
    bounds: tuple[Bounds, ...]
    forms: tuple[ClosedLoopForms, ...]

    def start_cells(self, elevation: tuple[int, ...]) -> tuple[Cell, ...]:
        """The model's cells as refinement cells: today's conditions, in today's order."""
        return tuple(Cell(b, elevation) for b in self.bounds)

    def loop(self, cell: Cell) -> BernsteinLoop:
        """The coefficient LMIs' data of ``cell``, inside one model cell (else ModelError)."""
        for bounds, forms in zip(self.bounds, self.forms, strict=True):
            pairs = zip(cell.bounds, bounds, strict=True)
            if all(lo <= a and b <= hi for (a, b), (lo, hi) in pairs):
                local = tuple(
                    ((a - lo) / (hi - lo), (b - lo) / (hi - lo))
                    for (a, b), (lo, hi) in zip(cell.bounds, bounds, strict=True)
                )
                ks = tuple(
                    t - d + k
                    for t, d, k in zip(self.degree, forms.degree, cell.elevation, strict=True)
                )
                return cell_loop(forms, Cell(local, ks))
        raise ModelError("a refinement cell straddles two of the model's cells")


def cell_forms(model: LPVModel, K: np.ndarray | None, matrices: tuple[str, ...]) -> CellForms:
    """The forms of every cell of ``model`` (as :func:`~lpvtool.lmi.relaxations.cells.cells_loop`).

    Raises
    ------
    ModelError
        If the cells do not cover the box, or a cell is not polynomial.
    """
    degree = polynomial_degree(model, matrices)
    if degree is None or not cells_cover(model):
        raise ModelError("the model's cells are not polynomial models that cover its box")
    top = tuple(d + (1 if K is not None else 0) for d in degree)
    K_box = from_vertex_values(K, arithmetic="interval") if K is not None else None
    bounds, forms = [], []
    for cell in model.cells:
        b = normalised_cell(model, cell)
        gain = restrict(K_box, b) if K_box is not None else None
        forms.append(
            closed_loop_forms(cell, K, matrices=matrices, arithmetic="interval", gain=gain)
        )
        bounds.append(b)
    return CellForms(top, tuple(bounds), tuple(forms))
