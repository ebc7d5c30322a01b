"""LQR at one vertex: K = R⁻¹BᵀP, P the stabilising CARE solution (PBH first, Hurwitz after)."""

from __future__ import annotations

import warnings

import numpy as np
import numpy.typing as npt
import scipy.linalg

from lpvtool.design.checks import (
    check_plant,
    describe_modes,
    fmt_poles,
    is_hurwitz,
    is_zero_b,
    not_hurwitz_text,
    pbh_failures,
    sorted_poles,
    zero_b_text,
)
from lpvtool.design.results import DEFAULT_OPTIONS, DesignOptions, GainResult
from lpvtool.errors import DesignError, SolverError
from lpvtool.numerics.arrays import real_matrix
from lpvtool.plant.time import CONTINUOUS, TimeDomain, require_domain

__all__ = ["lqr_gain"]


_SCALE_BAND = 2.0**40  # plants with ‖[A, B]‖ outside [1/band, band] are solved in scaled time


def _solve_care(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """P and K = R⁻¹BᵀP of the CARE, solved in the time scale τ = ωt when [A, B] is far from 1.

    With Ã = A/ω and B̃ = B/ω (ω a power of two, so exact), the CARE
    ÃᵀP̃ + P̃Ã − P̃B̃R⁻¹B̃ᵀP̃ + Q = 0 is the original one times 1/ω with P̃ = ωP,
    and the gain R⁻¹B̃ᵀP̃ equals K: A = 1e-300·θ, B = 1e-300 is as well posed
    as A = θ, B = 1. Numeric warnings are the solver's own: a failure raises.
    """
    scale = max(float(np.max(np.abs(A), initial=0.0)), float(np.max(np.abs(B), initial=0.0)))
    omega = 1.0
    if scale > 0 and not (1 / _SCALE_BAND <= scale <= _SCALE_BAND):
        omega = float(2.0 ** round(np.log2(scale)))
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)
        P_scaled = scipy.linalg.solve_continuous_are(A / omega, B / omega, Q, R)
        P_scaled = (P_scaled + P_scaled.T) / 2
        K = np.linalg.solve(R, (B / omega).T @ P_scaled)
        P = P_scaled / omega
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(K))):
        raise np.linalg.LinAlgError("the solution is not finite in float64")
    return P, K


def _check_weights(
    Q: npt.ArrayLike, R: npt.ArrayLike, n: int, m: int, label: str
) -> tuple[np.ndarray, np.ndarray]:
    Q_ = real_matrix(Q, "Q", label, error=DesignError)
    R_ = real_matrix(R, "R", label, error=DesignError)
    if Q_.shape != (n, n):
        raise DesignError(f"{label}: expected Q of shape {(n, n)} (n×n), found {Q_.shape}.")
    if R_.shape != (m, m):
        raise DesignError(f"{label}: expected R of shape {(m, m)} (m×m), found {R_.shape}.")
    for name, W in (("Q", Q_), ("R", R_)):
        scale = max(float(np.linalg.norm(W, 2)), np.finfo(np.float64).tiny)
        if float(np.max(np.abs(W - W.T))) > 1e-12 * scale:
            raise DesignError(
                f"{label}: expected {name} to be symmetric, found max |{name} − {name}ᵀ| = "
                f"{float(np.max(np.abs(W - W.T))):.3g}. Try ({name} + {name}ᵀ)/2."
            )
    Q_ = (Q_ + Q_.T) / 2
    R_ = (R_ + R_.T) / 2
    q_min = float(np.min(np.linalg.eigvalsh(Q_)))
    if q_min < -1e-12 * max(float(np.linalg.norm(Q_, 2)), 1.0):
        raise DesignError(
            f"{label}: expected Q ⪰ 0 (positive semidefinite), found the eigenvalue "
            f"{q_min:.6g}. Try a diagonal Q with nonnegative entries."
        )
    r_eig = np.linalg.eigvalsh(R_)
    if float(np.min(r_eig)) <= 1e-12 * float(np.max(np.abs(r_eig))):
        raise DesignError(
            f"{label}: expected R ≻ 0 (positive definite), found the eigenvalues "
            f"{fmt_poles(list(r_eig))}. Try a diagonal R with positive entries."
        )
    return Q_, R_


def _psd_sqrt(Q: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(Q)
    return (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T


# ---------------------------------------------------------------------------
# LQR


def lqr_gain(
    A: np.ndarray,
    B: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray,
    *,
    label: str,
    options: DesignOptions = DEFAULT_OPTIONS,
    domain: TimeDomain = CONTINUOUS,
) -> GainResult:
    """LQR gain K = R⁻¹ Bᵀ P of one LTI system, P the stabilising CARE solution.

    Parameters
    ----------
    A, B
        n×n and n×m real matrices.
    Q, R
        Weights, Q ⪰ 0 (n×n) and R ≻ 0 (m×m), both symmetric.
    label
        Names the system in every message, e.g. ``"vertex 3 (E=0, R=0.1)"``.
    options
        Tolerances of the checks.
    domain
        The system's time domain: continuous (the CARE), or discrete (the DARE,
        :func:`lpvtool.design.discrete.dlqr_gain`, with the same Q and R).

    Returns
    -------
    GainResult
        K, P, the closed-loop poles and, for B = 0, a note.

    Raises
    ------
    DesignError
        If (A, B) is not stabilisable (naming the mode), if a mode on the
        imaginary axis is not seen by Q, if the CARE solver fails, or if the
        gain it returns does not make A − BK Hurwitz.
    UnsupportedDomain
        If ``domain`` is neither continuous nor discrete.
    """
    require_domain(domain, supported=("continuous", "discrete"), what=f"{label}: the LQR design")
    A, B = check_plant(A, B, label)
    n, m = B.shape
    Q, R = _check_weights(Q, R, n, m, label)
    if not domain.is_continuous:
        from lpvtool.design.discrete import dlqr_gain

        return dlqr_gain(A, B, Q, R, label=label, options=options)

    if is_zero_b(A, B, options):
        eig_a = sorted_poles(np.linalg.eigvals(A))
        if not is_hurwitz(A, options):
            raise DesignError(
                f"{label}: B_i = 0 ({zero_b_text(A, B, options)}), so no input acts on the "
                "plant, and A_i is not Hurwitz "
                f"(eigenvalues {fmt_poles(eig_a)}; {not_hurwitz_text(A, options)}): no gain "
                "can stabilise this vertex. "
                "Try another parameter range that excludes it, or a model where u acts here."
            )
        P = scipy.linalg.solve_continuous_lyapunov(A.T, -Q)
        return GainResult(
            K=np.zeros((m, n)),
            P=(P + P.T) / 2,
            poles_requested=None,
            poles_achieved=eig_a,
            note=f"{label}: B_i = 0 and A_i is Hurwitz: K_i = 0 (P_i solves A_iᵀP + PA_i + Q = 0)",
        )

    unreachable = pbh_failures(A, B, dual=False, select="unstable", options=options)
    if unreachable:
        raise DesignError(
            f"{label}: (A, B) is not stabilisable: "
            f"{describe_modes(unreachable, 'left eigenvector')} "
            f"{'is' if len(unreachable) == 1 else 'are'} unstable and not reachable from u "
            f"(expected rank [A − λI, B] = n = {n} for every Re λ ≥ 0). "
            "Try another parameter range, or give gains for this vertex."
        )
    unseen = pbh_failures(A, _psd_sqrt(Q), dual=True, select="axis", options=options)
    if unseen:
        raise DesignError(
            f"{label}: the CARE has no stabilising solution: "
            f"{describe_modes(unseen, 'eigenvector')} "
            f"{'lies' if len(unseen) == 1 else 'lie'} on the imaginary axis and "
            f"{'is' if len(unseen) == 1 else 'are'} not seen by Q "
            f"(expected rank [A − λI; Q^(1/2)] = n = {n}). "
            "Try a Q that weights these states, e.g. Q ≻ 0."
        )

    try:
        P, K = _solve_care(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SolverError(
            f"{label}: the CARE solver failed: {exc}. Expected a stabilising solution "
            "since (A, B) is stabilisable. Try rescaling the states or inputs, other "
            "Q/R weights, or give gains for this vertex."
        ) from exc
    if not np.all(np.isfinite(P)):
        raise SolverError(
            f"{label}: the CARE solver returned a non-finite P. "
            "Try rescaling the states or inputs, or other Q/R weights."
        )
    A_cl = A - B @ K
    poles = sorted_poles(np.linalg.eigvals(A_cl))
    if not is_hurwitz(A_cl, options):
        raise SolverError(
            f"{label}: the CARE solution is not stabilising: expected A − BK Hurwitz, "
            f"found the poles {fmt_poles(poles)} ({not_hurwitz_text(A_cl, options)}). "
            "Try rescaling the states or inputs, other Q/R weights, or give gains for this "
            "vertex."
        )
    return GainResult(K=K, P=P, poles_requested=None, poles_achieved=poles, note=None)
