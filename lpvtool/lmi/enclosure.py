"""Rigorous float64 enclosures of the LMI matrices of :mod:`lpvtool.lmi.families`, batched.

The same three matrices as the builders of :mod:`lpvtool.lmi.families`, evaluated on
interval data (:class:`lpvtool.numerics.interval64.Interval`, outward rounded) for all LMIs at
once:

- Lyapunov (Theorem 2.1 eq. 3; Lemma 3.1 eq. 11): S Q + Q Sᵀ;
- LQ (eq. 4; Theorem 3.2 eq. 22): S Q + Q Sᵀ + m Π;
- bounded real (eq. 6; Theorem 3.2 eq. 23): [[S Q + Q Sᵀ, B_w, Q Cᵀ],
  [B_wᵀ, −m γ² I, D_wᵀ], [C Q, D_w, −m I]],

where S, B_w, C, D_w are the sums of the data over the m pairs (i, j) of one LMI
(the builders are affine in the data, so Σ_p F(Q; d_p) is F of the summed data with
its constant blocks counted m times).  Only the closed-loop terms that the chosen
conditions use are formed (:meth:`VertexEnclosure.terms`): N LMIs for vertex
conditions, not N².
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from lpvtool.lmi.data import EnclosedPairs, as_interval
from lpvtool.lmi.families import Family, LoopData
from lpvtool.numerics.arrays import quiet_float
from lpvtool.numerics.interval64 import (
    EPS,
    Interval,
    certify_positive_definite,
    gamma_bound,
    sum_upper,
    up,
)

__all__ = [
    "LmiCheck",
    "TermIntervals",
    "VertexEnclosure",
    "check_dual",
    "check_lmis",
    "enclose_lmis",
    "term_intervals",
]

Pair = tuple[int, int]


def _sum_batch(x: Interval, axis: int) -> Interval:
    """Σ along ``axis`` of a batch of intervals, outward rounded."""
    n = x.shape[axis]
    m = np.sum(x.mid, axis=axis)
    err = up(gamma_bound(max(n, 1)) * sum_upper(np.abs(x.mid), axis=axis))
    return Interval(m, up(sum_upper(x.rad, axis=axis) + err))


@dataclass(frozen=True)
class TermIntervals:
    """Per LMI, the sums over its pairs of A, B_w, C, D_w (intervals) and the pair count."""

    A: Interval
    Bw: Interval
    C: Interval
    Dw: Interval
    count: np.ndarray

    @property
    def size(self) -> int:
        """Number of LMIs."""
        return int(self.count.size)

    def midpoints(self) -> LoopData:
        """Stacked float data (the midpoints) for the solver."""
        return LoopData(self.A.mid, self.Bw.mid, self.C.mid, self.Dw.mid)


def term_intervals(terms: Sequence[Sequence[Pair]], data: Mapping[Pair, LoopData]) -> TermIntervals:
    """Sum each term's data from a dict of (float, arb-ball or Interval) LoopData."""
    cache: dict[Pair, tuple[Interval, ...]] = {}

    def of(p: Pair) -> tuple[Interval, ...]:
        if isinstance(data, EnclosedPairs):
            return data.intervals(p)
        if p not in cache:
            d = data[p]
            cache[p] = tuple(as_interval(x) for x in (d.A, d.Bw, d.C, d.Dw))
        return cache[p]

    width = max(len(t) for t in terms)
    if width == 1:  # vertex and all-pairs conditions: stack, no sums
        parts = [of(t[0]) for t in terms]
        A, Bw, C, Dw = (Interval.stack([p[f] for p in parts]) for f in range(4))
        return TermIntervals(A, Bw, C, Dw, np.ones(len(terms), dtype=np.int64))
    fields: list[list[Interval]] = [[], [], [], []]
    for term in terms:
        parts = [of(p) for p in term]
        for f in range(4):
            total = parts[0][f]
            for extra in parts[1:]:
                total = total + extra[f]
            fields[f].append(total)
    A, Bw, C, Dw = (Interval.stack(f) for f in fields)
    return TermIntervals(A, Bw, C, Dw, np.array([len(t) for t in terms], dtype=np.int64))


@dataclass(frozen=True)
class VertexEnclosure:
    """Enclosures of the plant at the N vertices and the vertex gains K_j (exact floats).

    G_ij = A_i − B_i K_j and C_i − D_i K_j are formed, outward rounded, only for the
    pairs an LMI uses.
    """

    A: Interval
    B: Interval
    C: Interval
    D: Interval
    Bw: Interval
    Dw: Interval
    K: np.ndarray | None

    @property
    def n_vertices(self) -> int:
        """N."""
        return int(self.A.shape[0])

    def pairs(self, i: np.ndarray, j: np.ndarray) -> tuple[Interval, Interval, Interval, Interval]:
        """(A_i − B_i K_j, B_w,i, C_i − D_i K_j, D_w,i) for index arrays i, j."""
        A, Bw, C, Dw = self.A[i], self.Bw[i], self.C[i], self.Dw[i]
        if self.K is None:
            return A, Bw, C, Dw
        K = Interval.point(self.K[j])
        return A - self.B[i].matmul(K), Bw, C - self.D[i].matmul(K), Dw

    def terms(self, terms: Sequence[Sequence[Pair]]) -> TermIntervals:
        """The summed data of every LMI (vectorised over the terms)."""
        width = max(len(t) for t in terms)
        count = np.array([len(t) for t in terms], dtype=np.int64)
        total: list[Interval] | None = None
        for slot in range(width):
            rows = np.array([k for k, t in enumerate(terms) if len(t) > slot], dtype=np.intp)
            ij = np.array([terms[k][slot] for k in rows], dtype=np.intp).reshape(-1, 2)
            part = self.pairs(ij[:, 0], ij[:, 1])
            if total is None:
                total = list(part)
                continue
            for f in range(4):
                cur = total[f]
                add = Interval(np.zeros(cur.shape), np.zeros(cur.shape))
                add.mid[rows] = part[f].mid
                add.rad[rows] = part[f].rad
                total[f] = cur + add
        assert total is not None
        return TermIntervals(total[0], total[1], total[2], total[3], count)


def _identity_blocks(size: int, diag: Interval) -> Interval:
    """Batch of diagonal matrices with the (batched scalar) interval ``diag`` on the diagonal."""
    L = diag.shape[0]
    eye = np.eye(size)
    return Interval(
        diag.mid[:, None, None] * eye[None],
        np.broadcast_to(diag.rad[:, None, None] * eye, (L, size, size)).copy(),
    )


class _IntervalArith:
    """The :class:`~lpvtool.lmi.families.Arith` of batched interval64 LMIs, count-scaled."""

    def __init__(self, t: TermIntervals, Q: np.ndarray, count: np.ndarray) -> None:
        self.t, self.Q, self.count = t, Q, count

    def data(self, name: str) -> Interval:
        return getattr(self.t, name)

    def product(self, name: str) -> Interval:
        return getattr(self.t, name).matmul_point(self.Q)

    def sym(self, X: Interval) -> Interval:
        return X.symmetric_part_of_sum()  # S Q + Q Sᵀ = S Q + (S Q)ᵀ, Q = Qᵀ exactly

    def decision(self, weight: float) -> Interval:
        Q = Interval.point(self.Q[None]).scale(self.count[:, None, None])
        return Q.scale(weight)

    def zeros(self, rows: int, cols: int) -> Interval:
        return Interval.point(np.zeros((self.count.shape[0], rows, cols)))

    def T(self, x: Interval) -> Interval:  # noqa: N802 - numpy's name
        return x.T

    def block(self, rows: list[list[Interval]]) -> Interval:
        mid = np.concatenate([np.concatenate([b.mid for b in r], axis=-1) for r in rows], axis=-2)
        rad = np.concatenate([np.concatenate([b.rad for b in r], axis=-1) for r in rows], axis=-2)
        return Interval(mid, rad)

    def weighted(self, X11: Interval, Pi: np.ndarray) -> Interval:
        pi = Interval.point(np.asarray(Pi, dtype=np.float64)[None])
        return X11 + pi.scale(self.count[:, None, None])

    def eye_block(self, size: int, weight: float | None) -> Interval:
        if weight is None:
            return _identity_blocks(size, Interval.point(-self.count))
        L = self.count.shape[0]
        return _identity_blocks(size, Interval.point(np.full(L, -float(weight))).scale(self.count))


@quiet_float
def enclose_lmis(
    family: Family,
    Q: np.ndarray,
    t: TermIntervals,
    *,
    Pi: np.ndarray | None = None,
    g: float | None = None,
) -> Interval:
    """Enclosures of every LMI matrix Σ_p F(Q; d_p), shape (L, k, k), for exact float Q, Π, g.

    ``g`` is γ² of eq. (23) for a family with γ.
    """
    Q = np.asarray(Q, dtype=np.float64)
    return family.batched(_IntervalArith(t, Q, t.count.astype(np.float64)), Pi=Pi, g=g)


@dataclass(frozen=True)
class LmiCheck:
    """Per LMI: proven ≺ 0, λ_max of the midpoint (unscaled and after the exact scaling), shift."""

    proven: np.ndarray
    max_eigenvalue: np.ndarray
    scaled_max_eigenvalue: np.ndarray
    shift: np.ndarray
    q_proven: bool
    q_eigenvalues: np.ndarray

    @property
    def verified(self) -> bool:
        """Every LMI ≺ 0 and Q ≻ 0, proven."""
        return bool(self.q_proven and np.all(self.proven))

    @property
    def worst(self) -> int:
        """The LMI closest to failing after the exact diagonal scaling."""
        if self.proven.size == 0:
            return -1
        return int(np.argmax(self.scaled_max_eigenvalue + self.shift))


@quiet_float
def check_lmis(F: Interval, Q: np.ndarray) -> LmiCheck:
    """Prove every F ≺ 0 (a batch of interval matrices) and Q ≻ 0."""
    neg = certify_positive_definite(-F)
    d = neg.scale
    scaled = d[..., :, None] * F.mid * d[..., None, :]
    sym = 0.5 * (scaled + np.swapaxes(scaled, -1, -2))
    lam_scaled = np.linalg.eigvalsh(sym)[..., -1] if F.mid.size else np.zeros(0)
    mid = 0.5 * (F.mid + np.swapaxes(F.mid, -1, -2))
    lam = np.linalg.eigvalsh(mid)[..., -1] if F.mid.size else np.zeros(0)
    Qs = 0.5 * (Q + Q.T)
    q_test = certify_positive_definite(Interval.point(Qs[None]))
    return LmiCheck(
        neg.proven, lam, lam_scaled, neg.shift, bool(q_test.proven[0]), np.linalg.eigvalsh(Qs)
    )


@dataclass(frozen=True)
class DualCheck:
    """The theorem-of-alternatives check of Lyapunov duals Z_k (see verify_lyapunov_dual).

    ``exact``: M ⪰ 0 was decided in rational arithmetic (point data, small problems),
    which also proves a singular M ⪰ 0 (e.g. M = 0); otherwise M ≻ 0 was proven in
    float64 by :func:`lpvtool.numerics.interval64.certify_positive_definite`.
    """

    proven: bool
    m_min_scaled: float
    shift: float
    margin_bound: float
    exact: bool = False


#: Largest L·n³ for which M is formed in exact rational arithmetic.
EXACT_DUAL_WORK = 200_000


def _exactly_psd(M: list[list[Fraction]]) -> bool:
    """Symmetric rational M ⪰ 0, by elimination: a zero pivot needs a zero column."""
    n = len(M)
    A = [row[:] for row in M]
    for j in range(n):
        pivot = A[j][j]
        if pivot < 0:
            return False
        if pivot == 0:
            if any(A[i][j] != 0 for i in range(j + 1, n)):
                return False
            continue
        for i in range(j + 1, n):
            f = A[i][j] / pivot
            if f:
                for c in range(j, n):
                    A[i][c] -= f * A[j][c]
    return True


def _exact_dual(Z: np.ndarray, S: np.ndarray) -> bool:
    """M = Σ_k (S_kᵀ Z_k + Z_k S_k) ⪰ 0 exactly, for exact float S_k and Z_k."""
    L, n, _ = S.shape
    M = [[Fraction(0)] * n for _ in range(n)]
    for k in range(L):
        Zk = [[Fraction(float(v)) for v in row] for row in Z[k]]
        Sk = [[Fraction(float(v)) for v in row] for row in S[k]]
        for i in range(n):
            for j in range(n):
                M[i][j] += sum(
                    (Sk[p][i] * Zk[p][j] + Zk[i][p] * Sk[p][j] for p in range(n)), Fraction(0)
                )
    return _exactly_psd(M)


@quiet_float
def check_dual(Z: np.ndarray, t: TermIntervals) -> DualCheck:
    """Check Z_k ⪰ 0 (given as PSD-projected, slightly shifted floats) and M ≻ 0 rigorously.

    M = Σ_k (S_kᵀ Z_k + Z_k S_k) with S_k the summed A of LMI k.
    """
    Z = 0.5 * (Z + np.swapaxes(Z, -1, -2))
    n = Z.shape[-1]
    z_ok = bool(np.all(certify_positive_definite(Interval.point(Z)).proven))
    ZS = t.A.rmatmul_point(Z)  # Z_k S_k
    M = _sum_batch(ZS.symmetric_part_of_sum(), axis=0)
    test = certify_positive_definite(Interval(M.mid[None], M.rad[None]))
    d = test.scale[0]
    Ms = d[:, None] * M.mid * d[None, :]
    m_min = float(np.linalg.eigvalsh(0.5 * (Ms + Ms.T))[0])
    total = float(np.sum(np.trace(Z, axis1=-2, axis2=-1)))
    proven = bool(z_ok and test.proven[0] and total > 0)
    exact = False
    L = Z.shape[0]
    if not proven and z_ok and total > 0 and not np.any(t.A.rad) and L * n**3 <= EXACT_DUAL_WORK:
        exact = proven = _exact_dual(Z, t.A.mid)
    eigs = np.linalg.eigvalsh(0.5 * (M.mid + M.mid.T))
    radius = float(np.max(sum_upper(M.rad, axis=-1)))
    unscaled_min = float(eigs[0]) - radius - 16 * n * EPS * float(np.max(np.abs(eigs)))
    margin = 0.0 if proven else max(0.0, -unscaled_min) / max(total, 1e-300)
    return DualCheck(proven, m_min, float(test.shift[0]), margin, exact)
