"""One LMI test as a frozen object: what the solve and settle chain passes along.

:class:`LmiProblem` is the test as stated — Σ_{p ∈ term} F(Q; data_p) ≺ 0 for every
term, F the family's equation (eq. 11, 22 or 23) — with the enclosures it is verified
on.  :class:`ScaledProblem` is the same test in the solver's coordinates (after
:mod:`lpvtool.lmi.conic.scaling`), the input of the direct Clarabel path and of the
PICOS formulation.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from lpvtool.lmi.families import Family, LoopData, get

__all__ = ["LmiProblem", "Pair", "ScaledProblem", "Terms", "as_problem"]

Pair = tuple[int, int]
Terms = tuple[tuple[Pair, ...], ...]


@dataclass(frozen=True, eq=False)
class LmiProblem:
    """One LMI test to solve and verify (compared by identity: it holds arrays).

    Attributes
    ----------
    family
        The registered family whose equation each term sums.
    terms
        The LMIs, each a tuple of the pairs whose data it sums.
    data
        The data the solver sees (float).
    enclosure
        Interval enclosures of the same data, which verification uses; None: ``data``
        counts as exact.
    Pi
        Π of eq. (22), for a family that uses it.
    gamma, minimise_gamma
        For a family with γ: the γ to test, or minimise γ.
    """

    family: Family
    terms: Terms
    data: Mapping[Pair, LoopData]
    enclosure: Mapping[Pair, LoopData] | None = None
    Pi: np.ndarray | None = None
    gamma: float | None = None
    minimise_gamma: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "terms", tuple(tuple(t) for t in self.terms))

    @property
    def check(self) -> Mapping[Pair, LoopData]:
        """The data certificates are verified on: the enclosures, else the data."""
        return self.enclosure if self.enclosure is not None else self.data

    @property
    def fixed_gamma(self) -> float | None:
        """The γ held fixed (a family with γ, not minimised), else None."""
        if self.family.has_gamma and not self.minimise_gamma and self.gamma is not None:
            return float(self.gamma)
        return None

    def of_family(self, family: Family) -> LmiProblem:
        """The same terms and data under ``family``, without Π or γ (e.g. eq. 11)."""
        return LmiProblem(family, self.terms, self.data, self.enclosure)

    def replace(self, **changes: object) -> LmiProblem:
        """A copy with some fields changed (:func:`dataclasses.replace`)."""
        return replace(self, **changes)  # type: ignore[arg-type]


@dataclass(frozen=True, eq=False)
class ScaledProblem:
    """An :class:`LmiProblem` in the solver's coordinates, as the solver paths take it.

    ``Pi`` is Π̃ (scaled, normalised), ``gamma`` the fixed γ or None, and ``schur`` says
    that γ_min is solved in the family's Schur-complement form.  ``delta_sample_time``:
    the direct path solves the δ-operator congruence of the family's matrix at this Ts
    (:func:`lpvtool.lmi.families.delta_congruence`); None: the matrix as it is.
    """

    family: Family
    terms: Terms
    sdata: Mapping[Pair, LoopData]
    Pi: np.ndarray | None
    gamma: float | None
    minimise_gamma: bool
    schur: bool = False
    delta_sample_time: float | None = None

    @property
    def n(self) -> int:
        """The state dimension."""
        return int(next(iter(self.sdata.values())).A.shape[0])

    @property
    def trace_bound(self) -> float | None:
        """The normalisation tr Q̃ ≤ bound of the margin problem, or None."""
        return self.family.trace_bound(self.n)


def as_problem(
    problem: LmiProblem | Family | str,
    terms: Sequence[Sequence[Pair]] | None,
    data: Mapping[Pair, LoopData] | None,
    *,
    enclosure: Mapping[Pair, LoopData] | None = None,
    Pi: np.ndarray | None = None,
    gamma: float | None = None,
    minimise_gamma: bool = False,
) -> LmiProblem:
    """``problem`` itself, or the problem of a family (or its registered name) and its data."""
    if isinstance(problem, LmiProblem):
        if terms is not None or data is not None:
            raise TypeError("give an LmiProblem, or a family with its terms and data, not both")
        return problem
    if terms is None or data is None:
        raise TypeError(f"the {problem!r} test needs its terms and data")
    return LmiProblem(
        get(problem), tuple(tuple(t) for t in terms), data, enclosure, Pi, gamma, minimise_gamma
    )
