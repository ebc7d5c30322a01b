"""The data of every term G_ij of the closed loop, as floats and as interval enclosures.

G_ij = A_i − B_i K_j with B_w,i, C_i − D_i K_j, D_w,i (Lemma 3.1, Theorem 3.2): what the
LMI families of :mod:`lpvtool.lmi.families` are built from.  The enclosures make the
verification rigorous; their midpoints are what the solver sees.

A model with a rigorous remainder (:class:`~lpvtool.plant.remainder.ModelRemainder`) has
every enclosure widened by :func:`remainder_widening`, so that what is verified holds for
every plant within the remainder (docs/theory.md, "Discrete-time LMIs and the model
remainder"): the true closed loop at θ is the model's plus Δ_cl(θ) with
|Δ_cl(θ)| ≤ E entrywise, and since the weights of every condition (α_i, α_i α_j, the
Bernstein basis, times d/d_c in the rational case) are ≥ 0 and sum to 1, the model's
convex combination plus Δ_cl is the same combination of the terms each plus Δ_cl.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence

import numpy as np

from lpvtool.lmi.families import LoopData
from lpvtool.numerics.interval64 import Interval, up, upper_matmul
from lpvtool.plant.model import LPVModel

__all__ = [
    "ALL_MATRICES",
    "ClosedLoopPairs",
    "EnclosedPairs",
    "as_interval",
    "closed_loop_data",
    "closed_loop_enclosures",
    "midpoints",
    "remainder_margins",
    "remainder_widening",
    "widen",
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


def remainder_widening(model: LPVModel, K: np.ndarray | None) -> LoopData | None:
    """Entrywise bounds E on Δ_cl(θ), the closed-loop data's error, or None (exact model).

    With |ΔM(θ)| ≤ R_M (the model's remainder) and K(θ) = Σ α_j K_j, α ≥ 0, Σ α = 1,
    |K(θ)| ≤ K̄ = max_j |K_j| entrywise, so the true closed loop differs from the model's by
    ΔA − ΔB K(θ), ΔB_w, ΔC − ΔD K(θ), ΔD_w, bounded by (R_A + R_B K̄, R_Bw, R_C + R_D K̄,
    R_Dw), here rounded upwards.  The same bound holds for every pair G_ij (K_j in place
    of K(θ)).  ``K`` None: the open loop (K = 0).
    """
    rem = model.remainder
    if rem is None or rem.is_zero:
        return None
    n, m = len(model.states), len(model.inputs)
    nz, nw = len(model.outputs), len(model.disturbances)
    Kbar = np.zeros((m, n)) if K is None else np.max(np.abs(np.asarray(K, dtype=float)), axis=0)

    def closed(plant: np.ndarray, gain: np.ndarray) -> np.ndarray:
        return np.asarray(up(plant + upper_matmul(gain, Kbar)), dtype=float)

    return LoopData(
        closed(rem.bound("A", (n, n)), rem.bound("B", (n, m))),
        rem.bound("Bw", (n, nw)),
        closed(rem.bound("C", (nz, n)), rem.bound("D", (nz, m))),
        rem.bound("Dw", (nz, nw)),
    )


def remainder_margins(model: LPVModel, K: np.ndarray | None) -> tuple[float, ...]:
    """The margins η that γ_min is solved again with when it does not verify (a remainder).

    r is the largest entry of the widening relative to the largest entry of the vertex
    closed-loop data; the margins are r·(1, 3, 10, 30, 100), capped below 1 (the solver's
    units are scaled, so this is a heuristic for the retry only: the widened verification
    decides), each once.  Empty for an exact model.
    """
    E = remainder_widening(model, K)
    if E is None:
        return ()
    Kv = np.zeros((1, len(model.inputs), len(model.states))) if K is None else np.asarray(K)
    vertex = (  # the vertex closed loops (i, i) only: N of them, not N²
        model.at_vertices("A") - model.at_vertices("B") @ Kv,
        model.at_vertices("Bw"),
        model.at_vertices("C") - model.at_vertices("D") @ Kv,
        model.at_vertices("Dw"),
    )
    size = max(float(np.max(np.abs(x), initial=0.0)) for x in vertex)
    r = max(float(np.max(getattr(E, f), initial=0.0)) for f in LoopData.FIELDS) / max(size, 1e-300)
    # once each: a large r caps several at 0.5, and the same η solves to the same answer
    return tuple(dict.fromkeys(min(r * c, 0.5) for c in (1.0, 3.0, 10.0, 30.0, 100.0) if r > 0))


def widen(d: LoopData, E: LoopData | None, fields: Sequence[str] = LoopData.FIELDS) -> LoopData:
    """The 170-bit ball data ``d`` with each of ``fields`` widened by ± E (None: as is)."""
    if E is None:
        return d
    from lpvtool.numerics.intervals import IV

    def one(x: object, e: np.ndarray) -> np.ndarray:
        arr = np.asarray(x, dtype=object)
        if not np.any(e):
            return arr
        pm = np.empty(e.shape, dtype=object)
        for idx, v in np.ndenumerate(e):
            pm[idx] = IV.mpf([-float(v), float(v)])
        return arr + pm

    return LoopData(
        *(
            one(getattr(d, f), getattr(E, f)) if f in fields else getattr(d, f)
            for f in LoopData.FIELDS
        )
    )


def closed_loop_enclosures(model: LPVModel, K: np.ndarray | None) -> ClosedLoopPairs:
    """Interval enclosures of the same terms as :func:`closed_loop_data` (for verification).

    Formed lazily, only for the pairs (i, j) that the chosen conditions use; widened by the
    model's remainder (:func:`remainder_widening`), if it has one.
    """
    return ClosedLoopPairs(
        {n: model.enclose_at_vertices(n) for n in ALL_MATRICES},
        K,
        widening=remainder_widening(model, K),
    )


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

    def __init__(
        self,
        vertex: Mapping[str, Sequence[np.ndarray]],
        K: np.ndarray | None,
        *,
        widening: LoopData | None = None,
    ) -> None:
        super().__init__()
        self._vertex = vertex
        self._K = K
        self.widening = widening
        self._N = len(vertex["A"])
        self._cache: dict[Pair, LoopData] = {}

    def __getitem__(self, p: Pair) -> LoopData:
        if p not in self._cache:
            from lpvtool.numerics.intervals import IV_OPS, working_precision

            i, j = p
            if not (0 <= i < self._N and 0 <= j < self._N):
                raise KeyError(p)
            v = self._vertex
            if self._K is None:
                d = LoopData(v["A"][i], v["Bw"][i], v["C"][i], v["Dw"][i])
            else:
                Kj = IV_OPS.const(self._K[j])
                with working_precision():
                    d = LoopData(
                        v["A"][i] - np.dot(v["B"][i], Kj),
                        v["Bw"][i],
                        v["C"][i] - np.dot(v["D"][i], Kj),
                        v["Dw"][i],
                    )
            self._cache[p] = widen(d, self.widening)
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
