"""The data of every term G_ij of the closed loop, as floats and as interval enclosures.

G_ij = A_i − B_i K_j with B_w,i, C_i − D_i K_j, D_w,i (Lemma 3.1, Theorem 3.2): what the
LMI families of :mod:`lpvtool.lmi.families` are built from.  The enclosures make the
verification rigorous; their midpoints are what the solver sees.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence

import numpy as np

from lpvtool.lmi.families import LoopData
from lpvtool.numerics.interval64 import Interval
from lpvtool.plant.model import LPVModel

__all__ = [
    "ALL_MATRICES",
    "ClosedLoopPairs",
    "EnclosedPairs",
    "as_interval",
    "closed_loop_data",
    "closed_loop_enclosures",
    "midpoints",
]

Pair = tuple[int, int]

ALL_MATRICES = ("A", "B", "C", "D", "Bw", "Dw")


def closed_loop_data(model: LPVModel, K: np.ndarray | None) -> dict[tuple[int, int], LoopData]:
    """Data of every term G_ij: A_i − B_i K_j, B_w,i, C_i − D_i K_j, D_w,i (K None: open loop)."""
    mats = {n: model.at_vertices(n) for n in ALL_MATRICES}
    N = model.polytope.n_vertices
    data = {}
    for i in range(N):
        for j in range(N):
            Kj = K[j] if K is not None else np.zeros((mats["B"].shape[2], mats["A"].shape[1]))
            data[(i, j)] = LoopData(
                mats["A"][i] - mats["B"][i] @ Kj,
                mats["Bw"][i],
                mats["C"][i] - mats["D"][i] @ Kj,
                mats["Dw"][i],
            )
    return data


def closed_loop_enclosures(model: LPVModel, K: np.ndarray | None) -> ClosedLoopPairs:
    """Interval enclosures of the same terms as :func:`closed_loop_data` (for verification).

    Formed lazily, only for the pairs (i, j) that the chosen conditions use.
    """
    return ClosedLoopPairs({n: model.enclose_at_vertices(n) for n in ALL_MATRICES}, K)


def midpoints(enclosure: Mapping[Pair, LoopData]) -> Mapping[Pair, LoopData]:
    """Float data at the midpoints of the enclosures (accurate where float64 cancels)."""
    if isinstance(enclosure, ClosedLoopPairs):
        return enclosure.midpoints()
    from lpvtool.numerics.intervals import mid_rad

    return {
        p: LoopData(*(mid_rad(x)[0] for x in (d.A, d.Bw, d.C, d.Dw))) for p, d in enclosure.items()
    }


class EnclosedPairs(Mapping[Pair, LoopData]):
    """Interval enclosures of LMI data (170-bit object arrays), keyed by pair.

    :meth:`intervals` converts a pair's data to float64
    :class:`~lpvtool.numerics.interval64.Interval` once and keeps it, so the many verifications
    of one run (every solve, fallback and γ bump) do not convert the same data again.
    One object per run: nothing is shared between runs.
    """

    def __init__(self, pairs: Mapping[Pair, LoopData] | None = None) -> None:
        self._pairs = dict(pairs) if pairs is not None else {}
        self._iv: dict[Pair, tuple[Interval, ...]] = {}

    def __getitem__(self, p: Pair) -> LoopData:
        return self._pairs[p]

    def __iter__(self) -> Iterator[Pair]:
        return iter(self._pairs)

    def __len__(self) -> int:
        return len(self._pairs)

    def intervals(self, p: Pair) -> tuple[Interval, ...]:
        """(A, B_w, C, D_w) of pair p as float64 intervals (cached)."""
        if p not in self._iv:
            d = self[p]
            self._iv[p] = tuple(as_interval(x) for x in (d.A, d.Bw, d.C, d.Dw))
        return self._iv[p]


def as_interval(x: object) -> Interval:
    """An Interval as is; a 170-bit object array converted; float data as exact points."""
    if isinstance(x, Interval):
        return x
    arr = np.asarray(x)
    if arr.dtype == object:
        return Interval.from_object_array(arr)
    return Interval.point(arr.astype(np.float64))


class ClosedLoopPairs(EnclosedPairs):
    """Enclosures of the closed-loop terms G_ij, formed only for the pairs asked for.

    ``pairs[(i, j)]`` is LoopData(A_i − B_i K_j, B_w,i, C_i − D_i K_j, D_w,i) as object
    arrays of 170-bit intervals (:mod:`lpvtool.numerics.intervals`), computed on first access
    from the vertex enclosures and cached; :meth:`intervals` gives the same as float64
    :class:`~lpvtool.numerics.interval64.Interval` (converted once), :meth:`midpoints` the float
    midpoints the solver sees.  Vertex conditions touch N pairs, never all N².
    """

    def __init__(self, vertex: Mapping[str, Sequence[np.ndarray]], K: np.ndarray | None) -> None:
        super().__init__()
        self._vertex = vertex
        self._K = K
        self._N = len(vertex["A"])
        self._cache: dict[Pair, LoopData] = {}

    def __getitem__(self, p: Pair) -> LoopData:
        if p not in self._cache:
            from lpvtool.numerics.intervals import IV_OPS

            i, j = p
            if not (0 <= i < self._N and 0 <= j < self._N):
                raise KeyError(p)
            v = self._vertex
            if self._K is None:
                self._cache[p] = LoopData(v["A"][i], v["Bw"][i], v["C"][i], v["Dw"][i])
            else:
                Kj = IV_OPS.const(self._K[j])
                self._cache[p] = LoopData(
                    v["A"][i] - np.dot(v["B"][i], Kj),
                    v["Bw"][i],
                    v["C"][i] - np.dot(v["D"][i], Kj),
                    v["Dw"][i],
                )
        return self._cache[p]

    def __iter__(self) -> Iterator[Pair]:
        return ((i, j) for i in range(self._N) for j in range(self._N))

    def __len__(self) -> int:
        return self._N * self._N

    @property
    def formed(self) -> frozenset[Pair]:
        """The pairs whose enclosures have been formed so far."""
        return frozenset(self._cache)

    def midpoints(self) -> Mapping[Pair, LoopData]:
        """The float midpoints of the same pairs, lazily."""
        return _Midpoints(self)


class _Midpoints(Mapping[Pair, LoopData]):
    def __init__(self, pairs: ClosedLoopPairs) -> None:
        self._pairs = pairs

    def __getitem__(self, p: Pair) -> LoopData:
        return LoopData(*(x.mid for x in self._pairs.intervals(p)))

    def __iter__(self) -> Iterator[Pair]:
        return iter(self._pairs)

    def __len__(self) -> int:
        return len(self._pairs)
