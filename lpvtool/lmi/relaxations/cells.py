"""The cells of a model with its own cover (``LPVModel.cells``): one Q for all of them.

A model may carry a cover of its box by cells, each with its own polynomial model, its
own remainder and its own box (the zoh discretisation's, :mod:`lpvtool.plant.discretize`:
the box's polynomial is 0.07 off for the buck at Ts = 1e-5 s, each cell's 4e-8).  The
conditions of a test are then the Bernstein coefficient LMIs (B1) of every cell, on the
cell's own polynomial widened by the cell's own remainder, for the box's controller K(θ)
(multi-affine, eq. 9) restricted exactly to the cell by de Casteljau ((S1)/(S2) of
:mod:`lpvtool.lmi.relaxations.subdivide`), with **one common Q** (and γ).

Soundness: at every time t, θ(t) lies in some cell C; there the true closed loop is
Σ_c B_c(λ) (X_c + Δ) with |Δ| ≤ the widening of C's remainder, the basis ≥ 0 and summing to
1 on C, so F(Q; closed loop at θ(t)) ≺ 0; one Q for every cell gives V(x) = xᵀQ⁻¹x along
every trajectory, however fast θ moves (the same argument as the subdivided Bernstein
conditions, :mod:`lpvtool.analysis.refine`).  The cells must cover the box
(:func:`~lpvtool.lmi.relaxations.conditions.cells_cover`, checked).
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

import numpy as np

from lpvtool.errors import ModelError
from lpvtool.lmi.data import EnclosedPairs
from lpvtool.lmi.relaxations.bernstein import (
    BernsteinLoop,
    LoopPairs,
    bernstein_data,
    closed_loop_forms,
    from_vertex_values,
    loop_from_forms,
)
from lpvtool.lmi.relaxations.conditions import ConditionChoice, cells_cover, polynomial_degree
from lpvtool.lmi.relaxations.subdivide import restrict
from lpvtool.plant.model import LPVModel

__all__ = ["cells_loop", "coefficient_data", "normalised_cell"]


def coefficient_data(
    model: LPVModel, K: np.ndarray | None, choices: Sequence[ConditionChoice]
) -> dict[tuple[str, ...], tuple[LoopPairs, LoopPairs]]:
    """:func:`~lpvtool.lmi.relaxations.bernstein.bernstein_data`, cell by cell with cells.

    Keyed by the choice's plant matrices; inside, (k, k) for the k-th coefficient LMI,
    every cell's after the previous cell's.
    """
    if not model.cells:
        return bernstein_data(model, K, choices)
    out: dict[tuple[str, ...], tuple[LoopPairs, LoopPairs]] = {}
    for c in choices:
        if c.kind == "bernstein" and c.coordinates.matrices not in out:
            loop = cells_loop(model, K, c.coordinates.matrices, c.elevation)
            enclosed = EnclosedPairs(loop.as_mapping())
            out[c.coordinates.matrices] = (loop.to_float().as_mapping(), enclosed)
    return out


def normalised_cell(box: LPVModel, cell: LPVModel) -> tuple[tuple[Fraction, Fraction], ...]:
    """The cell's box in the normalised coordinates of ``box``, exactly (float bounds)."""
    out = []
    for lo, hi, a, b in zip(
        box.polytope.lower,
        box.polytope.upper,
        cell.polytope.lower,
        cell.polytope.upper,
        strict=True,
    ):
        width = Fraction(float(hi)) - Fraction(float(lo))
        out.append(
            (
                (Fraction(float(a)) - Fraction(float(lo))) / width,
                (Fraction(float(b)) - Fraction(float(lo))) / width,
            )
        )
    return tuple(out)


def cells_loop(
    model: LPVModel,
    K: np.ndarray | None,
    matrices: tuple[str, ...],
    elevation: tuple[int, ...],
) -> BernsteinLoop:
    """The coefficient LMIs' data of every cell of ``model.cells``, one after the other.

    Each cell: its own polynomial's exact Bernstein coefficients on its own box, widened
    by its own remainder (:func:`~lpvtool.lmi.data.remainder_widening`, with |K(θ)| bounded
    by the box's vertex gains, which bound K on every cell too), for K(θ) of the box
    restricted exactly to the cell; all at the joint degree of the cells, elevated by
    ``elevation``.  Interval arithmetic throughout.

    Raises
    ------
    ModelError
        If the cells do not cover the box, or a cell is not polynomial.
    """
    degree = polynomial_degree(model, matrices)
    if degree is None or not cells_cover(model):
        raise ModelError("the model's cells are not polynomial models that cover its box")
    top = [d + (1 if K is not None else 0) for d in degree]
    K_box = from_vertex_values(K, arithmetic="interval") if K is not None else None
    data: list = []
    indices: list[tuple[int, ...]] = []
    out_degree: tuple[int, ...] = ()
    for cell in model.cells:
        gain = restrict(K_box, normalised_cell(model, cell)) if K_box is not None else None
        forms = closed_loop_forms(cell, K, matrices=matrices, arithmetic="interval", gain=gain)
        ks = [t - d + k for t, d, k in zip(top, forms.degree, elevation, strict=True)]
        loop = loop_from_forms(forms, ks)
        out_degree = loop.degree
        data.extend(loop.data)
        indices.extend(loop.indices)
    return BernsteinLoop(out_degree, tuple(elevation), tuple(indices), tuple(data), "interval")
