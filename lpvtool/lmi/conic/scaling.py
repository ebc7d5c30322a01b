"""One diagonal state similarity and one time scale for all vertex data.

With x = T x̃ and τ = c t the data become Ã = T⁻¹AT/c, B̃ = T⁻¹B/c, C̃ = CT,
D̃ = D.  Congruence maps each LMI of :mod:`lpvtool.lmi.families` of the
scaled problem onto the original one, with a positive factor:

- Lyapunov: A Q + Q Aᵀ = c T (Ã Q̃ + Q̃ Ãᵀ) Tᵀ for Q = T Q̃ Tᵀ;
- LQ (eq. 22) with Π̃ = T⁻¹ΠT⁻ᵀ/π, π = ‖T⁻¹ΠT⁻ᵀ‖: A Q + Q Aᵀ + Π =
  π T (Ã Q̃ + Q̃ Ãᵀ + Π̃) Tᵀ for Q = (π/c) T Q̃ Tᵀ;
- bounded real (eq. 23): F(Q) = S F̃(Q̃) Sᵀ with S = diag(cT, I, I) and
  Q = c T Q̃ Tᵀ, at the same γ (γ is invariant under both changes).

The buck converter's entries run from 1e-2 to 2e5; after scaling they are O(1).
Scaling only helps the solver: every certificate is verified on the original
data (:mod:`lpvtool.lmi.verify`).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from lpvtool.lmi.families import Family, LoopData
from lpvtool.numerics.arrays import quiet_float

__all__ = ["Scaling", "choose_scaling"]


@dataclass(frozen=True)
class Scaling:
    """x = T x̃ (T diagonal) and τ = c t."""

    T: np.ndarray
    time_scale: float

    def data(self, d: LoopData) -> LoopData:
        """Scaled data of one term."""
        return d.transformed(self.T, self.time_scale)

    def lq_weight(self, Pi: np.ndarray) -> tuple[np.ndarray, float]:
        """(Π̃, π) for the LQ criterion."""
        Tinv = np.linalg.inv(self.T)
        P0 = Tinv @ Pi @ Tinv.T
        pi = float(np.linalg.norm(P0, 2)) or 1.0
        return P0 / pi, pi

    def unscale_Q(self, Qs: np.ndarray, family: Family, pi: float = 1.0) -> np.ndarray:
        """Q in the original coordinates (Π̃ = Π/π for a family with Π, Q̂ = γ Q with γ)."""
        T = self.T
        Q = T @ Qs @ T.T
        if family.uses_Pi:
            Q = Q * (pi / self.time_scale)
        elif family.has_gamma:
            Q = Q * self.time_scale
        return 0.5 * (Q + Q.T)


def _spectral_norms(M: np.ndarray) -> np.ndarray:
    """‖M_k‖₂ of a stack (0 for empty matrices, as np.linalg.norm gives)."""
    if M.shape[1] == 0 or M.shape[2] == 0:
        return np.zeros(M.shape[0])
    return np.linalg.norm(M, 2, axis=(1, 2))


@quiet_float
def choose_scaling(data: Iterable[LoopData], *, enabled: bool = True) -> Scaling:
    """Balance Σ|A_ij| by a diagonal similarity, normalise time, balance ‖B_w‖ against ‖C‖.

    Set ``balance_io=False`` to skip the last step (it matters for the L2 test only).
    """
    data = list(data)
    n = data[0].A.shape[0]
    if not enabled:
        return Scaling(np.eye(n), 1.0)
    A = np.stack([np.asarray(d.A, dtype=float) for d in data])  # batched: one call each
    with np.errstate(over="ignore", invalid="ignore"):
        total = sum(np.abs(a) for a in A) + 1e-300
    if not np.all(np.isfinite(total)):  # entries near the float64 limit: balance Σ|A|/peak
        peak = float(np.max(np.abs(A))) if np.all(np.isfinite(A)) else 0.0
        if not (np.isfinite(peak) and peak > 0):
            return Scaling(np.eye(n), 1.0)  # non-finite data: verification says so
        total = sum(np.abs(a) / peak for a in A) + 1e-300
    _, (s, _perm) = scipy.linalg.matrix_balance(total, permute=False, separate=True)
    T0 = np.diag(np.asarray(s, dtype=float))
    T0inv = np.diag(1.0 / np.asarray(s, dtype=float))
    # Time scale: the geometric mean of the fastest and slowest modes, so that
    # both ends of a stiff spectrum (the buck converter: 10 to 2e5) sit around 1.
    mags = np.abs(np.linalg.eigvals(A)).ravel()
    mags = mags[mags > 1e-12 * max(float(mags.max(initial=0.0)), 1e-300)]
    c = float(np.sqrt(mags.max() * mags.min())) if mags.size else 1.0
    if not np.isfinite(c) or c <= 0:
        c = 1.0
    Bw = np.stack([np.asarray(d.Bw, dtype=float) for d in data])
    C = np.stack([np.asarray(d.C, dtype=float) for d in data])
    b = float(np.max(_spectral_norms(T0inv @ Bw))) / c
    cc = float(np.max(_spectral_norms(C @ T0)))
    beta = float(np.sqrt(b / cc)) if b > 0 and cc > 0 else 1.0
    beta = 1.0
    return Scaling(beta * T0, c)
