"""A PDLF certificate held against the true closed loop on a grid of θ × rate vertices.

The certificate of :mod:`lpvtool.lmi.pdlf.solve` is a proof over Bernstein coefficients of the
vertex data; this check evaluates its condition, (S), (LQ) or (L2) with P(θ) and Ṗ, on
the true closed loop A(θ) − B(θ)K(θ) at every grid point and every vertex of the rate
box (or any given rates).  A certified result that fails here beyond rounding is a bug.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lpvtool.lmi.families import Family
from lpvtool.lmi.families.ops import Magnitude, MagnitudeArith
from lpvtool.lmi.pdlf.types import PdlfResult
from lpvtool.numerics.arrays import scaled_top_eigenvalues
from lpvtool.plant.model import LPVModel

__all__ = ["PdlfGridCheck", "check_pdlf_on_grid", "pdlf_lmi_on_points"]


@dataclass(frozen=True)
class PdlfGridCheck:
    """A PDLF certificate's LMI on the true closed loop at grid points × rate vertices.

    ``worst_scaled`` is the largest eigenvalue after an exact power-of-two diagonal
    scaling, ``bound`` the rounding allowance there; ``at`` and ``rate`` locate it.
    """

    passed: bool
    points: int
    rate_vertices: int
    worst_scaled: float
    bound: float
    at: dict[str, float]
    rate: dict[str, float]

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "passed": self.passed,
            "points": self.points,
            "rate_vertices": self.rate_vertices,
            "worst_scaled_eigenvalue": self.worst_scaled,
            "rounding_bound": self.bound,
            "at": self.at,
            "rate": self.rate,
        }


def pdlf_lmi_on_points(
    family: Family,
    A: np.ndarray,
    Bw: np.ndarray,
    C: np.ndarray,
    Dw: np.ndarray,
    P: np.ndarray,
    Pdot: np.ndarray,
    *,
    Pi: np.ndarray | None = None,
    gamma: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The condition (S), (LQ) or (L2) at many points, and entrywise magnitudes, (M, k, k)."""
    PA = P @ A
    F11 = PA + np.swapaxes(PA, 1, 2) + Pdot
    aPA = np.abs(P) @ np.abs(A)
    M11 = aPA + np.swapaxes(aPA, 1, 2) + np.abs(Pdot)
    m_pts = A.shape[0]

    def eye(size: int, weight: float | None) -> Magnitude:
        block = -np.eye(size) if weight is None else -weight * np.eye(size)
        F = np.broadcast_to(block, (m_pts, size, size))
        return Magnitude(F, np.abs(F))

    X12 = W = D = None
    g2 = None
    if family.has_gamma:
        assert gamma is not None
        X12 = Magnitude(P @ Bw, np.abs(P) @ np.abs(Bw))
        W = Magnitude(C, np.abs(C))
        D = Magnitude(Dw, np.abs(Dw))
        g2 = gamma**2
    F, Mg = family.tail(MagnitudeArith(eye), Magnitude(F11, M11), X12, W, D, Pi=Pi, g=g2)
    return F, Mg


def check_pdlf_on_grid(
    model: LPVModel,
    theta: np.ndarray,
    closed_loop: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    result: PdlfResult,
    *,
    Pi: np.ndarray | None = None,
    rates: np.ndarray | None = None,
) -> PdlfGridCheck:
    """Evaluate a certified PDLF on the true closed loop (A_cl, B_w, C_cl, D_w) at ``theta``.

    ``theta`` (M, q) and the closed loop at those points are what
    :func:`lpvtool.analysis.grid.grid_data` gives; ``rates`` (R, q) default to the vertices of the
    result's rate box.  A certified result that fails here beyond rounding is a bug.
    """
    if result.P is None:
        raise ValueError("the result holds no P(θ)")
    A, Bw, C, Dw = closed_loop
    rv = rates if rates is not None else result.rates.vertices(result.P.depends)
    P = result.P.at(theta)
    value = result.gamma if result.family.has_gamma else None
    n = A.shape[1]
    Pi = np.eye(n) if Pi is None else Pi
    worst_key, worst, bound_at, where, rate_at = -np.inf, -np.inf, 0.0, 0, 0
    passed = True
    for r, rate in enumerate(rv):
        Pdot = result.P.rate_term(theta, np.broadcast_to(rate, theta.shape))
        F, Mg = pdlf_lmi_on_points(result.family, A, Bw, C, Dw, P, Pdot, Pi=Pi, gamma=value)
        _, lam, bound = scaled_top_eigenvalues(F, Mg, terms=8)
        passed = passed and bool(np.all(lam < bound))
        i = int(np.argmax(lam - bound))
        if lam[i] - bound[i] > worst_key:
            worst_key, worst, bound_at, where, rate_at = lam[i] - bound[i], lam[i], bound[i], i, r
    names = model.parameter_names
    return PdlfGridCheck(
        passed,
        int(theta.shape[0]),
        int(len(rv)),
        float(worst),
        float(bound_at),
        {n_: float(v) for n_, v in zip(names, theta[where], strict=True)},
        {n_: float(v) for n_, v in zip(names, rv[rate_at], strict=True)},
    )
