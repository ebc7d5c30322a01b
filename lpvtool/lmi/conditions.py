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
- **not_applicable** — neither holds; the reason is reported.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..model import LPVModel, PlantCoordinates, common_coordinates

__all__ = [
    "ConditionChoice",
    "Hypothesis",
    "Term",
    "choose_conditions",
    "terms_for",
]

ConditionKind = Literal["vertex", "pairwise", "all_pairs", "not_applicable"]
#: One LMI: the sum of F(Q; data_ij) over its (i, j) pairs must be ≺ 0.
Term = tuple[tuple[int, int], ...]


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

    @property
    def terms(self) -> tuple[Term, ...]:
        """The LMIs to impose."""
        return terms_for(self.kind, self.n_vertices)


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


def choose_conditions(
    model: LPVModel,
    K: np.ndarray | None,
    *,
    matrices: Sequence[str],
    gain_matrices: Sequence[str],
) -> ConditionChoice:
    """Choose vertex, pairwise or all-pairs conditions for a closed-loop test.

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
