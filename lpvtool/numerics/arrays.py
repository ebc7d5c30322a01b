"""Tiny array helpers shared by the loader, the model, the design and H∞: one rule each."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np
import numpy.typing as npt

__all__ = ["EPS", "eigenvalue_error_bounds", "quiet_float", "readonly", "real_matrix"]

EPS = float(np.finfo(float).eps)
_F = TypeVar("_F", bound=Callable[..., Any])


def quiet_float(function: _F) -> _F:
    """``function`` run under ``np.errstate(all="ignore")``.

    For computations that handle non-finite values themselves (a proof fails on
    them, a bound becomes infinite): numpy's overflow and invalid-value warnings
    would only leak source paths to the user.
    """

    @functools.wraps(function)
    def quiet(*args: Any, **kwargs: Any) -> Any:
        with np.errstate(all="ignore"):
            return function(*args, **kwargs)

    return cast(_F, quiet)


def readonly(array: npt.ArrayLike, dtype: npt.DTypeLike = np.float64) -> np.ndarray:
    """A read-only copy of ``array`` as ``dtype`` (callers' arrays are never frozen in place)."""
    out = np.array(array, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out


def real_matrix(
    value: npt.ArrayLike, name: str, where: str, *, error: type[Exception] = ValueError
) -> np.ndarray:
    """``value`` as a finite real float64 matrix, or ``error`` saying what was found.

    Parameters
    ----------
    value
        What the caller was given.
    name
        The matrix's name in the message (``"A"``, ``"K_i"``).
    where
        Where it came from, the message's prefix (``"vertex 2 (θ=1)"``).
    error
        The exception class raised, e.g. :class:`lpvtool.errors.DesignError`.
    """
    if np.iscomplexobj(value):
        raise error(f"{where}: expected {name} to be real, found complex entries.")
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise error(f"{where}: expected {name} to be a real matrix, found {value!r}.") from exc
    if array.ndim != 2:
        raise error(f"{where}: expected {name} to be a matrix, found shape {array.shape}.")
    if not np.all(np.isfinite(array)):
        raise error(f"{where}: expected {name} to be finite, found inf or nan entries.")
    return array


def eigenvalue_error_bounds(
    A: np.ndarray, radius_norm: np.ndarray | float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of each matrix of a stack (M, n, n) and a bound on their error.

    With δ = 16 n ε ‖A‖ (the eigensolver's backward error) + ``radius_norm`` (how far
    the true matrix may be from A, in 2-norm), every computed eigenvalue is within
    min(κ(V) δ, (2‖A‖ + δ)^(1−1/n) δ^(1/n)) of a true one: Bauer–Fike, and Elsner's
    theorem, which also holds for defective matrices.  Returns (M, n) eigenvalues and
    (M,) bounds.
    """
    eigs, V = np.linalg.eig(A)
    n = A.shape[-1]
    with np.errstate(all="ignore"):
        kappa = np.linalg.cond(V)
    kappa = np.where(np.isfinite(kappa), kappa, np.inf)
    norm = np.linalg.norm(A, 2, axis=(-2, -1))
    size = 16 * n * EPS * norm
    if radius_norm is not None:
        size = size + radius_norm
    with np.errstate(all="ignore"):
        bauer_fike = np.where(np.isfinite(kappa), kappa * size, np.inf)
    with np.errstate(all="ignore"):  # overflow gives an infinite (honest) bound
        elsner = (2 * norm + size) ** (1 - 1 / n) * size ** (1 / n)
        bound = np.minimum(bauer_fike, elsner)
    return eigs, np.where(np.isnan(bound), np.inf, bound)


def scaled_top_eigenvalues(
    F: np.ndarray, magnitude: np.ndarray, *, terms: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """λ_max of a stack of LMI matrices after an exact diagonal scaling, with rounding bounds.

    F (m, k, k) is symmetrised and scaled by D = diag(2^−round(log₂|F_ii|/2)) (powers of
    two: exact, and definiteness is kept); ``magnitude`` (the matching |terms| stack)
    is scaled alike.  Returns (F symmetrised, λ_max(DFD), bound) with bound =
    4 (k + ``terms``) ε ‖D M D‖_F + 16 k ε max|λ(DFD)|: the float64 evaluation of F
    (``terms`` products deep) and the eigensolver's backward error.  A float64 screen
    on a grid, not a proof.
    """
    eps = float(np.finfo(float).eps)
    F = 0.5 * (F + np.swapaxes(F, 1, 2))
    diag = np.abs(np.diagonal(F, axis1=1, axis2=2))
    d = np.exp2(-np.round(np.log2(np.where(diag > 0, diag, 1.0)) / 2))
    Fs = d[:, :, None] * F * d[:, None, :]
    Ms = d[:, :, None] * magnitude * d[:, None, :]
    k = F.shape[1]
    eig = np.linalg.eigvalsh(Fs)
    bound = 4 * (k + terms) * eps * np.linalg.norm(Ms, axis=(1, 2)) + 16 * k * eps * np.max(
        np.abs(eig), axis=1
    )
    return F, eig[:, -1], bound
