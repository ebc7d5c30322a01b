"""Pole placement at one vertex: ``scipy.signal.place_poles``, or Ackermann for repeated poles.

Poles repeated at most rank(B_i) times go to ``scipy.signal.place_poles``
(Kautsky–Nichols–Van Dooren / Tits–Yang). Poles repeated more often are placed with
Ackermann's formula: directly for m = 1, and for m > 1 through a controllable
single-input projection (A_i − B_iF, B_iv), K_i = F + v kᵀ (Heymann's lemma).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
import scipy.linalg

from lpvtool.design.checks import (
    EPS,
    check_plant,
    describe_modes,
    fmt_complex,
    fmt_poles,
    is_hurwitz,
    is_zero_b,
    join_notes,
    pbh_failures,
    sorted_poles,
    zero_b_text,
)
from lpvtool.design.discrete import is_schur, not_schur_text
from lpvtool.design.results import DEFAULT_OPTIONS, DesignOptions, GainResult
from lpvtool.errors import DesignError
from lpvtool.plant.time import CONTINUOUS, TimeDomain, require_domain

__all__ = ["place_gain"]


# ---------------------------------------------------------------------------
# pole placement


def _check_poles(poles: Sequence[complex], n: int, label: str) -> tuple[complex, ...]:
    """Return the requested poles as exact conjugate pairs, reals first (sorted)."""
    try:
        values = [complex(p) for p in poles]
    except (TypeError, ValueError) as exc:
        raise DesignError(f"{label}: expected the poles to be numbers, found {poles!r}.") from exc
    if len(values) != n:
        raise DesignError(
            f"{label}: expected n = {n} poles (one per state), found {len(values)}: "
            f"{fmt_poles(values)}."
        )
    if not all(np.isfinite(p.real) and np.isfinite(p.imag) for p in values):
        raise DesignError(f"{label}: expected finite poles, found {fmt_poles(values)}.")
    reals: list[complex] = []
    upper: list[complex] = []
    lower: list[complex] = []
    for p in values:
        if abs(p.imag) <= 1e-14 * max(1.0, abs(p)):
            reals.append(complex(p.real, 0.0))
        elif p.imag > 0:
            upper.append(p)
        else:
            lower.append(p)
    pairs: list[complex] = []
    for p in sorted(upper, key=lambda z: (z.real, z.imag)):
        match = [
            k for k, q in enumerate(lower) if abs(q - p.conjugate()) <= 1e-12 * max(1.0, abs(p))
        ]
        if not match:
            raise DesignError(
                f"{label}: expected complex poles in conjugate pairs, found "
                f"{fmt_complex(p)} without {fmt_complex(p.conjugate())} in "
                f"{fmt_poles(values)}. Try adding the conjugate."
            )
        lower.pop(match[0])
        pairs.extend([p, p.conjugate()])
    if lower:
        raise DesignError(
            f"{label}: expected complex poles in conjugate pairs, found "
            f"{fmt_complex(lower[0])} without {fmt_complex(lower[0].conjugate())} in "
            f"{fmt_poles(values)}. Try adding the conjugate."
        )
    return tuple(sorted(reals, key=lambda z: z.real)) + tuple(pairs)


def _multiplicities(poles: Sequence[complex], rtol: float) -> list[int]:
    """For each pole, how many requested poles coincide with it."""
    return [sum(abs(p - q) <= rtol * max(1.0, abs(p)) for q in poles) for p in poles]


def _pow2(x: float) -> float:
    return float(2.0 ** np.round(np.log2(x))) if x > 0 and np.isfinite(x) else 1.0


def _ackermann(A: np.ndarray, b: np.ndarray, poles: Sequence[complex]) -> tuple[np.ndarray, float]:
    """Single-input gain k (1×n) with eig(A − b k) = poles, and cond(𝒞).

    Ackermann's formula k = e_nᵀ 𝒞⁻¹ p(A), evaluated on a diagonally balanced
    and time-scaled copy of (A, b) (powers of two, so exact); neither changes
    k, and both keep 𝒞 = [b, Ab, …, A^{n−1}b] as well conditioned as they can.
    """
    n = A.shape[0]
    _, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    A_b = A * scale[None, :] / scale[:, None]
    b_b = b / scale[:, None]
    alpha = _pow2(max(float(np.linalg.norm(A_b, 2)), max(abs(p) for p in poles)))
    A_s = A_b / alpha
    gamma = _pow2(float(np.linalg.norm(b_b, 2)) / alpha)
    b_s = b_b / alpha / gamma
    coefficients = np.real(np.poly([p / alpha for p in poles]))
    p_of_A = np.eye(n)
    for c in coefficients[1:]:
        p_of_A = p_of_A @ A_s + c * np.eye(n)
    ctrb = np.hstack([np.linalg.matrix_power(A_s, k) @ b_s for k in range(n)])
    cond = float(np.linalg.cond(ctrb))
    e_n = np.zeros(n)
    e_n[-1] = 1.0
    with warnings.catch_warnings():
        # cond(𝒞) is reported in the note; the achieved poles are checked.
        warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
        y = scipy.linalg.solve(ctrb.T, e_n)
    k_s = y[None, :] @ p_of_A
    # k_s places A_s − b_s k_s; undo the input, time and state scalings.
    k = k_s / gamma / scale[None, :]
    return k, cond


def _single_input_projection(
    A: np.ndarray, B: np.ndarray, poles: Sequence[complex]
) -> tuple[np.ndarray, float]:
    """Place a pole repeated more than rank(B) times, m > 1: K = F + v kᵀ (Heymann).

    For controllable (A, B) and generic F, v, the single-input pair
    (A − BF, Bv) is controllable; k then places its poles by Ackermann. F and
    v come from a fixed-seed generator (reproducible); of a few draws, the one
    with the best conditioned controllability matrix is kept. F = 0 is tried
    first (enough whenever A is cyclic).
    """
    n, m = B.shape
    rng = np.random.default_rng(20240601)
    f_scale = max(float(np.linalg.norm(A, 2)), 1.0) / float(np.linalg.norm(B, 2))
    best: tuple[np.ndarray, float] | None = None
    for attempt in range(12):
        v = rng.standard_normal((m, 1))
        v = v / float(np.linalg.norm(v))
        F = np.zeros((m, n)) if attempt < 4 else rng.standard_normal((m, n)) * f_scale
        try:
            k, cond = _ackermann(A - B @ F, B @ v, poles)
        except np.linalg.LinAlgError:
            continue
        if not np.isfinite(cond):
            continue
        if best is None or cond < best[1]:
            best = (F + v @ k, cond)
        if cond < 1e6:
            break
    if best is None:
        raise DesignError(
            "no controllable single-input projection found"
        )  # unreachable for controllable (A, B); re-labelled by the caller
    return best


def _match_poles(
    requested: Sequence[complex],
    achieved: Sequence[complex],
    A_cl: np.ndarray,
    options: DesignOptions,
) -> list[tuple[complex, complex, float]]:
    """Pairs (requested, achieved, tolerance) that are too far apart."""
    req = np.array(requested, dtype=complex)
    ach = np.array(achieved, dtype=complex)
    import scipy.optimize  # here: only placement needs it (start-up time)

    rows, cols = scipy.optimize.linear_sum_assignment(np.abs(req[:, None] - ach[None, :]))
    mult = _multiplicities(list(req), options.repeated_pole_rtol)
    balanced, _ = scipy.linalg.matrix_balance(A_cl, permute=False, separate=True)
    size = float(np.linalg.norm(balanced, 2))
    bad = []
    for i, j in zip(rows, cols, strict=True):
        k = mult[i]
        rtol = options.pole_rtol_simple if k == 1 else options.pole_rtol_repeated
        tol = rtol * max(1.0, abs(req[i])) + 100.0 * (EPS ** (1.0 / k)) * size
        if abs(req[i] - ach[j]) > tol:
            bad.append((complex(req[i]), complex(ach[j]), tol))
    return bad


def _placing_gain(
    A: np.ndarray,
    B: np.ndarray,
    requested: tuple[complex, ...],
    *,
    label: str,
    options: DesignOptions,
) -> tuple[np.ndarray, list[str]]:
    """K with eig(A − BK) = ``requested`` (not yet checked), and the notes on how it was found.

    ``scipy.signal.place_poles`` when no pole is repeated more than rank(B) times;
    else Ackermann's formula (m = 1) or Ackermann on a single-input projection (m > 1).
    """
    m = B.shape[1]
    notes: list[str] = []
    rank_b = int(np.linalg.matrix_rank(B))
    multiplicity = max(_multiplicities(requested, options.repeated_pole_rtol))
    cond: float | None = None
    if multiplicity <= rank_b:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                import scipy.signal  # here: about 1 s of start-up, for place_poles only

                result = scipy.signal.place_poles(A, B, np.array(requested))
            except (ValueError, np.linalg.LinAlgError) as exc:
                raise DesignError(
                    f"{label}: scipy.signal.place_poles failed: {exc}. Try other poles "
                    "(distinct, and not much faster than the plant), or give gains."
                ) from exc
        K = np.asarray(result.gain_matrix, dtype=np.float64)
        for w in caught:
            notes.append(f"{label}: place_poles: {w.message}")
    elif m == 1:
        K, cond = _ackermann(A, B, requested)
        notes.append(
            f"{label}: a pole is repeated {multiplicity} times (> rank B = 1): "
            "K_i from Ackermann's formula"
        )
    else:
        try:
            K, cond = _single_input_projection(A, B, requested)
        except (DesignError, np.linalg.LinAlgError) as exc:
            raise DesignError(
                f"{label}: a pole is repeated {multiplicity} times (> rank B = {rank_b}) and "
                "no controllable single-input projection B v was found. Try distinct poles "
                "(e.g. spread them by a few percent), or give gains for this vertex."
            ) from exc
        notes.append(
            f"{label}: a pole is repeated {multiplicity} times (> rank B = {rank_b}): K_i "
            "from Ackermann's formula on the single-input projection (A − BF, Bv); "
            "other gains give the same poles"
        )
    if cond is not None and cond > options.ackermann_cond_warn:
        notes.append(
            f"{label}: cond(𝒞) = {cond:.3g} > {options.ackermann_cond_warn:.3g}: Ackermann's "
            "formula is numerically poor here; the achieved poles were checked"
        )
    return K, notes


def place_gain(
    A: np.ndarray,
    B: np.ndarray,
    poles: Sequence[complex],
    *,
    label: str,
    options: DesignOptions = DEFAULT_OPTIONS,
    domain: TimeDomain = CONTINUOUS,
) -> GainResult:
    """Gain K with eig(A − B K) = ``poles`` for one LTI system.

    Parameters
    ----------
    A, B
        n×n and n×m real matrices, (A, B) controllable.
    poles
        n poles; complex ones in conjugate pairs.
    label
        Names the system in every message.
    options
        Tolerances of the checks.
    domain
        The system's time domain: the placement is the same in both; the note on an
        unstable closed loop says Hurwitz (continuous) or Schur (discrete).

    Returns
    -------
    GainResult
        K, the requested and achieved poles, and a note on the method when
        it is not ``scipy.signal.place_poles``.

    Raises
    ------
    DesignError
        If the poles are not n or not in conjugate pairs, if (A, B) is not
        controllable (naming the mode), or if the achieved poles are not the
        requested ones.
    UnsupportedDomain
        If ``domain`` is not continuous.

    Notes
    -----
    ``scipy.signal.place_poles`` refuses a pole repeated more than rank(B)
    times. Then, for m = 1, K comes from Ackermann's formula; for m > 1 from
    Ackermann on a controllable single-input projection (A − BF, Bv),
    K = F + v kᵀ (Heymann's lemma). The closed loop then has a Jordan block
    at that pole, whose computed eigenvalues spread by about ε^{1/k}.
    """
    require_domain(domain, supported=("continuous", "discrete"), what=f"{label}: pole placement")
    A, B = check_plant(A, B, label)
    n, m = B.shape
    requested = _check_poles(poles, n, label)

    if is_zero_b(A, B, options):
        raise DesignError(
            f"{label}: B_i = 0 ({zero_b_text(A, B, options)}), so no input acts on the "
            "plant and its poles "
            f"{fmt_poles(sorted_poles(np.linalg.eigvals(A)))} cannot be moved to "
            f"{fmt_poles(requested)}. Try method lqr (which gives K_i = 0 at a Hurwitz "
            "vertex with B_i = 0), or give gains for this vertex."
        )
    unreachable = pbh_failures(A, B, dual=False, select="all", options=options)
    if unreachable:
        raise DesignError(
            f"{label}: (A, B) is not controllable: "
            f"{describe_modes(unreachable, 'left eigenvector')} "
            f"{'is' if len(unreachable) == 1 else 'are'} not reachable from u, so the poles "
            f"cannot all be placed (expected rank [A − λI, B] = n = {n} for every "
            "eigenvalue λ). Try method lqr (which needs only stabilisability), another "
            "parameter range, or give gains for this vertex."
        )

    K, notes = _placing_gain(A, B, requested, label=label, options=options)
    A_cl = A - B @ K
    achieved = sorted_poles(np.linalg.eigvals(A_cl))
    bad = _match_poles(requested, achieved, A_cl, options)
    if bad:
        detail = "; ".join(
            f"{fmt_complex(r)} → {fmt_complex(a)} (off by {abs(r - a):.3g} > {t:.3g})"
            for r, a, t in bad
        )
        raise DesignError(
            f"{label}: the achieved poles are not the requested ones: expected "
            f"{fmt_poles(requested)}, found {fmt_poles(achieved)} ({detail}). "
            "Try poles that are distinct and not much faster than the plant, "
            "method lqr, or give gains for this vertex."
        )
    if domain.is_continuous and not is_hurwitz(A_cl, options):
        notes.append(f"{label}: A_cl,i is not Hurwitz (the requested poles are not all stable)")
    if not domain.is_continuous and not is_schur(A_cl, options):
        notes.append(f"{label}: A_cl,i is not Schur stable ({not_schur_text(A_cl, options)})")
    return GainResult(
        K=K,
        P=None,
        poles_requested=requested,
        poles_achieved=achieved,
        note=join_notes(notes),
    )
