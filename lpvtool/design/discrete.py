"""Vertex design on a discrete-time plant x[k+1] = A x[k] + B u[k]: dlqr and the Schur checks.

``method: lqr`` on a discrete plant is the discrete LQR: K = (R + BᵀPB)⁻¹BᵀPA with P the
stabilising solution of the DARE AᵀPA − P − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q = 0
(``scipy.linalg.solve_discrete_are``), minimising Σ_k x[k]ᵀQx[k] + u[k]ᵀRu[k] with the
spec's own Q and R. The stabilising solution exists iff (A, B) is stabilisable (every mode
with |λ| ≥ 1 reachable, PBH) and no mode on the unit circle is unobservable from Q^{1/2}
(R ≻ 0); both are checked first, and ρ(A − BK) < 1 after.

**As Ts → 0.** The continuous cost ∫ xᵀQx + uᵀRu dt is Σ_k (x[k]ᵀQx[k] + u[k]ᵀRu[k])·Ts to
first order, i.e. dlqr with the weights Q·Ts and R·Ts on A_d = I + A·Ts, B_d = B·Ts. Scaling
both weights by one c > 0 scales P by c and leaves K unchanged, so dlqr with the spec's
unscaled Q and R gives the same K, and K → the continuous LQR gain as Ts → 0 (the DARE
divided by Ts tends to the CARE); P·Ts → the CARE's P. ``tests/unit/test_discrete_front.py``
checks both limits.

**The exact sampled-data cost** (:func:`sampled_lq_weights`). With u held on [kTs, (k+1)Ts)
the continuous cost ∫ xᵀQx + uᵀRu dt is exactly Σ_k [x_k; u_k]ᵀ [[Q_d, N], [Nᵀ, R_d]] [x_k; u_k]
with the weights of Van Loan (1978): for F = [[A, B], [0, 0]] and W = diag(Q, R),
exp([[−Fᵀ, W], [0, F]] Ts) = [[·, G], [0, Φ]], Φ = exp(F Ts) = [[A_d, B_d], [0, I]] and
[[Q_d, N], [Nᵀ, R_d]] = Φᵀ G. dlqr on (A_d, B_d) with these weights and the cross term N is
the optimal sampled-data controller for the continuous cost; Q_d/Ts → Q, R_d/Ts → R and
N/Ts → 0, so its gain too tends to the continuous LQR gain. ``method: lqr`` keeps the spec's
own Q and R (the issue's dlqr); on the buck at Ts = 1e-5 s the two gains differ by about
1e-4 relative (docs/simulation.md, "Sampled data").

Pole placement is the same algebra in both domains (eig(A − BK) = the poles,
:func:`lpvtool.design.place.place_gain`); a discrete plant's poles must lie inside the unit
disc, which the spec's loader checks where they are written.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg

from lpvtool.design.checks import (
    Mode,
    check_plant,
    describe_modes,
    fmt_poles,
    is_zero_b,
    pbh_failures,
    sorted_poles,
    zero_b_text,
)
from lpvtool.design.results import DEFAULT_OPTIONS, DesignOptions, GainResult
from lpvtool.errors import DesignError, SolverError

__all__ = ["dlqr_gain", "is_schur", "not_schur_text", "sampled_lq_weights", "schur_margin"]


def schur_margin(M: np.ndarray, options: DesignOptions) -> float:
    """The margin ρ(M) must stay below 1 by: the Hurwitz tolerances on the scale max(1, ‖M‖₂)."""
    return min(options.hurwitz_rtol * max(1.0, float(np.linalg.norm(M, 2))), options.hurwitz_atol)


def is_schur(M: np.ndarray, options: DesignOptions = DEFAULT_OPTIONS) -> bool:
    """Whether ρ(M) < 1 − :func:`schur_margin` (M is Schur stable), in float64."""
    if M.shape[0] == 0:
        return True
    return float(np.max(np.abs(np.linalg.eigvals(M)))) < 1.0 - schur_margin(M, options)


def not_schur_text(M: np.ndarray, options: DesignOptions = DEFAULT_OPTIONS) -> str:
    """Why M is not called Schur: its spectral radius against the deciding margin."""
    rho = float(np.max(np.abs(np.linalg.eigvals(M))))
    return f"spectral radius ρ = {rho:.6g} is not below 1 − {schur_margin(M, options):.2g}"


def _psd_sqrt(Q: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(Q)
    return (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T


def _outside(modes: list[Mode], margin: float) -> list[Mode]:
    return [m for m in modes if abs(m.eigenvalue) >= 1.0 - margin]


def _on_circle(modes: list[Mode], margin: float) -> list[Mode]:
    return [m for m in modes if abs(abs(m.eigenvalue) - 1.0) <= margin]


def sampled_lq_weights(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, sample_time: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A_d, B_d, Q_d, R_d, N): the zoh plant and the exact sampled-data weights of ∫ xᵀQx + uᵀRu.

    Van Loan's block exponential (module note); Q_d and R_d are symmetrised.
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n, m = B.shape
    F = np.zeros((n + m, n + m))
    F[:n, :n], F[:n, n:] = A, B
    W = np.zeros((n + m, n + m))
    W[:n, :n], W[n:, n:] = Q, R
    big = np.zeros((2 * (n + m), 2 * (n + m)))
    big[: n + m, : n + m], big[: n + m, n + m :], big[n + m :, n + m :] = -F.T, W, F
    E = scipy.linalg.expm(big * float(sample_time))
    Phi = E[n + m :, n + m :]
    Wd = Phi.T @ E[: n + m, n + m :]
    Wd = (Wd + Wd.T) / 2
    return Phi[:n, :n], Phi[:n, n:], Wd[:n, :n], Wd[n:, n:], Wd[:n, n:]


def dlqr_gain(
    A: np.ndarray,
    B: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray,
    *,
    label: str,
    options: DesignOptions = DEFAULT_OPTIONS,
    N: np.ndarray | None = None,
) -> GainResult:
    """Discrete LQR gain K = (R + BᵀPB)⁻¹BᵀPA of one LTI system, P the stabilising DARE solution.

    With the cross weight ``N`` (cost Σ xᵀQx + 2xᵀNu + uᵀRu, e.g. the exact sampled-data
    weights of :func:`sampled_lq_weights`) K = (R + BᵀPB)⁻¹(BᵀPA + Nᵀ); the checks then apply
    to the equivalent problem without cross term, A − BR⁻¹Nᵀ and Q − NR⁻¹Nᵀ.

    ``Q`` ⪰ 0 and ``R`` ≻ 0 are already checked (:func:`lpvtool.design.lqr.lqr_gain` calls this
    for a discrete plant). Raises :class:`DesignError` for an unstabilisable (A, B) or a mode on
    the unit circle that Q does not see, and :class:`SolverError` when the DARE solver fails or
    its gain is not Schur stabilising.
    """
    A, B = check_plant(A, B, label)
    n, m = B.shape
    if N is not None:
        N = np.asarray(N, dtype=float).reshape(n, m)
        if np.any(N):
            return _dlqr_cross(A, B, Q, R, N, label=label, options=options)
    margin = schur_margin(A, options)
    if is_zero_b(A, B, options):
        eig_a = sorted_poles(np.linalg.eigvals(A))
        if not is_schur(A, options):
            raise DesignError(
                f"{label}: B_i = 0 ({zero_b_text(A, B, options)}), so no input acts on the "
                f"plant, and A_i is not Schur stable (eigenvalues {fmt_poles(eig_a)}; "
                f"{not_schur_text(A, options)}): no gain can stabilise this vertex. Try another "
                "parameter range that excludes it, or a model where u acts here."
            )
        P = scipy.linalg.solve_discrete_lyapunov(A.T, Q)
        return GainResult(
            K=np.zeros((m, n)),
            P=(P + P.T) / 2,
            poles_requested=None,
            poles_achieved=eig_a,
            note=f"{label}: B_i = 0 and A_i is Schur stable: K_i = 0 (P_i solves "
            "A_iᵀPA_i − P + Q = 0)",
        )
    # every mode is PBH-tested (select="all"); which count is decided by |λ| here
    unreachable = _outside(pbh_failures(A, B, dual=False, select="all", options=options), margin)
    if unreachable:
        raise DesignError(
            f"{label}: (A, B) is not stabilisable: "
            f"{describe_modes(unreachable, 'left eigenvector')} "
            f"{'is' if len(unreachable) == 1 else 'are'} outside the open unit disc and not "
            f"reachable from u (expected rank [A − λI, B] = n = {n} for every |λ| ≥ 1). "
            "Try another parameter range, or give gains for this vertex."
        )
    unseen = _on_circle(
        pbh_failures(A, _psd_sqrt(Q), dual=True, select="all", options=options), margin
    )
    if unseen:
        raise DesignError(
            f"{label}: the DARE has no stabilising solution: "
            f"{describe_modes(unseen, 'eigenvector')} "
            f"{'lies' if len(unseen) == 1 else 'lie'} on the unit circle and "
            f"{'is' if len(unseen) == 1 else 'are'} not seen by Q "
            f"(expected rank [A − λI; Q^(1/2)] = n = {n}). "
            "Try a Q that weights these states, e.g. Q ≻ 0."
        )
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            P = scipy.linalg.solve_discrete_are(A, B, Q, R)
            P = (P + P.T) / 2
            K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SolverError(
            f"{label}: the DARE solver failed: {exc}. Expected a stabilising solution since "
            "(A, B) is stabilisable. Try rescaling the states or inputs, other Q/R weights, "
            "or give gains for this vertex."
        ) from exc
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(K))):
        raise SolverError(
            f"{label}: the DARE solver returned a non-finite P or K. Try rescaling the "
            "states or inputs, or other Q/R weights."
        )
    A_cl = A - B @ K
    poles = sorted_poles(np.linalg.eigvals(A_cl))
    if not is_schur(A_cl, options):
        raise SolverError(
            f"{label}: the DARE solution is not stabilising: expected A − BK Schur stable, "
            f"found the poles {fmt_poles(poles)} ({not_schur_text(A_cl, options)}). Try "
            "rescaling the states or inputs, other Q/R weights, or give gains for this vertex."
        )
    return GainResult(K=K, P=P, poles_requested=None, poles_achieved=poles, note=None)


def _dlqr_cross(
    A: np.ndarray,
    B: np.ndarray,
    Q: np.ndarray,
    R: np.ndarray,
    N: np.ndarray,
    *,
    label: str,
    options: DesignOptions,
) -> GainResult:
    """The DARE with a cross term: u = v − R⁻¹Nᵀx removes it (Q − NR⁻¹Nᵀ ⪰ 0 is required)."""
    R_inv_Nt = np.linalg.solve(R, N.T)
    Q0 = Q - N @ R_inv_Nt
    Q0 = (Q0 + Q0.T) / 2
    if float(np.min(np.linalg.eigvalsh(Q0))) < -1e-12 * max(1.0, float(np.linalg.norm(Q, 2))):
        raise DesignError(
            f"{label}: expected [[Q, N], [Nᵀ, R]] ⪰ 0, found Q − NR⁻¹Nᵀ indefinite. Try other "
            "weights."
        )
    g = dlqr_gain(A - B @ R_inv_Nt, B, Q0, R, label=label, options=options)
    K = g.K + R_inv_Nt
    poles = sorted_poles(np.linalg.eigvals(A - B @ K))
    return GainResult(K=K, P=g.P, poles_requested=None, poles_achieved=poles, note=g.note)
