"""H∞ norm of a continuous-time LTI system, G(s) = C(sI − A)⁻¹B + D, z from w.

The norm is computed with the two-step algorithm of Bruinsma & Steinbuch,
"A fast algorithm to compute the H∞-norm of a transfer function matrix",
Systems & Control Letters 14 (1990) 287–293, which refines the bisection of
Boyd, Balakrishnan & Kabamba (1989) and converges quadratically
(Boyd & Balakrishnan, Systems & Control Letters 15 (1990) 1–7). No frequency
sweep is involved:

1. γ_lb = max(σ_max(D), σ_max(G(0)), σ_max(G(jω_p))), with ω_p running over the
   test frequencies of the poles λ_i of G: |λ_i| and, for complex poles,
   |Im λ_i| (a superset of the single ω_p of the paper's step 1).
2. γ = (1 + 2 rtol) γ_lb. Because γ > σ_max(D), R = γ²I − DᵀD and
   S = γ²I − DDᵀ are positive definite, and γ is a singular value of G(jω) if
   and only if jω is an eigenvalue of the Hamiltonian matrix

       H(γ) = [[ A + BR⁻¹DᵀC,      γ BR⁻¹Bᵀ            ],
               [ −γ CᵀS⁻¹C,        −(A + BR⁻¹DᵀC)ᵀ     ]].

   If H(γ) has no eigenvalue on the imaginary axis, σ_max(G(jω)) < γ for every ω,
   so γ is an upper bound: stop.
3. Otherwise sort the crossing frequencies 0 ≤ ω_1 < … < ω_k (0 prepended),
   evaluate σ_max at the midpoints of consecutive ones (arithmetic, as in the
   paper, and geometric, which helps on wide intervals of stiff systems), set
   γ_lb to the largest value found and go to 2.

Every γ_lb is σ_max(G(jω)) at a frequency we keep, hence certified; the upper
bound is the γ of the last step. The result reports ``norm = (lower + upper)/2``,
whose relative error is at most ``rtol``.

Numerical safeguards (float64):

- Before anything else the realization is balanced (``scipy.linalg.matrix_balance``
  on A), frequency-scaled by ω_s = ρ(A) (s = ω_s s̃: Ã = A/ω_s, B̃ = B/√ω_s,
  C̃ = C/√ω_s) and B̃, C̃ are brought to equal norm by a scalar state scaling. The
  transfer function is unchanged (up to ω = ω_s ω̃), and stiff systems (poles from
  −10 to −2·10⁵) get a Hamiltonian with entries of order one.
- An eigenvalue λ of H is taken as imaginary when
  |Re λ| ≤ IMAG_RTOL · max(1, |λ|) + IMAG_EPS_FACTOR · ε · ‖H‖₁ (scaled units).
  The tolerance is deliberately loose: an extra frequency only adds a midpoint
  (a midpoint of a sub-interval of {ω : σ_max > γ} still lies inside it), while a
  missed crossing could stop the iteration early.
- If H(γ) reports crossings but no midpoint reaches γ, the crossings are
  tangential or spurious to working precision and γ is returned as the upper
  bound.

Stability: the L2 gain of a system with an eigenvalue of A in the closed right
half plane is unbounded (a hidden unstable mode included), so such a system
gets ``norm = inf`` and ``stable = False``; A is taken as Hurwitz when
max Re λ(A) < −STABILITY_RTOL · ρ(A).

Time domain: every entry point takes ``sample_time`` as python-control's ``dt`` does:
None for continuous time (the norm on the imaginary axis), or Ts > 0 seconds for a
discrete-time system G(z) = C(zI − A)⁻¹B + D, whose norm is sup_φ σ_max(G(e^{jφ})) on
the unit circle. The discrete norm is reduced to a continuous one by the bilinear
(Cayley) map z = (1 + s)/(1 − s), which takes the imaginary axis onto the unit circle
(s = jν ↦ z = e^{jφ}, φ = 2 arctan ν, ν = ∞ ↦ z = −1) and the open left half plane onto
the open unit disc. With M = (A + I)⁻¹ (A has no eigenvalue −1 when it is Schur),

    A_c = M(A − I),  B_c = √2 M B,  C_c = √2 C M,  D_c = D − C M B

is a realization of G_c(s) = G((1 + s)/(1 − s)), so ‖G‖∞ (unit circle) = ‖G_c‖∞ (imaginary
axis), A is Schur iff A_c is Hurwitz, and the same two-step iteration runs on it. Every
lower bound is then re-evaluated as σ_max(G(e^{jωTs})) on the original realization at the
kept frequency ω = φ/Ts ∈ [0, π/Ts] rad/s (an attained value, as in continuous time); the
upper bound is the iteration's stopping γ. A discrete system is called stable when
ρ(A) < 1 − STABILITY_RTOL·max(1, ‖A‖); otherwise ``norm = inf``. See docs/numerics.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.linalg

from lpvtool.errors import ModelError, SolverError
from lpvtool.numerics.arrays import real_matrix

__all__ = [
    "IMAG_EPS_FACTOR",
    "IMAG_RTOL",
    "STABILITY_RTOL",
    "HinfResult",
    "hinf_norm",
    "hinf_norm_batch",
    "hinf_max_over",
    "sigma_max",
]

#: A is Hurwitz when max Re λ(A) < −STABILITY_RTOL · ρ(A).
STABILITY_RTOL = 1e-10
#: Relative part of the tolerance on Re λ(H) for "λ is on the imaginary axis".
IMAG_RTOL = 1e-6
#: Multiple of ε‖H‖₁ (backward error of the eigenvalues) added to that tolerance.
IMAG_EPS_FACTOR = 1e3

_EPS = float(np.finfo(np.float64).eps)

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class HinfResult:
    """‖G‖∞ with its certified bracket.

    Attributes
    ----------
    norm
        ‖G‖∞, the midpoint of ``[lower, upper]`` (``inf`` when A is not Hurwitz).
    peak_frequency
        ω (rad/s) with σ_max(G(jω)) = ``lower``: 0.0 for DC, ``inf`` for ω → ∞
        (the peak is σ_max(D)), ``nan`` when A is not Hurwitz.
    lower
        Certified lower bound σ_max(G(j·peak_frequency)).
    upper
        Upper bound from the stopping rule: H(upper) has no imaginary eigenvalue.
        ``lower ≤ norm ≤ upper`` and ``upper ≤ (1 + 2 rtol) lower`` (except when G
        vanishes at every test frequency: then ``lower = 0`` and ``upper`` is a tiny
        probe, ε‖B̃‖‖C̃‖ in scaled units).
    iterations
        Number of Hamiltonian eigenvalue problems solved.
    stable
        Whether A is Hurwitz.
    """

    norm: float
    peak_frequency: float
    lower: float
    upper: float
    iterations: int
    stable: bool

    def __post_init__(self) -> None:
        if self.iterations < 0:
            raise ValueError(
                f"HinfResult.iterations: expected a count ≥ 0, found {self.iterations}."
            )
        if not self.stable:
            if not math.isinf(self.norm):
                raise ValueError(
                    f"HinfResult.norm: expected inf for a system whose A is not Hurwitz, "
                    f"found {self.norm}."
                )
            return
        if not (0.0 <= self.lower <= self.norm <= self.upper < math.inf):
            raise ValueError(
                "HinfResult: expected 0 ≤ lower ≤ norm ≤ upper < inf for a stable system, "
                f"found lower={self.lower}, norm={self.norm}, upper={self.upper}."
            )
        if not self.peak_frequency >= 0.0:
            raise ValueError(
                f"HinfResult.peak_frequency: expected ω ≥ 0 (or inf) for a stable system, "
                f"found {self.peak_frequency}."
            )


# --- input checks -----------------------------------------------------------------------


def _as_matrix(name: str, value: npt.ArrayLike, where: str) -> FloatArray:
    return real_matrix(value, name, where, error=ModelError)


def _check_system(
    A: npt.ArrayLike, B: npt.ArrayLike, C: npt.ArrayLike, D: npt.ArrayLike, where: str
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    A_ = _as_matrix("A", A, where)
    B_ = _as_matrix("B", B, where)
    C_ = _as_matrix("C", C, where)
    D_ = _as_matrix("D", D, where)
    n = A_.shape[0]
    if A_.shape != (n, n) or n == 0:
        raise ModelError(f"{where}: expected A square n×n with n ≥ 1, found shape {A_.shape}.")
    if B_.shape[0] != n or B_.shape[1] == 0:
        raise ModelError(
            f"{where}: expected B of shape ({n}, m), m ≥ 1 (A is {n}×{n}), found {B_.shape}."
        )
    if C_.shape[1] != n or C_.shape[0] == 0:
        raise ModelError(
            f"{where}: expected C of shape (p, {n}), p ≥ 1 (A is {n}×{n}), found {C_.shape}."
        )
    if D_.shape != (C_.shape[0], B_.shape[1]):
        raise ModelError(
            f"{where}: expected D of shape {(C_.shape[0], B_.shape[1])} (rows of C × columns "
            f"of B), found {D_.shape}."
        )
    return A_, B_, C_, D_


# --- frequency response -----------------------------------------------------------------


def _sigma_max_at(
    A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray, omegas: FloatArray
) -> FloatArray:
    """σ_max(G(jω)) for a 1-D array of ω (inf allowed, a pole at jω gives inf)."""
    out = np.empty(omegas.shape, dtype=np.float64)
    at_infinity = np.isinf(omegas)
    if at_infinity.any():
        out[at_infinity] = np.linalg.norm(D, 2)
    finite = ~at_infinity
    w = omegas[finite]
    if w.size == 0:
        return out
    n, m = B.shape
    resolvent = 1j * w[:, None, None] * np.eye(n) - A
    rhs = np.broadcast_to(B.astype(np.complex128), (w.size, n, m))
    try:
        X = np.linalg.solve(resolvent, rhs)
        values = np.linalg.svd(C @ X + D, compute_uv=False)[:, 0]
    except np.linalg.LinAlgError:
        values = np.empty(w.size, dtype=np.float64)
        for k in range(w.size):
            try:
                Xk = np.linalg.solve(resolvent[k], rhs[k])
            except np.linalg.LinAlgError:
                values[k] = math.inf
                continue
            values[k] = np.linalg.svd(C @ Xk + D, compute_uv=False)[0]
    out[finite] = values
    return out


def sigma_max(
    A: npt.ArrayLike,
    B: npt.ArrayLike,
    C: npt.ArrayLike,
    D: npt.ArrayLike,
    omegas: npt.ArrayLike,
    *,
    sample_time: float | None = None,
) -> FloatArray:
    """Largest singular value of G(jω) = C(jωI − A)⁻¹B + D at many frequencies.

    Parameters
    ----------
    A, B, C, D
        Realization, shapes (n, n), (n, m), (p, n), (p, m).
    omegas
        Frequencies ω in rad/s, any shape; ``inf`` gives σ_max(D).
    sample_time
        None: continuous time, G(jω); Ts > 0: discrete time, G(e^{jωTs}) (ω in rad/s;
        ``inf`` is then refused).

    Returns
    -------
    numpy.ndarray
        σ_max(G(jω)), same shape as ``omegas``; ``inf`` where jω (e^{jωTs}) is an
        eigenvalue of A (to working precision).

    Notes
    -----
    One batched solve of (jωI − A)X = B over all ω, after balancing A (a similarity,
    so G is unchanged), then one batched SVD.
    """
    Ts = _sample_time(sample_time, "sigma_max")
    A_, B_, C_, D_ = _check_system(A, B, C, D, "sigma_max")
    w = np.asarray(omegas, dtype=np.float64)
    if np.any(np.isnan(w)):
        raise ModelError("sigma_max: expected real frequencies ω, found nan.")
    if Ts is not None:
        if np.any(np.isinf(w)):
            raise ModelError("sigma_max: a discrete-time system has no frequency ω = inf.")
        return _sigma_max_unit_circle(A_, B_, C_, D_, w.ravel() * Ts).reshape(w.shape)
    Ab, Bb, Cb = _balance(A_, B_, C_)
    return _sigma_max_at(Ab, Bb, Cb, D_, w.ravel()).reshape(w.shape)


def _sigma_max_unit_circle(
    A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray, phis: FloatArray
) -> FloatArray:
    """σ_max(G(e^{jφ})) of G(z) = C(zI − A)⁻¹B + D for a 1-D array of angles φ."""
    Ab, Bb, Cb = _balance(A, B, C)
    n, m = Bb.shape
    z = np.exp(1j * phis)
    resolvent = z[:, None, None] * np.eye(n) - Ab
    rhs = np.broadcast_to(Bb.astype(np.complex128), (z.size, n, m))
    out = np.empty(z.size, dtype=np.float64)
    for k in range(z.size):
        try:
            X = np.linalg.solve(resolvent[k], rhs[k])
        except np.linalg.LinAlgError:
            out[k] = math.inf
            continue
        out[k] = np.linalg.svd(Cb @ X + D, compute_uv=False)[0]
    return out


# --- conditioning -----------------------------------------------------------------------


def _balance(A: FloatArray, B: FloatArray, C: FloatArray) -> tuple[FloatArray, ...]:
    """Diagonal similarity T⁻¹AT, T⁻¹B, CT that balances A (Parlett–Reinsch)."""
    Ab, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    return Ab, B / scale[:, None], C * scale[None, :]


def _scaled_realization(
    A: FloatArray, B: FloatArray, C: FloatArray, rho: float
) -> tuple[FloatArray, FloatArray, FloatArray, float]:
    """Balanced, frequency-scaled realization (Ã, B̃, C̃) and ω_s, with G̃(s̃) = G(ω_s s̃)."""
    Ab, Bb, Cb = _balance(A, B, C)
    omega_s = rho if rho > 0.0 else 1.0
    root = math.sqrt(omega_s)
    As, Bs, Cs = Ab / omega_s, Bb / root, Cb / root
    nb, nc = float(np.linalg.norm(Bs)), float(np.linalg.norm(Cs))
    if nb > 0.0 and nc > 0.0:
        c = math.sqrt(nb / nc)
        Bs, Cs = Bs / c, Cs * c
    return As, Bs, Cs, omega_s


# --- the Hamiltonian step ---------------------------------------------------------------


def _hamiltonian(
    A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray, gamma: float
) -> FloatArray:
    """H(γ) of the module docstring; requires γ > σ_max(D)."""
    m, p = B.shape[1], C.shape[0]
    g2 = gamma * gamma
    R = g2 * np.eye(m) - D.T @ D
    S = g2 * np.eye(p) - D @ D.T
    RinvBt = np.linalg.solve(R, B.T)
    F = A + B @ np.linalg.solve(R, D.T @ C)
    top = np.hstack([F, gamma * (B @ RinvBt)])
    bottom = np.hstack([-gamma * (C.T @ np.linalg.solve(S, C)), -F.T])
    return np.vstack([top, bottom])


def _crossing_frequencies(
    A: FloatArray,
    B: FloatArray,
    C: FloatArray,
    D: FloatArray,
    gamma: float,
    imag_rtol: float = IMAG_RTOL,
) -> FloatArray:
    """Sorted ω ≥ 0 at which γ is a singular value of G(jω): imaginary eigenvalues of H(γ)."""
    H = _hamiltonian(A, B, C, D, gamma)
    lam = scipy.linalg.eigvals(H, overwrite_a=True, check_finite=False)
    if not np.all(np.isfinite(lam)):
        raise SolverError(
            f"hinf_norm: expected finite eigenvalues of the Hamiltonian H(γ) at γ = {gamma:.6g}, "
            "found inf or nan; try a looser rtol or check the realization's scaling."
        )
    hnorm = float(np.linalg.norm(H, 1))
    tol = imag_rtol * np.maximum(1.0, np.abs(lam)) + IMAG_EPS_FACTOR * _EPS * hnorm
    on_axis = np.abs(lam.real) <= tol
    return np.unique(np.abs(lam.imag[on_axis]))


def _midpoints(crossings: FloatArray) -> FloatArray:
    """Arithmetic and geometric midpoints of consecutive points of {0} ∪ crossings."""
    points = np.unique(np.concatenate([[0.0], crossings]))
    lo, hi = points[:-1], points[1:]
    arithmetic = 0.5 * (lo + hi)
    geometric = np.sqrt(lo[lo > 0.0] * hi[lo > 0.0])
    return np.concatenate([arithmetic, geometric])


# --- public entry points ----------------------------------------------------------------


def _sample_time(sample_time: float | None, where: str) -> float | None:
    """The checked sample time: None (continuous) or a finite Ts > 0."""
    if sample_time is None:
        return None
    Ts = float(sample_time)
    if not (math.isfinite(Ts) and Ts > 0):
        raise ModelError(f"{where}: expected a sample time Ts > 0 (or None), found {Ts!r}.")
    return Ts


def _cayley(
    A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """G_c(s) = G((1 + s)/(1 − s)) of the module docstring; stacks (…, n, n) too."""
    n = A.shape[-1]
    eye = np.eye(n)
    MB = np.linalg.solve(A + eye, B)
    MA = np.linalg.solve(A + eye, A - eye)
    CM = np.swapaxes(np.linalg.solve(np.swapaxes(A + eye, -1, -2), np.swapaxes(C, -1, -2)), -1, -2)
    root = math.sqrt(2.0)
    out = (MA, root * MB, root * CM, D - C @ MB)
    return tuple(np.asarray(M, dtype=np.float64) for M in out)  # type: ignore[return-value]


def _discrete_unstable(A: FloatArray, stability_rtol: float) -> bool:
    """ρ(A) ≥ 1 − stability_rtol: not taken as Schur stable."""
    return float(np.max(np.abs(scipy.linalg.eigvals(A)))) >= 1.0 - stability_rtol


_UNSTABLE = HinfResult(
    norm=math.inf,
    peak_frequency=math.nan,
    lower=math.inf,
    upper=math.inf,
    iterations=0,
    stable=False,
)


def _hinf_discrete(
    A: FloatArray,
    B: FloatArray,
    C: FloatArray,
    D: FloatArray,
    Ts: float,
    rtol: float,
    max_iterations: int,
    stability_rtol: float,
    imag_rtol: float,
) -> HinfResult:
    """‖G‖∞ on the unit circle through the Cayley map (module docstring); ω in rad/s."""
    if _discrete_unstable(A, stability_rtol):
        return _UNSTABLE
    with np.errstate(all="ignore"):
        Ac, Bc, Cc, Dc = _cayley(A, B, C, D)
    if not all(np.all(np.isfinite(M)) for M in (Ac, Bc, Cc, Dc)):
        return _UNSTABLE  # A + I singular to working precision: an eigenvalue at −1
    r = _hinf_continuous(Ac, Bc, Cc, Dc, rtol, max_iterations, stability_rtol, imag_rtol)
    if not r.stable:
        return _UNSTABLE
    phi = math.pi if math.isinf(r.peak_frequency) else 2.0 * math.atan(r.peak_frequency)
    attained = float(_sigma_max_unit_circle(A, B, C, D, np.array([phi]))[0])
    lower = attained if math.isfinite(attained) else r.lower
    upper = max(r.upper, lower)
    return HinfResult(
        norm=min(max(0.5 * (lower + upper), lower), upper),
        peak_frequency=phi / Ts,
        lower=lower,
        upper=upper,
        iterations=r.iterations,
        stable=True,
    )


def _check_options(rtol: float, max_iterations: int, where: str) -> None:
    if not (0.0 < rtol < 1.0):
        raise ModelError(f"{where}: expected 0 < rtol < 1, found rtol={rtol}.")
    if max_iterations < 1:
        raise ModelError(
            f"{where}: expected max_iterations ≥ 1, found max_iterations={max_iterations}."
        )


def hinf_norm(
    A: npt.ArrayLike,
    B: npt.ArrayLike,
    C: npt.ArrayLike,
    D: npt.ArrayLike,
    *,
    rtol: float = 1e-8,
    max_iterations: int = 100,
    stability_rtol: float = STABILITY_RTOL,
    imag_rtol: float = IMAG_RTOL,
    sample_time: float | None = None,
) -> HinfResult:
    """‖G‖∞ of G(s) = C(sI − A)⁻¹B + D by the Bruinsma–Steinbuch two-step algorithm.

    Parameters
    ----------
    A, B, C, D
        Realization, shapes (n, n), (n, m), (p, n), (p, m) with n, m, p ≥ 1.
    rtol
        Relative width of the final bracket: ``upper = (1 + 2 rtol) lower``.
        Below about 1e-13 rounding dominates.
    max_iterations
        Bound on the number of Hamiltonian eigenvalue problems.
    stability_rtol
        A is Hurwitz when max Re λ(A) < −stability_rtol · ρ(A) (default
        :data:`STABILITY_RTOL`).
    imag_rtol
        Relative part of the tolerance for "λ(H) is on the imaginary axis"
        (default :data:`IMAG_RTOL`).
    sample_time
        The time domain: None for continuous time (the imaginary axis); Ts > 0 for a
        discrete-time system, whose norm is taken on the unit circle (module docstring)
        and whose ``peak_frequency`` is ω in [0, π/Ts] rad/s, z = e^{jωTs}.

    Returns
    -------
    HinfResult
        ``norm = inf`` and ``stable = False`` when A is not Hurwitz (not Schur for a
        discrete system; no exception).

    Raises
    ------
    ModelError
        Malformed matrices or options.
    SolverError
        The iteration did not stop within ``max_iterations`` (numerical trouble).

    Notes
    -----
    See the module docstring for the algorithm, its scaling and its tolerances.
    """
    Ts = _sample_time(sample_time, "hinf_norm")
    A_, B_, C_, D_ = _check_system(A, B, C, D, "hinf_norm")
    _check_options(rtol, max_iterations, "hinf_norm")
    tolerances = (rtol, max_iterations, stability_rtol, imag_rtol)
    if Ts is not None:
        return _hinf_discrete(A_, B_, C_, D_, Ts, *tolerances)
    return _hinf_continuous(A_, B_, C_, D_, *tolerances)


def _hinf_continuous(
    A_: FloatArray,
    B_: FloatArray,
    C_: FloatArray,
    D_: FloatArray,
    rtol: float,
    max_iterations: int,
    stability_rtol: float,
    imag_rtol: float,
) -> HinfResult:
    """The two-step iteration of the module docstring on a checked continuous realization."""
    poles = scipy.linalg.eigvals(A_)
    rho = float(np.max(np.abs(poles)))
    if float(np.max(poles.real)) >= -stability_rtol * rho:
        return HinfResult(
            norm=math.inf,
            peak_frequency=math.nan,
            lower=math.inf,
            upper=math.inf,
            iterations=0,
            stable=False,
        )

    As, Bs, Cs, omega_s = _scaled_realization(A_, B_, C_, rho)
    scaled_poles = poles / omega_s

    # Step 1: DC, the pole test frequencies, ω → ∞ (ties go to the earliest).
    candidates = np.concatenate(
        [
            [0.0],
            np.abs(scaled_poles),
            np.abs(scaled_poles.imag[scaled_poles.imag > 0.0]),
            [math.inf],
        ]
    )
    values = _sigma_max_at(As, Bs, Cs, D_, candidates)
    best = int(np.argmax(values))
    gamma_lb, omega_lb = float(values[best]), float(candidates[best])
    # γ must be positive for R, S ≻ 0; G vanishing at every test frequency gets a tiny probe.
    gamma_floor = _EPS * float(np.linalg.norm(Bs, 2) * np.linalg.norm(Cs, 2))
    if gamma_lb == 0.0 and gamma_floor == 0.0:
        return HinfResult(
            norm=0.0, peak_frequency=0.0, lower=0.0, upper=0.0, iterations=0, stable=True
        )

    for iteration in range(1, max_iterations + 1):
        gamma = max((1.0 + 2.0 * rtol) * gamma_lb, gamma_floor)
        crossings = _crossing_frequencies(As, Bs, Cs, D_, gamma, imag_rtol)
        found = False
        mids = _midpoints(crossings)
        if mids.size:
            mid_values = _sigma_max_at(As, Bs, Cs, D_, mids)
            k = int(np.argmax(mid_values))
            if mid_values[k] > gamma_lb:
                gamma_lb, omega_lb = float(mid_values[k]), float(mids[k])
            found = bool(mid_values[k] > gamma)
        if not found:
            # No imaginary eigenvalue, or crossings with no interval above γ: γ bounds σ_max.
            lower = gamma_lb
            upper = max(gamma, lower)
            return HinfResult(
                norm=min(max(0.5 * (lower + upper), lower), upper),
                peak_frequency=omega_lb * omega_s,
                lower=lower,
                upper=upper,
                iterations=iteration,
                stable=True,
            )

    raise SolverError(
        f"hinf_norm: expected the two-step iteration to stop within max_iterations="
        f"{max_iterations}, found H(γ) still crossing the imaginary axis at "
        f"γ_lb = {gamma_lb:.12g} (ω = {omega_lb * omega_s:.6g} rad/s); try a larger "
        "max_iterations or a looser rtol."
    )


def _stack(name: str, value: npt.ArrayLike, count: int) -> FloatArray:
    M = np.asarray(value, dtype=np.float64)
    if M.ndim == 2:
        return np.broadcast_to(M, (count, *M.shape))
    if M.ndim != 3 or M.shape[0] != count:
        raise ModelError(
            f"hinf_norm_batch: expected {name} of shape ({count}, ·, ·) or one 2-D matrix "
            f"shared by all {count} systems, found shape {M.shape}."
        )
    return M


def hinf_norm_batch(
    A: npt.ArrayLike,
    B: npt.ArrayLike,
    C: npt.ArrayLike,
    D: npt.ArrayLike,
    *,
    rtol: float = 1e-8,
    max_iterations: int = 100,
    sample_time: float | None = None,
) -> list[HinfResult]:
    """:func:`hinf_norm` of each system of a stack, e.g. frozen-parameter vertices.

    Parameters
    ----------
    A
        Stack of shape (M, n, n).
    B, C, D
        Stacks with leading dimension M, or single 2-D matrices shared by all systems.
    rtol, max_iterations, sample_time
        As in :func:`hinf_norm`.

    Returns
    -------
    list of HinfResult
        One per system, in stack order.
    """
    _sample_time(sample_time, "hinf_norm_batch")
    A_ = np.asarray(A, dtype=np.float64)
    if A_.ndim != 3:
        raise ModelError(f"hinf_norm_batch: expected A of shape (M, n, n), found {A_.shape}.")
    count = A_.shape[0]
    B_, C_, D_ = (_stack(name, v, count) for name, v in (("B", B), ("C", C), ("D", D)))
    return [
        hinf_norm(
            A_[i],
            B_[i],
            C_[i],
            D_[i],
            rtol=rtol,
            max_iterations=max_iterations,
            sample_time=sample_time,
        )
        for i in range(count)
    ]


# --- the largest norm over many systems (frozen-θ grids) ---------------------------------


def _batch_realization(
    A: FloatArray, B: FloatArray, C: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """One common diagonal balancing of all A_k, then each system frequency-scaled by ρ(A_k).

    (Ã_k, B̃_k, C̃_k) = (T⁻¹A_kT/ω_k, T⁻¹B_k/√ω_k · 1/c_k, C_kT/√ω_k · c_k), with
    c_k equalising ‖B̃_k‖ and ‖C̃_k‖: G̃_k(s̃) = G_k(ω_k s̃), as in :func:`hinf_norm`.
    Returns the scaled stacks and the eigenvalues of each A_k.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        total = np.sum(np.abs(A), axis=0) + 1e-300
    if not np.all(np.isfinite(total)):  # entries near the float64 limit: balance Σ|A|/peak
        total = np.sum(np.abs(A) / np.max(np.abs(A)), axis=0) + 1e-300
    _, (scale, _) = scipy.linalg.matrix_balance(total, permute=False, separate=True)
    Ab = A / scale[None, None, :] * scale[None, :, None]
    Bb = B / scale[None, :, None]
    Cb = C * scale[None, None, :]
    poles = np.linalg.eigvals(Ab)
    rho = np.max(np.abs(poles), axis=1)
    omega = np.where(rho > 0, rho, 1.0)
    root = np.sqrt(omega)[:, None, None]
    As, Bs, Cs = Ab / omega[:, None, None], Bb / root, Cb / root
    nb = np.linalg.norm(Bs, axis=(1, 2))
    nc = np.linalg.norm(Cs, axis=(1, 2))
    c = np.where((nb > 0) & (nc > 0), np.sqrt(nb / np.where(nc > 0, nc, 1.0)), 1.0)
    return As, Bs / c[:, None, None], Cs * c[:, None, None], poles


def _sigma_max_batch(
    A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray, omegas: FloatArray
) -> FloatArray:
    """σ_max(G_k(jω_kf)) for systems k and their own finite frequencies ω_kf, (M, F)."""
    n = A.shape[1]
    resolvent = 1j * omegas[:, :, None, None] * np.eye(n) - A[:, None]
    rhs = np.broadcast_to(B[:, None].astype(np.complex128), (*omegas.shape, *B.shape[1:]))
    with np.errstate(all="ignore"):
        try:
            X = np.linalg.solve(resolvent, rhs)
        except np.linalg.LinAlgError:
            return np.full(omegas.shape, np.inf)
        G = C[:, None] @ X + D[:, None]
        values = np.linalg.svd(G, compute_uv=False)[..., 0]
    return np.where(np.isfinite(values), values, np.inf)


def _no_crossing_batch(
    A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray, gamma: float
) -> np.ndarray:
    """Systems whose H(γ) surely has no imaginary eigenvalue: σ_max(G_k(jω)) < γ for all ω.

    The same Hamiltonian and the same (loose) tolerance as :func:`hinf_norm`; a system
    with σ_max(D_k) ≥ γ is never pruned.
    """
    M, _, m = B.shape
    p = C.shape[1]
    g2 = gamma * gamma
    sd = np.linalg.norm(D, 2, axis=(1, 2)) if D.size else np.zeros(M)
    ok = sd < gamma
    R = g2 * np.eye(m) - np.swapaxes(D, 1, 2) @ D
    S = g2 * np.eye(p) - D @ np.swapaxes(D, 1, 2)
    with np.errstate(all="ignore"):
        try:
            RinvBt = np.linalg.solve(R, np.swapaxes(B, 1, 2))
            F = A + B @ np.linalg.solve(R, np.swapaxes(D, 1, 2) @ C)
            SinvC = np.linalg.solve(S, C)
        except np.linalg.LinAlgError:
            return np.zeros(M, dtype=bool)
        top = np.concatenate([F, gamma * (B @ RinvBt)], axis=2)
        bottom = np.concatenate(
            [-gamma * (np.swapaxes(C, 1, 2) @ SinvC), -np.swapaxes(F, 1, 2)], axis=2
        )
        H = np.concatenate([top, bottom], axis=1)
        finite = np.all(np.isfinite(H), axis=(1, 2))
        H = np.where(finite[:, None, None], H, 0.0)
        lam = np.linalg.eigvals(H)
    hnorm = np.linalg.norm(H, 1, axis=(1, 2))
    tol = IMAG_RTOL * np.maximum(1.0, np.abs(lam)) + IMAG_EPS_FACTOR * _EPS * hnorm[:, None]
    on_axis = np.any(np.abs(lam.real) <= tol, axis=1)
    return ok & finite & ~on_axis & np.all(np.isfinite(lam), axis=1)


def hinf_max_over(
    A: npt.ArrayLike,
    B: npt.ArrayLike,
    C: npt.ArrayLike,
    D: npt.ArrayLike,
    *,
    rtol: float = 1e-8,
    max_iterations: int = 100,
    sample_time: float | None = None,
) -> tuple[int, HinfResult]:
    """The system of a stack with the largest ‖G_k‖∞, and its :func:`hinf_norm`.

    Equivalent to taking the first maximum of :func:`hinf_norm_batch` (the first
    unstable system, if any, with ``norm = inf``), without solving every system:

    1. all A_k are checked for stability at once (the criterion of :func:`hinf_norm`);
    2. step 1 of the algorithm (σ_max at DC, at the poles' test frequencies and at ω → ∞)
       runs for all systems at once, giving lower bounds ℓ_k;
    3. systems are solved in decreasing order of ℓ_k; after each new maximum, with
       lower bound γ*, every remaining system whose Hamiltonian H_k(γ*) has no
       imaginary eigenvalue has ‖G_k‖∞ < γ* and is dropped — one batched eigenvalue
       problem instead of one iteration per system.

    ``sample_time`` is the time domain, as in :func:`hinf_norm` (None: continuous). A
    discrete stack is searched through its Cayley transforms (the module docstring: the
    norms are equal), and the winner's result is :func:`hinf_norm` on its own realization.

    Returns
    -------
    (int, HinfResult)
        Index of the maximising system and its result.
    """
    Ts = _sample_time(sample_time, "hinf_max_over")
    A_ = np.asarray(A, dtype=np.float64)
    if A_.ndim != 3 or A_.shape[0] == 0:
        raise ModelError(f"hinf_max_over: expected A of shape (M, n, n), M ≥ 1, found {A_.shape}.")
    count = A_.shape[0]
    B_, C_, D_ = (
        np.ascontiguousarray(_stack(nm, v, count)) for nm, v in (("B", B), ("C", C), ("D", D))
    )
    _check_options(rtol, max_iterations, "hinf_max_over")
    if Ts is not None:
        return _max_over_discrete(A_, B_, C_, D_, Ts, rtol=rtol, max_iterations=max_iterations)
    raw_poles = np.linalg.eigvals(A_)
    rho = np.max(np.abs(raw_poles), axis=1)
    unstable = np.max(raw_poles.real, axis=1) >= -STABILITY_RTOL * rho
    if np.any(unstable):
        first = int(np.argmax(unstable))
        for k in range(first + 1):  # the scalar criterion decides, in stack order
            r = hinf_norm(A_[k], B_[k], C_[k], D_[k], rtol=rtol, max_iterations=max_iterations)
            if not r.stable:
                return k, r
    As, Bs, Cs, poles = _batch_realization(A_, B_, C_)
    scaled = poles / np.where(rho > 0, rho, 1.0)[:, None]
    freqs = np.concatenate([np.zeros((count, 1)), np.abs(scaled), np.abs(scaled.imag)], axis=1)
    lower = np.max(_sigma_max_batch(As, Bs, Cs, D_, freqs), axis=1)
    lower = np.maximum(lower, np.linalg.norm(D_, 2, axis=(1, 2)))
    remaining = np.lexsort((np.arange(count), -lower))
    best_k, best = -1, None
    while remaining.size:
        k = int(remaining[0])
        remaining = remaining[1:]
        r = hinf_norm(A_[k], B_[k], C_[k], D_[k], rtol=rtol, max_iterations=max_iterations)
        if best is None or r.norm > best.norm or (r.norm == best.norm and k < best_k):
            best_k, best = k, r
            if remaining.size and best.lower > 0:
                keep = ~_no_crossing_batch(
                    As[remaining], Bs[remaining], Cs[remaining], D_[remaining], best.lower
                )
                remaining = remaining[keep]
    assert best is not None
    return best_k, best


def _max_over_discrete(
    A: FloatArray,
    B: FloatArray,
    C: FloatArray,
    D: FloatArray,
    Ts: float,
    *,
    rtol: float,
    max_iterations: int,
) -> tuple[int, HinfResult]:
    """:func:`hinf_max_over` of a discrete stack: the first unstable system, else the largest."""
    rho = np.max(np.abs(np.linalg.eigvals(A)), axis=1)
    for k in np.flatnonzero(rho >= 1.0 - STABILITY_RTOL):  # the scalar criterion decides
        r = hinf_norm(
            A[k], B[k], C[k], D[k], rtol=rtol, max_iterations=max_iterations, sample_time=Ts
        )
        if not r.stable:
            return int(k), r
    with np.errstate(all="ignore"):
        Ac, Bc, Cc, Dc = _cayley(A, B, C, D)
    best, _ = hinf_max_over(Ac, Bc, Cc, Dc, rtol=rtol, max_iterations=max_iterations)
    return best, hinf_norm(
        A[best], B[best], C[best], D[best], rtol=rtol, max_iterations=max_iterations, sample_time=Ts
    )
