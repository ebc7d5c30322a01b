"""What every design method checks and says: plant shapes, Hurwitz, PBH modes, formatting.

Shared by :mod:`~lpvtool.design.lqr`, :mod:`~lpvtool.design.place` and
:mod:`~lpvtool.design.gains`; the tolerances come from :class:`DesignOptions`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import numpy.typing as npt

from lpvtool.design.results import DesignOptions
from lpvtool.errors import DesignError
from lpvtool.numerics.arrays import real_matrix

__all__ = [
    "EPS",
    "Mode",
    "check_plant",
    "closed_loop_poles",
    "describe_modes",
    "eigen_candidates",
    "fmt_complex",
    "fmt_direction",
    "fmt_poles",
    "fmt_real",
    "hurwitz_margin",
    "is_hurwitz",
    "is_zero_b",
    "join_notes",
    "not_hurwitz_text",
    "pbh_failures",
    "sorted_poles",
    "zero_b_margin",
    "zero_b_text",
]

EPS = float(np.finfo(np.float64).eps)


# ---------------------------------------------------------------------------
# formatting


def fmt_real(x: float, digits: int) -> str:
    """A real number in ``digits`` significant digits, with no "-0"."""
    text = f"{x:.{digits}g}"
    return "0" if text in ("-0", "0") else text


def fmt_complex(z: complex, digits: int = 6) -> str:
    """A complex number as ``-1+2j``, or as a real when its imaginary part is negligible."""
    z = complex(z)
    if z.imag == 0 or abs(z.imag) <= 1e-12 * abs(z):
        return fmt_real(z.real, digits)
    sign = "+" if z.imag > 0 else "-"
    return f"{fmt_real(z.real, digits)}{sign}{fmt_real(abs(z.imag), digits)}j"


def fmt_poles(poles: Sequence[complex]) -> str:
    """A list of poles as ``[-1, -2+3j, -2-3j]``."""
    return "[" + ", ".join(fmt_complex(p) for p in poles) + "]"


def fmt_direction(w: np.ndarray) -> str:
    """Format a mode direction scaled so that its largest component is 1."""
    w = np.asarray(w, dtype=complex)
    k = int(np.argmax(np.abs(w)))
    if np.abs(w[k]) == 0:
        return fmt_poles(list(w))
    w = w / w[k]
    w[np.abs(w) < 1e-10] = 0
    return "[" + ", ".join(fmt_complex(x, 4) for x in w) + "]"


def join_notes(notes: Sequence[str]) -> str | None:
    """The notes of one vertex as one text, or None when there are none."""
    return "; ".join(notes) if notes else None


# ---------------------------------------------------------------------------
# small numerical helpers


def sorted_poles(eigenvalues: np.ndarray) -> tuple[complex, ...]:
    """Eigenvalues sorted by real part, then imaginary part."""
    return tuple(sorted((complex(z) for z in eigenvalues), key=lambda z: (z.real, z.imag)))


def closed_loop_poles(A: np.ndarray, B: np.ndarray, K: np.ndarray) -> tuple[complex, ...]:
    """Eigenvalues of A_cl = A − B K, sorted by real part, then imaginary part.

    Parameters
    ----------
    A, B, K
        n×n, n×m and m×n real matrices.

    Returns
    -------
    tuple of complex
        The n closed-loop poles.
    """
    A = np.asarray(A, dtype=np.float64)
    B = np.asarray(B, dtype=np.float64)
    K = np.asarray(K, dtype=np.float64)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise DesignError(f"closed_loop_poles: expected a square A, found shape {A.shape}.")
    n = A.shape[0]
    if B.ndim != 2 or B.shape[0] != n:
        raise DesignError(f"closed_loop_poles: expected B of shape ({n}, m), found {B.shape}.")
    if K.shape != (B.shape[1], n):
        raise DesignError(
            f"closed_loop_poles: expected K of shape {(B.shape[1], n)} to match "
            f"A {A.shape} and B {B.shape}, found {K.shape}."
        )
    return sorted_poles(np.linalg.eigvals(A - B @ K))


def hurwitz_margin(M: np.ndarray, options: DesignOptions) -> tuple[float, str]:
    """The margin max Re λ(M) must stay below, and which tolerance set it."""
    rel = options.hurwitz_rtol * max(float(np.linalg.norm(M, 2)), np.finfo(np.float64).tiny)
    if rel <= options.hurwitz_atol:
        return rel, f"the relative tolerance hurwitz_rtol·‖M‖₂ = {rel:.2g}"
    return options.hurwitz_atol, f"the absolute tolerance hurwitz_atol = {options.hurwitz_atol:g}"


def not_hurwitz_text(M: np.ndarray, options: DesignOptions) -> str:
    """Why M is not called Hurwitz: its spectral abscissa against the deciding margin."""
    margin, reason = hurwitz_margin(M, options)
    abscissa = float(np.max(np.linalg.eigvals(M).real))
    return f"max Re λ = {abscissa:.4g} is not below −{margin:.2g}, set by {reason}"


def is_hurwitz(M: np.ndarray, options: DesignOptions) -> bool:
    """Whether max Re λ(M) is below −(the margin of :func:`hurwitz_margin`)."""
    if M.shape[0] == 0:
        return True
    return float(np.max(np.linalg.eigvals(M).real)) < -hurwitz_margin(M, options)[0]


def zero_b_margin(A: np.ndarray, options: DesignOptions) -> tuple[float, str]:
    """The bound max |B_jk| must not exceed for B to count as zero, and which set it.

    The bound is min(``zero_b_rtol``·‖A‖₂, ``zero_b_atol``): it never exceeds
    the plant's own scale, so B = 1e-300 next to A = 1e-300 is not zero, and
    at A = 0 only an exactly zero B is.
    """
    rel = options.zero_b_rtol * float(np.linalg.norm(A, 2))
    if rel <= options.zero_b_atol:
        return rel, f"the relative tolerance zero_b_rtol·‖A‖₂ = {rel:.2g}"
    return options.zero_b_atol, f"the absolute tolerance zero_b_atol = {options.zero_b_atol:g}"


def zero_b_text(A: np.ndarray, B: np.ndarray, options: DesignOptions) -> str:
    """Why B counts as zero: its largest entry against the deciding bound."""
    largest = float(np.max(np.abs(B))) if B.size else 0.0
    if largest == 0.0:
        return "B_i is exactly zero"
    margin, reason = zero_b_margin(A, options)
    return f"max |B_i| = {largest:.2g} is not above {margin:.2g}, set by {reason}"


def is_zero_b(A: np.ndarray, B: np.ndarray, options: DesignOptions) -> bool:
    """Whether B counts as zero next to A (:func:`zero_b_margin`; exactly zero always)."""
    if B.size == 0:
        return True
    largest = float(np.max(np.abs(B)))
    return largest == 0.0 or largest <= zero_b_margin(A, options)[0]


def eigen_candidates(A: np.ndarray) -> list[tuple[int, complex]]:
    """Eigenvalues of A, with cluster means, as (cluster id, λ) pairs.

    The eigenvalues of a perturbed k×k Jordan block spread by ε^{1/k}, but
    their mean is accurate to ε; the PBH test is run at both.
    """
    eigenvalues = np.linalg.eigvals(A)
    n = len(eigenvalues)
    radius = np.sqrt(EPS) * max(1.0, float(np.linalg.norm(A, 2))) * 10.0
    cluster = list(range(n))

    def root(i: int) -> int:
        while cluster[i] != i:
            cluster[i] = cluster[cluster[i]]
            i = cluster[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            if abs(eigenvalues[i] - eigenvalues[j]) <= radius:
                cluster[root(i)] = root(j)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(root(i), []).append(i)
    candidates: list[tuple[int, complex]] = []
    for gid, members in groups.items():
        for i in members:
            candidates.append((gid, complex(eigenvalues[i])))
        if len(members) > 1:
            candidates.append((gid, complex(np.mean(eigenvalues[members]))))
    return candidates


@dataclass(frozen=True)
class Mode:
    """A mode λ that fails a PBH test, with its direction and rank numbers."""

    eigenvalue: complex
    direction: np.ndarray
    ratio: float


def pbh_failures(
    A: np.ndarray,
    other: np.ndarray,
    *,
    dual: bool,
    select: Literal["all", "unstable", "axis"],
    options: DesignOptions,
) -> list[Mode]:
    """Modes λ of A where [A − λI, B] (or [A − λI; C] if ``dual``) loses rank.

    ``other`` is B (reachability) or C (observability, ``dual=True``); it is
    scaled to the size of A first, which does not change the rank. For
    reachability the direction is the left null vector w (wᴴ[A − λI, B] = 0);
    for observability the right null vector v ((A − λI)v = 0, Cv = 0).
    """
    n = A.shape[0]
    a_norm = float(np.linalg.norm(A, 2))
    o_norm = float(np.linalg.norm(other, 2)) if other.size else 0.0
    scaled = other * (max(a_norm, 1.0) / o_norm) if o_norm > 0 else other
    margin = hurwitz_margin(A, options)[0] if a_norm > 0 else 0.0
    worst: dict[int, Mode] = {}
    for gid, lam in eigen_candidates(A):
        if select == "unstable" and lam.real < -margin:
            continue
        if select == "axis" and abs(lam.real) > margin:
            continue
        shifted = A - lam * np.eye(n)
        if dual:
            M = np.vstack([shifted, scaled.astype(complex)])
            _, s, vh = np.linalg.svd(M)
            direction = vh[-1].conj()
        else:
            M = np.hstack([shifted, scaled.astype(complex)])
            u, s, _ = np.linalg.svd(M)
            direction = u[:, -1].conj()
        s_max = float(s[0]) if s.size else 0.0
        s_min = float(s[n - 1]) if s.size >= n else 0.0
        ratio = s_min / s_max if s_max > 0 else 0.0
        if ratio <= options.rank_rtol and (gid not in worst or ratio < worst[gid].ratio):
            worst[gid] = Mode(lam, direction, ratio)
    modes = [m for m in worst.values() if m.eigenvalue.imag >= -1e-12 * abs(m.eigenvalue)]
    return sorted(modes, key=lambda m: (-m.eigenvalue.real, m.eigenvalue.imag))


def describe_modes(modes: Sequence[Mode], vector_name: str) -> str:
    """'the mode λ = 1 (left eigenvector [1, 0])', for a message."""
    parts = []
    for mode in modes:
        lam = mode.eigenvalue
        text = f"λ = {fmt_complex(lam)}"
        if abs(lam.imag) > 1e-12 * abs(lam):
            text = f"λ = {fmt_complex(lam)} (and its conjugate)"
        parts.append(f"{text} ({vector_name} {fmt_direction(mode.direction)})")
    if len(parts) == 1:
        return f"the mode {parts[0]}"
    return "the modes " + "; ".join(parts)


# ---------------------------------------------------------------------------
# input checks


def check_plant(A: npt.ArrayLike, B: npt.ArrayLike, label: str) -> tuple[np.ndarray, np.ndarray]:
    """A (n×n) and B (n×m, m ≥ 1) as real float64 matrices, or a :class:`DesignError`."""
    A_ = real_matrix(A, "A", label, error=DesignError)
    B_ = real_matrix(B, "B", label, error=DesignError)
    n = A_.shape[0]
    if A_.shape != (n, n):
        raise DesignError(f"{label}: expected A to be square, found shape {A_.shape}.")
    if B_.shape[0] != n:
        raise DesignError(
            f"{label}: expected B to have n = {n} rows like A {A_.shape}, found shape {B_.shape}."
        )
    if n == 0 or B_.shape[1] == 0:
        raise DesignError(
            f"{label}: expected at least one state and one input, found A {A_.shape}, B {B_.shape}."
        )
    return A_, B_
