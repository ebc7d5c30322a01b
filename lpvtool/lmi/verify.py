"""Float64 verification of a returned certificate on the original, unscaled data.

A strict LMI F ≺ 0 counts as verified when, after an exact diagonal scaling
D F D by powers of two (which preserves definiteness and costs no rounding),
λ_max(D F D) < −δ, where δ bounds the rounding error of forming F in float64
(entrywise, |fl(XY) − XY| ≤ k ε |X||Y|, summed over the products and terms) and
the backward error of the symmetric eigensolver (16 k ε ‖DFD‖₂), by Weyl's
theorem.  Q ≻ 0 is verified the same way.  The reported worst eigenvalue is
λ_max(F) of the unscaled matrix.  Nothing is certified on the solver's word alone.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .families import NUMPY, LoopData

__all__ = ["Verification", "verify_certificate"]

EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class Verification:
    """Result of the float64 check.

    ``worst_eigenvalue`` is the largest eigenvalue over all LMIs (negative when
    they hold), ``worst_term`` the index of that LMI, ``rounding_bound`` the δ
    it had to beat, ``q_min_eigenvalue`` and ``q_condition`` describe Q.
    """

    verified: bool
    worst_eigenvalue: float
    worst_term: int
    rounding_bound: float
    q_min_eigenvalue: float
    q_condition: float
    message: str

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "verified": self.verified,
            "worst_eigenvalue": self.worst_eigenvalue,
            "worst_term": self.worst_term,
            "rounding_bound": self.rounding_bound,
            "Q_min_eigenvalue": self.q_min_eigenvalue,
            "Q_condition": self.q_condition,
            "message": self.message,
        }


def _power_of_two_scaling(F: np.ndarray) -> np.ndarray:
    """Diagonal D of powers of two with D F D having a unit-size diagonal (exact in float64)."""
    diag = np.abs(np.diag(F))
    scale = np.where(diag > 0, diag, max(float(np.max(np.abs(F))), 1.0))
    return np.exp2(-np.round(np.log2(scale) / 2))


def _strictly_negative(F: np.ndarray, E: np.ndarray) -> tuple[bool, float, float]:
    """Is F ≺ 0 despite rounding?  Returns (verified, λ_max(D F D), bound it must beat).

    ``E`` bounds entrywise the rounding error of forming F.  D scales exactly
    (powers of two), so D F D ≺ 0 ⇔ F ≺ 0; the eigensolver's backward error is
    bounded by 16 k ε ‖DFD‖₂ and the forming error by ‖D E D‖_F (Weyl).
    """
    d = _power_of_two_scaling(F)
    Fs = d[:, None] * F * d[None, :]
    Es = d[:, None] * E * d[None, :]
    k = F.shape[0]
    eigs = np.linalg.eigvalsh(Fs)
    bound = float(np.linalg.norm(Es)) + 16 * k * EPS * float(np.max(np.abs(eigs)))
    return bool(eigs[-1] + bound < 0), float(eigs[-1]), bound


def verify_certificate(
    builder: Callable[..., Any],
    Q: np.ndarray,
    terms: Sequence[Sequence[tuple[int, int]]],
    data: dict[tuple[int, int], LoopData],
    *,
    Pi: np.ndarray | None = None,
    g: float | None = None,
) -> Verification:
    """Check every LMI Σ_{(i,j) ∈ term} F(Q; data_ij) ≺ 0 and Q ≻ 0 in float64."""
    Q = 0.5 * (Q + Q.T)
    n = Q.shape[0]
    absQ = np.abs(Q)
    q_ok, _, _ = _strictly_negative(-Q, np.zeros_like(Q))
    q_eigs = np.linalg.eigvalsh(Q)
    q_cond = float(q_eigs[-1] / q_eigs[0]) if q_eigs[0] > 0 else float("inf")
    worst, worst_k, worst_bound, ok = -np.inf, -1, 0.0, True
    worst_scaled = -np.inf
    absPi = np.abs(Pi) if Pi is not None else None
    absg = abs(g) if g is not None else None
    for k, term in enumerate(terms):
        F = sum(builder(NUMPY, Q, data[p], Pi=Pi, g=g) for p in term)
        F = 0.5 * (F + F.T)
        # Entrywise bound on the rounding of the products and of the sum over the term.
        magnitude = sum(np.abs(builder(NUMPY, absQ, _abs(data[p]), Pi=absPi, g=absg)) for p in term)
        E = (n + len(term) + 2) * EPS * magnitude
        holds, lam_scaled, bound = _strictly_negative(F, E)
        ok = ok and holds
        lam = float(np.linalg.eigvalsh(F)[-1])
        if lam_scaled + bound > worst_scaled + worst_bound or worst_k < 0:
            worst_scaled, worst_bound, worst_k = lam_scaled, bound, k
            worst = lam
    verified = ok and q_ok
    if verified:
        msg = (
            f"verified: all {len(terms)} LMIs hold in float64 on the original data "
            f"(worst eigenvalue {worst:.3e}; scaled {worst_scaled:.3e} < −{worst_bound:.1e})"
        )
    elif not q_ok:
        msg = f"Q is not positive definite in float64 (λ_min(Q) = {q_eigs[0]:.3e})"
    else:
        msg = (
            f"LMI {worst_k + 1} fails in float64: after exact diagonal scaling its largest "
            f"eigenvalue {worst_scaled:.3e} is not below −{worst_bound:.1e} (the rounding bound)"
        )
    return Verification(verified, worst, worst_k, worst_bound, float(q_eigs[0]), q_cond, msg)


def _abs(d: LoopData) -> LoopData:
    return LoopData(np.abs(d.A), np.abs(d.Bw), np.abs(d.C), np.abs(d.Dw))
