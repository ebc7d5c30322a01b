"""Vectorised float64 interval matrices with outward rounding, and a rigorous definiteness test.

The hot path of verification (:mod:`lpvtool.lmi.enclosure`) runs here instead of in
170-bit arb balls: an :class:`Interval` is a pair of float64 arrays (mid, rad) with
|x − mid| ≤ rad entrywise for every real x it stands for, over any leading batch
dimensions.  Rounding is accounted for with round-to-nearest arithmetic only:

- every radius is computed from nonnegative quantities and each elementary result
  r = fl(a ∘ b) is moved up by one ulp, ``np.nextafter(r, inf)``: the exact a ∘ b
  lies within half an ulp of r, so the moved value bounds it from above;
- a sum fl(a ± b) of midpoints is off by at most u|a ± b| ≤ ε|fl(a ± b)|
  (u = 2⁻⁵³ the unit roundoff, ε = 2u; additions are exact on underflow);
- a product of matrices with inner dimension k is off by at most
  |fl(XY) − XY| ≤ γ_k |X||Y| + kη, γ_k = ku/(1 − ku), η the smallest subnormal, for
  any order of the inner products, blocked or with fused multiply-adds
  (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., §3.1 and §3.5);
  we use the smallest normal number in place of η, a far larger allowance.  For
  X, Y ≥ 0 this gives XY ≤ (fl(XY) + kη)/(1 − γ_k) ≤ (fl(XY) + kη)(1 + 2γ_k)
  (Rump, "Fast and parallel interval arithmetic", BIT 39 (1999) 534–554).

:func:`certify_positive_definite` proves X ≻ 0 for every symmetric X in a batch of
interval matrices by one floating-point Cholesky factorisation each (after Rump,
"Verification of positive definiteness", BIT 46 (2006) 433–452), with the bound
derived in docs/numerics.md ("Verification in float64").  Only the exact evaluation of the
spec's expressions uses arb balls (:mod:`lpvtool.numerics.intervals`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "EPS",
    "TINY",
    "UNIT_ROUNDOFF",
    "DefinitenessTest",
    "InstabilityProof",
    "Interval",
    "certify_positive_definite",
    "gamma_bound",
    "power_of_two_scaling",
    "prove_not_schur",
    "prove_unstable",
    "sum_upper",
    "up",
    "upper_matmul",
]

UNIT_ROUNDOFF = 2.0**-53
EPS = 2.0**-52
#: The smallest normal float64, used as the (generous) underflow allowance per operation.
TINY = float(np.finfo(np.float64).tiny)
_INF = np.inf


def up(x: np.ndarray | float) -> np.ndarray:
    """One ulp up: an upper bound of the exact value of a round-to-nearest result."""
    return np.nextafter(x, _INF)


def gamma_bound(k: int) -> float:
    """An upper bound of γ_k = k u / (1 − k u) (Higham §3.1), valid for k u ≤ 1/2."""
    if k * UNIT_ROUNDOFF > 0.5:
        raise ValueError(f"γ_k needs k u ≤ 1/2, got k = {k}")
    ku = k * UNIT_ROUNDOFF  # exact: an integer times a power of two
    return float(up(ku * up(1.0 + up(2.0 * ku))))  # 1/(1 − x) ≤ 1 + 2x for x ≤ 1/2


def sum_upper(x: np.ndarray, axis: int | tuple[int, ...]) -> np.ndarray:
    """An upper bound of the exact sum of nonnegative entries along ``axis``.

    Any summation order gives fl(Σ x) ≥ (1 − γ_{k−1}) Σ x for x ≥ 0 (Higham §4.2).
    """
    x = np.asarray(x, dtype=np.float64)
    k = int(np.prod([x.shape[a] for a in np.atleast_1d(axis)])) if x.size else 1
    s = np.sum(x, axis=axis)
    return up(s * up(1.0 + 2.0 * gamma_bound(max(k, 1))))


def upper_matmul(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """An upper bound of the exact product X Y of nonnegative (stacked) matrices."""
    k = X.shape[-1]
    P = np.matmul(X, Y)
    factor = float(up(1.0 + 2.0 * gamma_bound(max(k, 1))))
    return up(up(P + k * TINY) * factor)


def _add_rad(*terms: np.ndarray) -> np.ndarray:
    total = terms[0]
    for t in terms[1:]:
        total = up(total + t)
    return total


@dataclass(frozen=True)
class Interval:
    """Interval matrices (or a batch of them): every x with |x − mid| ≤ rad entrywise."""

    mid: np.ndarray
    rad: np.ndarray

    def __post_init__(self) -> None:
        mid = np.asarray(self.mid, dtype=np.float64)
        rad = np.asarray(self.rad, dtype=np.float64)
        if mid.shape != rad.shape:
            raise ValueError(f"Interval: mid has shape {mid.shape} but rad has {rad.shape}")
        if not np.all(rad >= 0):  # a negative or a nan radius (one pass)
            raise ValueError("Interval: radii must be nonnegative (inf allowed)")
        object.__setattr__(self, "mid", mid)
        object.__setattr__(self, "rad", rad)

    # -- construction -------------------------------------------------------------

    @classmethod
    def point(cls, x: np.ndarray | float) -> Interval:
        """A float array as an exact (zero-radius) interval."""
        m = np.asarray(x, dtype=np.float64)
        point = object.__new__(cls)  # zero radii of mid's shape: nothing to check
        object.__setattr__(point, "mid", m)
        object.__setattr__(point, "rad", np.zeros_like(m))
        return point

    @classmethod
    def from_object_array(cls, x: np.ndarray) -> Interval:
        """From an object array of arb balls (:mod:`~lpvtool.numerics.intervals`).

        Rigorously: each bound is rounded outward.
        """
        from lpvtool.numerics.intervals import mid_rad

        mid, rad = mid_rad(np.asarray(x, dtype=object))
        return cls(mid, rad)

    @classmethod
    def stack(cls, items: list[Interval], axis: int = 0) -> Interval:
        """Stack intervals of one shape along a new axis."""
        return cls(
            np.stack([i.mid for i in items], axis=axis), np.stack([i.rad for i in items], axis=axis)
        )

    # -- shape ----------------------------------------------------------------------

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the arrays."""
        return tuple(self.mid.shape)

    @property
    def T(self) -> Interval:  # noqa: N802 - the matrix transpose, as numpy names it
        """Transpose of the last two axes (exact)."""
        return Interval(np.swapaxes(self.mid, -1, -2), np.swapaxes(self.rad, -1, -2))

    def __getitem__(self, index: Any) -> Interval:
        return Interval(self.mid[index], self.rad[index])

    @property
    def magnitude(self) -> np.ndarray:
        """An upper bound of |x| entrywise."""
        return up(np.abs(self.mid) + self.rad)

    # -- arithmetic -------------------------------------------------------------------

    def __add__(self, other: Interval) -> Interval:
        m = self.mid + other.mid
        return Interval(m, _add_rad(self.rad, other.rad, up(EPS * np.abs(m))))

    def __sub__(self, other: Interval) -> Interval:
        m = self.mid - other.mid
        return Interval(m, _add_rad(self.rad, other.rad, up(EPS * np.abs(m))))

    def __neg__(self) -> Interval:
        return Interval(-self.mid, self.rad)

    def scale(self, c: float | np.ndarray) -> Interval:
        """The product c · x for exact float scalars c (broadcast over the batch as given)."""
        c = np.asarray(c, dtype=np.float64)
        m = c * self.mid
        return Interval(
            m, _add_rad(up(np.abs(c) * self.rad), up(EPS * np.abs(m)), np.full(m.shape, TINY))
        )

    def matmul(self, other: Interval) -> Interval:
        """An enclosure of every product x y for x in self, y in other (batched)."""
        k = self.shape[-1]
        g = gamma_bound(max(k, 1))
        Xm, Xr, Ym, Yr = self.mid, self.rad, other.mid, other.rad
        m = np.matmul(Xm, Ym)
        aX, aY = np.abs(Xm), np.abs(Ym)
        # |xy − fl(XmYm)| ≤ Xr(|Ym| + Yr) + |Xm|(Yr + γ_k|Ym|) + kη
        left = upper_matmul(Xr, up(aY + Yr)) if np.any(Xr) else np.zeros(m.shape)
        right_w = up(Yr + up(g * aY))
        right = upper_matmul(aX, right_w)
        return Interval(m, _add_rad(left, right, np.full(m.shape, k * TINY)))

    def matmul_point(self, Y: np.ndarray) -> Interval:
        """An enclosure of x Y for x in self and the exact float matrix Y."""
        return self.matmul(Interval.point(Y))

    def rmatmul_point(self, X: np.ndarray) -> Interval:
        """An enclosure of X y for the exact float matrix X and y in self."""
        return Interval.point(X).matmul(self)

    def symmetric_part_of_sum(self) -> Interval:
        """An enclosure of x + xᵀ (exactly symmetric midpoint and radius)."""
        m = self.mid + np.swapaxes(self.mid, -1, -2)
        r = _add_rad(self.rad, np.swapaxes(self.rad, -1, -2), up(EPS * np.abs(m)))
        return Interval(m, r)


def power_of_two_scaling(F: np.ndarray) -> np.ndarray:
    """Diagonal D (as vectors, batched) of powers of two giving D F D a unit-size diagonal.

    Multiplying by powers of two is exact unless it under- or overflows; the callers
    check that it did not (:func:`certify_positive_definite`).
    """
    diag = np.abs(np.diagonal(F, axis1=-2, axis2=-1))
    biggest = np.max(np.abs(F), axis=(-2, -1), keepdims=False) if F.size else np.ones(F.shape[:-2])
    fallback = np.maximum(biggest, 1.0)[..., None]
    scale = np.where(diag > 0, diag, fallback)
    with np.errstate(divide="ignore", invalid="ignore"):
        exponent = np.round(np.log2(scale) / 2)
    exponent = np.where(np.isfinite(exponent), exponent, 0.0)
    return np.exp2(-np.clip(exponent, -500, 500))


@dataclass(frozen=True)
class DefinitenessTest:
    """Outcome of :func:`certify_positive_definite` for each matrix of a batch.

    ``proven[b]``: every symmetric matrix of interval b is positive definite.
    ``shift[b]``: the shift c that the Cholesky factorisation of D(mid)D − cI had to
    survive (the radius bound plus the rounding allowance), in the scaled units.
    ``scale[b]``: the exact power-of-two diagonal D used.
    """

    proven: np.ndarray
    shift: np.ndarray
    scale: np.ndarray


def _cholesky_batch(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Floating-point Cholesky X = RᵀR of a batch, standard column algorithm.

    Returns (R, completed): R upper triangular; ``completed[b]`` is False when a pivot
    was not positive or a value not finite (R of that matrix is then meaningless).
    """
    batch, k = X.shape[:-2], X.shape[-1]
    R = np.zeros(X.shape)
    ok = np.all(np.isfinite(X), axis=(-2, -1))
    for j in range(k):
        col = R[..., :j, j]
        pivot = X[..., j, j] - np.sum(col * col, axis=-1)
        ok &= pivot > 0
        rjj = np.sqrt(np.where(pivot > 0, pivot, 1.0))
        R[..., j, j] = rjj
        if j + 1 < k:
            inner = np.einsum("...p,...pc->...c", col, R[..., :j, j + 1 :]) if j else 0.0
            R[..., j, j + 1 :] = (X[..., j, j + 1 :] - inner) / rjj[..., None]
    ok &= np.all(np.isfinite(R), axis=(-2, -1))
    return R, ok.reshape(batch)


def certify_positive_definite(F: Interval) -> DefinitenessTest:
    """Prove that every symmetric matrix in each interval of a batch (…, k, k) is ≻ 0.

    With the exact power-of-two scaling D, A = D·mid·D and ρ ≥ ‖D·rad·D‖₂ (the largest
    row sum, rounded up): X = fl(A − cI) for c = ρ + c₀ with the a-priori allowance
    c₀ = 2(γ_{k+1}/(1 − γ_{k+1}) tr A⁺ + ε max|A_ii|) + underflow.  If the
    floating-point Cholesky factorisation R̂ of X completes, R̂ᵀR̂ = X + ΔX with
    |ΔX| ≤ γ_{k+1}|R̂ᵀ||R̂| (Higham, Theorem 10.3), so
    λ_min(A) ≥ c − γ_{k+1}‖R̂‖_F² − ε max|X_ii| − k(k+1)·tiny·(2 + max X_ii);
    the proof holds when that is > ρ, checked a posteriori in upward-rounded arithmetic.
    Then λ_min(D x D) ≥ λ_min(A) − ρ > 0 for every x in the interval (Weyl).
    """
    mid, rad = F.mid, F.rad
    k = mid.shape[-1]
    batch = mid.shape[:-2]
    if k == 0:
        return DefinitenessTest(np.ones(batch, bool), np.zeros(batch), np.ones((*batch, 0)))
    upper = np.triu(np.ones((k, k), dtype=bool))
    mid = np.where(upper, mid, np.swapaxes(mid, -1, -2))  # the upper triangle, mirrored
    rad = np.maximum(rad, np.swapaxes(rad, -1, -2))
    d = power_of_two_scaling(mid)
    scale2 = d[..., :, None] * d[..., None, :]
    A = scale2 * mid  # exact unless it underflows: then the lost part joins the radius
    inexact = (A / scale2 != mid) & np.isfinite(mid)
    Rs = up(scale2 * rad)
    if np.any(inexact):
        Rs = np.where(inexact, up(up(Rs + up(EPS * np.abs(A))) + TINY), Rs)
    rho = np.max(sum_upper(Rs, axis=-1), axis=-1)  # ‖R‖₂ ≤ ‖R‖∞ for symmetric R ≥ 0
    rho = np.where(np.isfinite(rho), rho, np.inf)
    diag = np.diagonal(A, axis1=-2, axis2=-1)
    g = gamma_bound(k + 1)
    beta = float(up(g * up(1.0 + 2.0 * g)))  # ≥ γ/(1 − γ)
    trace_pos = sum_upper(np.clip(diag, 0.0, None), axis=-1)
    max_diag = np.max(np.abs(diag), axis=-1)
    under = up(k * (k + 1) * TINY * up(2.0 + max_diag))
    c0 = up(2.0 * up(up(beta * trace_pos) + up(EPS * max_diag)) + under)
    c = up(rho + c0)
    eye = np.eye(k, dtype=bool)
    X = np.where(eye, A - c[..., None, None], A)
    R, completed = _cholesky_batch(X)
    frob2 = sum_upper(up(R * R), axis=(-2, -1))  # each square rounded up, then the sum
    max_x = np.max(np.abs(np.diagonal(X, axis1=-2, axis2=-1)), axis=-1)
    under_x = up(k * (k + 1) * TINY * up(2.0 + max_x))
    needed = up(up(up(rho + up(g * frob2)) + up(EPS * max_x)) + under_x)
    proven = completed & (c > needed) & np.isfinite(c)
    return DefinitenessTest(proven, c, d)


@dataclass(frozen=True)
class InstabilityProof:
    """Outcome of :func:`prove_unstable`: ``proven``, and how (or why not), in one sentence."""

    proven: bool
    how: str


def prove_unstable(T: Interval) -> InstabilityProof:
    """Prove that every real matrix in the interval T (n, n) has an eigenvalue with Re λ > 0.

    The main inertia theorem (Ostrowski and Schneider, "Some theorems on the inertia of
    general matrices", J. Math. Anal. Appl. 4 (1962) 72–84): if X is symmetric and
    TᵀX + XT ≻ 0, then T has exactly as many eigenvalues with Re λ > 0 as X has positive
    eigenvalues, and none on the imaginary axis. X is the float solution of
    mid(T)ᵀX + X mid(T) = I; then TᵀX + XT ≻ 0 is proven for every T in the interval by
    :func:`certify_positive_definite` on its enclosure, and X ≻ 0 in one direction v by
    vᵀXv > 0 (a positive diagonal entry of X, which is exact, or the top eigenvector,
    in interval arithmetic). No eigenvalue error bound is needed, so a computed
    eigenvalue's sign is never taken on trust.
    """
    import warnings

    import scipy.linalg

    M = T.mid
    n = M.shape[-1]
    if n == 0 or not (np.all(np.isfinite(M)) and np.all(np.isfinite(T.rad))):
        return InstabilityProof(False, "the matrix is not finite")
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a near-singular equation: the proof decides
            X = scipy.linalg.solve_continuous_lyapunov(M.T, np.eye(n))
    except (np.linalg.LinAlgError, ValueError) as exc:  # eigenvalues λ_i + λ_j = 0
        return InstabilityProof(False, f"Tᵀ X + X T = I has no solution ({exc})")
    X = (X + X.T) / 2
    if not np.all(np.isfinite(X)):
        return InstabilityProof(False, "Tᵀ X + X T = I has no finite solution")
    H = T.T.matmul_point(X) + T.rmatmul_point(X)
    if not bool(certify_positive_definite(H).proven):
        return InstabilityProof(False, "Tᵀ X + X T ≻ 0 could not be proven")
    return _positive_direction(
        X, "TᵀX + XT ≻ 0", "Re λ > 0 (the inertia theorem)", "T may be stable"
    )


def prove_not_schur(T: Interval) -> InstabilityProof:
    """Prove that every real matrix in the interval T (n, n) has an eigenvalue with |λ| > 1.

    The discrete (Stein) form of the inertia argument. X is the float solution of
    mid(T)ᵀ X mid(T) − X = I; then TᵀXT − X ≻ 0 is proven for every T in the interval by
    :func:`certify_positive_definite` on its enclosure, and vᵀXv > 0 for one direction v
    (a positive diagonal entry of X, or the top eigenvector in interval arithmetic).
    Why that suffices: an eigenvector Tu = λu gives u*(TᵀXT − X)u = (|λ|² − 1) u*Xu > 0,
    so no |λ| = 1; and if every |λ| < 1, the Stein equation X − TᵀXT = −H with H ≻ 0 has
    the unique solution X = −Σ_k (Tᵀ)ᵏ H Tᵏ ≺ 0, which vᵀXv > 0 contradicts. Hence T has
    an eigenvalue outside the closed unit disc: ρ(T) > 1. No eigenvalue error bound is used.
    """
    import warnings

    import scipy.linalg

    M = T.mid
    n = M.shape[-1]
    if n == 0 or not (np.all(np.isfinite(M)) and np.all(np.isfinite(T.rad))):
        return InstabilityProof(False, "the matrix is not finite")
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a near-singular equation: the proof decides
            # solve_discrete_lyapunov(a, q) solves a X aᴴ − X + q = 0: a = Mᵀ, q = −I
            X = scipy.linalg.solve_discrete_lyapunov(M.T, -np.eye(n))
    except (np.linalg.LinAlgError, ValueError) as exc:  # eigenvalues with λ_i λ_j = 1
        return InstabilityProof(False, f"Tᵀ X T − X = I has no solution ({exc})")
    X = (X + X.T) / 2
    if not np.all(np.isfinite(X)):
        return InstabilityProof(False, "Tᵀ X T − X = I has no finite solution")
    H = T.T.matmul_point(X).matmul(T) - Interval.point(X)
    if not bool(certify_positive_definite(H).proven):
        return InstabilityProof(False, "Tᵀ X T − X ≻ 0 could not be proven")
    return _positive_direction(
        X, "TᵀXT − X ≻ 0", "|λ| > 1 (the Stein inertia argument)", "T may be Schur stable"
    )


def _positive_direction(
    X: np.ndarray, proven: str, eigenvalue: str, otherwise: str
) -> InstabilityProof:
    """The last step of both inertia proofs: one direction v with vᵀXv > 0, proven.

    ``proven`` is the inequality already proven on the enclosure; ``eigenvalue`` what it and
    vᵀXv > 0 give; ``otherwise`` what the failure means.
    """
    if float(np.max(np.diagonal(X))) > 0:
        return InstabilityProof(
            True,
            f"{proven} (proven on interval enclosures) with a positive diagonal entry "
            f"of X, so T has an eigenvalue with {eigenvalue}",
        )
    _, vecs = np.linalg.eigh(X)
    v = vecs[:, -1:]
    quad = Interval.point(v.T).matmul(Interval.point(X)).matmul(Interval.point(v))
    if float(quad.mid[0, 0] - quad.rad[0, 0]) > 0:
        return InstabilityProof(
            True,
            f"{proven} (proven on interval enclosures) with vᵀXv > 0, so T has an "
            f"eigenvalue with {eigenvalue}",
        )
    return InstabilityProof(False, f"X has no proven positive direction: {otherwise}")
