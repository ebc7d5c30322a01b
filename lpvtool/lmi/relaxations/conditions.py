"""Which finite set of LMIs proves the closed-loop condition for all θ in the box.

Lemma 3.1 (eq. 11) and Theorem 3.2 (eqs. 22–23) test the vertex closed loops
A_cl,i = A_i − B_i K_i only.  That is a proof only when the closed loop
A(θ) − B(θ) K(θ), with K(θ) = Σ α_j K_j (eq. 9), is itself the α-convex
combination of the A_cl,i.  In general, with the G_ij = A_i − B_i K_j:

- **vertex** — the plant is multi-affine (exact coordinates α, eq. 7) and the
  matrices that multiply K (B; and D for the L2 test) are θ-free, or all K_i are
  equal: A_cl(θ) = Σ_i α_i G_ii, so F(G_ii) ≺ 0 for every i suffices.
- **pairwise** — the plant is multi-affine but B or D depends on θ:
  A_cl(θ) = Σ_i Σ_j α_i α_j G_ij.  Sufficient: F(G_ii) ≺ 0 and
  F(G_ij) + F(G_ji) ≺ 0 for i < j (Tanaka, Ikeda and Wang 1998): the builders
  are affine in the data and Σ_ij α_i α_j = 1, so
  F(A_cl(θ)) = Σ_i α_i² F(G_ii) + Σ_{i<j} α_i α_j (F(G_ij) + F(G_ji)),
  a nonnegative, nonzero combination of negative definite matrices.
- **all_pairs** — the plant is rational multi-affine with one common
  denominator d of one sign (Remark 2.1.1): its exact coordinates are
  β_i = α_i d_i / Σ_j α_j d_j ≠ α_i, so A_cl(θ) = Σ_i Σ_j β_i α_j G_ij and
  F(G_ij) ≺ 0 is needed for every ordered pair (i, j).
- **bernstein** — the default for the two classes above: the closed-loop LMI, multiplied
  by the positive (or negative) denominator, is a matrix polynomial of degree ≤ 2 in each
  θ_k; every coefficient of its tensor Bernstein expansion, elevated by k, must be ≺ 0
  (:mod:`lpvtool.lmi.relaxations.bernstein`).  The basis is ≥ 0 and sums to 1, so this is a proof;
  each coefficient is a convex combination of the G_ii and (G_ij + G_ji)/2 (of the G_ij in
  the rational case), so it is implied by the pairwise (all-pairs) conditions and never
  more conservative, with Π_k (3 + k) LMIs instead of 2^{q−1}(2^q + 1) (2^{2q}).
- **bernstein, polynomial plant** — the matrices are polynomials of degree d_k in θ_k
  (exact rational coefficients: the zoh discretisation's interpolants), so
  A − B K(θ) has degree ≤ d_k + 1 (K multi-affine) and the same Bernstein conditions
  (B1) prove the LMI on the box; no vertex-pair conditions are a proof here, and
  ``auto`` (or any request) gives Bernstein.  A model with **cells** (``model.cells``,
  each with its own polynomial and remainder) states the coefficient LMIs of every
  cell, each for the controller of the box restricted exactly to the cell, with one
  common Q (and γ): every θ(t) lies in some cell at every t, so the condition holds
  along every trajectory, however fast θ moves.
- **not_applicable** — neither holds; the reason is reported.

Which conditions a test uses is ``auto`` (vertex when it is exact, else bernstein) or a
request; a request that would not be a proof for the plant's class (vertex conditions
with B(θ), pairwise ones for a rational plant) is not honoured, and the choice says so.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Literal, cast

import numpy as np

from lpvtool.errors import UsageError
from lpvtool.plant.model import LPVModel, PlantCoordinates, common_coordinates
from lpvtool.spec.types import CONDITION_REQUESTS, ConditionRequest

__all__ = [
    "CONDITION_REQUESTS",
    "ConditionChoice",
    "ConditionRequest",
    "Hypothesis",
    "Term",
    "choose_conditions",
    "elevation_for",
    "cells_cover",
    "n_coefficients",
    "polynomial_degree",
    "terms_for",
]

ConditionKind = Literal["vertex", "pairwise", "all_pairs", "bernstein", "not_applicable"]

#: Most Bernstein coefficient LMIs per test; above it the choice is refused, not attempted.
MAX_BERNSTEIN_LMIS = 50_000
#: One LMI: the sum of F(Q; data_ij) over its (i, j) pairs must be ≺ 0.
Term = tuple[tuple[int, int], ...]


def n_coefficients(degree: Sequence[int]) -> int:
    """Number of Bernstein coefficients Π_k (d_k + 1), i.e. LMIs of the relaxation."""
    return int(np.prod([d + 1 for d in degree], dtype=np.int64)) if degree else 1


@dataclass(frozen=True)
class Hypothesis:
    """A hypothesis of a theorem, as checked by lpvtool."""

    statement: str
    holds: bool

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {"statement": self.statement, "holds": self.holds}


@dataclass(frozen=True)
class ConditionChoice:
    """The conditions chosen for one test, with the hypotheses behind the choice."""

    kind: ConditionKind
    coordinates: PlantCoordinates
    hypotheses: tuple[Hypothesis, ...]
    reason: str
    n_vertices: int
    #: Bernstein only: the degree per parameter (2 + elevation; 1 + elevation open loop).
    degree: tuple[int, ...] = ()
    #: Bernstein only: the degree elevation per parameter.
    elevation: tuple[int, ...] = ()
    #: Bernstein only: the number of cells whose coefficient LMIs share one Q (1: the box).
    cells: int = 1

    @property
    def terms(self) -> tuple[Term, ...]:
        """The LMIs to impose (for bernstein: one per coefficient and cell, keyed (k, k))."""
        if self.kind == "bernstein":
            n = n_coefficients(self.degree) * self.cells
            return tuple(((k, k),) for k in range(n))
        return terms_for(self.kind, self.n_vertices)

    @property
    def n_lmis(self) -> int:
        """Number of LMIs of these conditions."""
        return len(self.terms)

    def vertex_terms_only(self) -> ConditionChoice:
        """These conditions if they are written over vertex-pair terms, else not applicable.

        For a user of vertex terms G_ij only (synthesis): the Bernstein coefficients of a
        polynomial plant are not vertex terms, and no vertex-pair conditions are a proof
        for it.
        """
        if self.kind != "bernstein" or self.coordinates.kind != "polynomial":
            return self
        return replace(
            self,
            kind="not_applicable",
            reason="the plant is polynomial in θ: no conditions over vertex terms G_ij are "
            "a proof for it (only its Bernstein coefficients are)",
            degree=(),
            elevation=(),
            cells=1,
        )


def terms_for(kind: ConditionKind, n_vertices: int) -> tuple[Term, ...]:
    """The (i, j) pairs of each LMI for a kind of conditions."""
    r = range(n_vertices)
    if kind == "vertex":
        return tuple(((i, i),) for i in r)
    if kind == "pairwise":
        return tuple(((i, i),) for i in r) + tuple(((i, j), (j, i)) for i in r for j in r if i < j)
    if kind == "all_pairs":
        return tuple(((i, j),) for i in r for j in r)
    return ()


def _gains_equal(K: np.ndarray) -> bool:
    """Exactly equal gains only: K(θ) is then constant (a tolerance could hide a varying K)."""
    return bool(np.all(K == K[0]))


def _exact_conditions(
    model: LPVModel,
    K: np.ndarray | None,
    *,
    matrices: Sequence[str],
    gain_matrices: Sequence[str],
) -> ConditionChoice:
    """The coarsest vertex-pair conditions that are a proof: vertex, pairwise or all pairs.

    Parameters
    ----------
    model
        The plant.
    K
        Vertex gains, shape (N, m, n); None for an open-loop test.
    matrices
        The plant matrices the test involves (e.g. A, B for QS).
    gain_matrices
        Those among them that multiply K (B for QS; B and D for the L2 gain).
    """
    N = model.polytope.n_vertices
    coords = common_coordinates(model, matrices)
    hyps = [Hypothesis(coords.hypothesis(), coords.kind != "none")]
    if coords.kind == "none":
        return ConditionChoice("not_applicable", coords, tuple(hyps), coords.reason or "", N)
    if K is None:
        return ConditionChoice(
            "vertex", coords, tuple(hyps), "open loop: the vertices span the plant exactly", N
        )
    equal = _gains_equal(K)
    free = [g for g in gain_matrices if not model.depends_on_theta(g)]
    hyps.append(
        Hypothesis(
            f"{', '.join(gain_matrices)} "
            + ("does" if len(gain_matrices) == 1 else "do")
            + " not depend on θ",
            len(free) == len(gain_matrices),
        )
    )
    hyps.append(Hypothesis("all vertex gains K_i are equal (K(θ) constant)", equal))
    if coords.kind == "alpha":
        if equal or len(free) == len(gain_matrices):
            why = (
                "K(θ) is constant, so A_cl(θ) = Σ α_i (A_i − B_i K)"
                if equal
                else "the plant is multi-affine and the matrices multiplying K are θ-free, "
                "so A_cl(θ) = Σ α_i A_cl,i and the vertex test (11) is a proof"
            )
            return ConditionChoice("vertex", coords, tuple(hyps), why, N)
        return ConditionChoice(
            "pairwise",
            coords,
            tuple(hyps),
            "the plant is multi-affine but "
            + ", ".join(g for g in gain_matrices if g not in free)
            + " depends on θ: A_cl(θ) = Σ_i Σ_j α_i α_j G_ij, G_ij = A_i − B_i K_j, "
            "so the pairwise conditions of Tanaka, Ikeda and Wang are used",
            N,
        )
    if equal:
        return ConditionChoice(
            "vertex",
            coords,
            tuple(hyps),
            "K(θ) is constant, so A_cl(θ) = Σ β_i (A_i − B_i K) in the plant's exact coordinates β",
            N,
        )
    return ConditionChoice(
        "all_pairs",
        coords,
        tuple(hyps),
        "the plant's exact coordinates β_i = α_i d_i / Σ α_j d_j differ from the controller's α: "
        "A_cl(θ) = Σ_i Σ_j β_i α_j G_ij needs G_ij for every pair (i, j)",
        N,
    )


def elevation_for(
    elevate: int | Mapping[str, int] | Sequence[int], names: Sequence[str]
) -> tuple[int, ...]:
    """The Bernstein elevation per parameter of ``names``.

    ``elevate`` is one integer for all, one per name, or a mapping name → k (absent: 0).

    Raises
    ------
    UsageError
        For a negative elevation, a wrong count, or a name that is not a parameter of the
        LMIs (with scheduling variables, those are the scheduling coordinates).
    """
    q = len(names)
    if isinstance(elevate, Mapping):
        unknown = [k for k in elevate if k not in names]
        if unknown:
            raise UsageError(
                f"elevate names {', '.join(unknown)}, which the LMIs do not use as a parameter "
                f"(their parameters: {', '.join(names)})"
            )
        ks = tuple(int(elevate.get(n, 0)) for n in names)
    elif isinstance(elevate, int):
        ks = (elevate,) * q
    else:
        ks = tuple(int(k) for k in elevate)
    if len(ks) != q or any(k < 0 for k in ks):
        raise UsageError(f"the elevation needs one integer ≥ 0 per parameter ({q}), got {elevate}")
    return ks


def _is_proof(request: str, exact: ConditionChoice) -> bool:
    """Whether the requested conditions prove the test for this plant.

    All pairs and Bernstein always do (A_cl = Σ β_i α_j G_ij, resp. a polynomial after
    multiplying by d); pairwise needs the plant's coordinates to be the controller's α;
    vertex needs A_cl(θ) = Σ (α or β)_i A_cl,i.
    """
    if request in ("all_pairs", "bernstein"):
        return True
    if request == "pairwise":
        return exact.kind in ("vertex", "pairwise") and exact.coordinates.kind == "alpha"
    return exact.kind == "vertex"


def choose_conditions(
    model: LPVModel,
    K: np.ndarray | None,
    *,
    matrices: Sequence[str],
    gain_matrices: Sequence[str],
    request: ConditionRequest = "auto",
    elevate: int | Mapping[str, int] | Sequence[int] = 0,
) -> ConditionChoice:
    """Choose the finite set of LMIs that proves a closed-loop test on the whole box.

    Parameters
    ----------
    model
        The plant.
    K
        Vertex gains, shape (N, m, n); None for an open-loop test.
    matrices
        The plant matrices the test involves (e.g. A, B for QS).
    gain_matrices
        Those among them that multiply K (B for QS; B and D for the L2 gain).
    request
        ``auto``: vertex conditions where they are exact (A_cl(θ) = Σ α_i A_cl,i), else
        the Bernstein relaxation.  Any other kind is used when it is a proof for this
        plant; otherwise the ``auto`` choice is made and the reason says why.
    elevate
        Degree elevation of the Bernstein relaxation (:func:`elevation_for`).
    """
    if common_coordinates(model, matrices).kind == "polynomial":
        return _polynomial_conditions(model, K, matrices, request, elevate)
    exact = _exact_conditions(model, K, matrices=matrices, gain_matrices=gain_matrices)
    if exact.kind == "not_applicable":
        return exact
    ks = elevation_for(elevate, model.parameter_names)
    note = ""
    kind: str = request
    if request != "auto" and not _is_proof(request, exact):
        note = (
            f"; {request} conditions were requested, but they are not a proof here "
            f"(the plant needs {exact.kind} conditions or finer), so "
        )
        kind = "auto"
    if kind == "auto":
        kind = "vertex" if exact.kind == "vertex" else "bernstein"
        note += f"{kind} conditions are used" if note else ""
    if kind == "bernstein":
        top = 2 if K is not None else 1
        degree = tuple(top + k for k in ks)
        n = n_coefficients(degree)
        if n > MAX_BERNSTEIN_LMIS:
            raise UsageError(
                f"the Bernstein relaxation of degree {degree} needs {n:,} LMIs per test, more "
                f"than the limit of {MAX_BERNSTEIN_LMIS:,}: lower the elevation "
                "(--elevate, analysis.elevate), elevate only the parameters that need it "
                "(analysis.elevate: {name: k}), or choose other conditions (--conditions)"
            )
        scaled = (
            "d(θ)·F(θ), with d the common denominator of one sign,"
            if exact.coordinates.kind == "beta"
            else "F(θ)"
        )
        names = model.parameter_names
        degrees = ", ".join(f"{d} in {p}" for d, p in zip(degree, names, strict=True))
        elevations = ", ".join(f"{k} in {p}" for k, p in zip(ks, names, strict=True))
        hyp = Hypothesis(
            f"{scaled} is a matrix polynomial of degree ≤ {top} in each parameter; in the "
            f"tensor Bernstein basis of degree {degrees} (elevation {elevations}), which is ≥ 0 "
            "and sums to 1 on the box, every coefficient ≺ 0 proves it ≺ 0 on the box",
            True,
        )
        why = (
            f"{exact.reason}; instead of the {len(exact.terms)} {exact.kind} LMIs, the "
            f"{n} Bernstein coefficients of {scaled} (degree {degrees}) are each made ≺ 0: "
            f"a proof, and implied by the {exact.kind} conditions (never more conservative)"
        )
        return ConditionChoice(
            "bernstein",
            exact.coordinates,
            (*exact.hypotheses, hyp),
            why + note,
            exact.n_vertices,
            degree,
            ks,
        )
    if kind == exact.kind:
        return replace(exact, reason=exact.reason + note) if note else exact
    return ConditionChoice(
        cast(ConditionKind, kind),
        exact.coordinates,
        exact.hypotheses,
        f"{exact.reason}; {kind} conditions, finer than needed, were requested",
        exact.n_vertices,
    )


def polynomial_degree(model: LPVModel, matrices: Sequence[str]) -> tuple[int, ...] | None:
    """The joint degree per parameter of ``matrices`` on the model and on all its cells.

    None when one of them is neither polynomial (exact rational coefficients) nor
    multi-affine: no Bernstein form with exact coefficients exists for it.
    """
    q = len(model.parameter_names)
    top = [0] * q
    for m in (model, *model.cells):
        coords = common_coordinates(m, matrices)
        dep = coords.dependence
        if coords.kind == "polynomial":
            degrees = dep.degrees
        elif coords.kind == "alpha" and m.exact is not None:
            degrees = tuple(1 if p in dep.parameters else 0 for p in m.parameter_names)
        else:
            return None
        top = [max(a, b) for a, b in zip(top, degrees, strict=True)]
    return tuple(top)


def cells_cover(model: LPVModel) -> bool:
    """Whether ``model.cells`` cover the box (True without cells).

    Each cell inside the box, no two interiors meeting, and the volumes summing to the
    box's, in exact rational arithmetic on the float bounds: closed boxes, so their union
    is the box.
    """
    if not model.cells:
        return True
    from fractions import Fraction

    lo = [Fraction(float(x)) for x in model.polytope.lower]
    hi = [Fraction(float(x)) for x in model.polytope.upper]
    boxes = []
    for c in model.cells:
        if c.parameter_names != model.parameter_names:
            return False
        a = [Fraction(float(x)) for x in c.polytope.lower]
        b = [Fraction(float(x)) for x in c.polytope.upper]
        if any(x < y or u > v or x >= u for x, u, y, v in zip(a, b, lo, hi, strict=True)):
            return False
        boxes.append((a, b))
    for i, (a, b) in enumerate(boxes):
        for a2, b2 in boxes[i + 1 :]:
            if all(max(x, y) < min(u, v) for x, u, y, v in zip(a, b, a2, b2, strict=True)):
                return False  # two interiors meet
    volume = Fraction(0)
    for a, b in boxes:
        v = Fraction(1)
        for x, u in zip(a, b, strict=True):
            v *= u - x
        volume += v
    whole = Fraction(1)
    for x, u in zip(lo, hi, strict=True):
        whole *= u - x
    return volume == whole


def _polynomial_conditions(
    model: LPVModel,
    K: np.ndarray | None,
    matrices: Sequence[str],
    request: ConditionRequest,
    elevate: int | Mapping[str, int] | Sequence[int],
) -> ConditionChoice:
    """The Bernstein conditions of a polynomial plant (on its cells, if it has cells)."""
    N = model.polytope.n_vertices
    coords = common_coordinates(model, matrices)
    hyps = [Hypothesis(coords.hypothesis(), True)]
    plant_degree = polynomial_degree(model, matrices)
    cover = cells_cover(model)
    n_cells = max(len(model.cells), 1)
    if model.cells:
        hyps.append(
            Hypothesis(
                f"the {n_cells} cells cover the box (inside it, disjoint interiors, volumes "
                "summing to the box's), each with its own polynomial model and remainder",
                cover,
            )
        )
    if plant_degree is None or not cover:
        why = (
            "a cell's matrices are not polynomial with rational coefficients"
            if plant_degree is None
            else "the cells do not cover the box"
        )
        return ConditionChoice("not_applicable", coords, tuple(hyps), why, N)
    ks = elevation_for(elevate, model.parameter_names)
    top = 1 if K is not None else 0
    degree = tuple(d + top + k for d, k in zip(plant_degree, ks, strict=True))
    n = n_coefficients(degree) * n_cells
    if n > MAX_BERNSTEIN_LMIS:
        raise UsageError(
            f"the Bernstein relaxation of degree {degree} on {n_cells} cell(s) needs {n:,} "
            f"LMIs per test, more than the limit of {MAX_BERNSTEIN_LMIS:,}: lower the "
            "elevation (--elevate, analysis.elevate) or the number of cells"
        )
    names = model.parameter_names
    degrees = ", ".join(f"{d} in {p}" for d, p in zip(degree, names, strict=True))
    hyps.append(
        Hypothesis(
            "F(θ) is a matrix polynomial of degree ≤ "
            + ", ".join(f"{d + top} in {p}" for d, p in zip(plant_degree, names, strict=True))
            + (" (the plant's, + 1 for K(θ) multi-affine)" if K is not None else "")
            + f"; in the tensor Bernstein basis of degree {degrees}"
            + (" of each cell" if model.cells else "")
            + ", which is ≥ 0 and sums to 1, every coefficient ≺ 0 proves it ≺ 0 "
            + (
                "on every cell with one common Q, hence on the box" if model.cells else "on the box"
            ),
            True,
        )
    )
    note = ""
    if request not in ("auto", "bernstein"):
        note = (
            f"; {request} conditions were requested, but they are not a proof for a "
            "polynomial plant, so Bernstein conditions are used"
        )
    where = f" on each of {n_cells} cells with one common Q" if model.cells else ""
    why = (
        f"the plant is polynomial in θ: the {n} Bernstein coefficients of F(θ) (degree "
        f"{degrees}){where} are each made ≺ 0" + note
    )
    return ConditionChoice("bernstein", coords, tuple(hyps), why, N, degree, ks, n_cells)
