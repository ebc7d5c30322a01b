r"""Clarabel's triangular PSD cone and its status table, written once (numpy only, no PICOS).

A PSD cone of order n holds :math:`\operatorname{svec}(M)`: the upper triangle of the
symmetric matrix M stacked column by column, off-diagonal entries scaled by √2, so that
:math:`\langle \operatorname{svec} X, \operatorname{svec} Y\rangle = \operatorname{tr}(XY)`.
Both paths to Clarabel use this module: the numpy assembly of
:mod:`lpvtool.lmi.conic.assemble` and the PICOS bridge of :mod:`lpvtool.lmi.conic.clarabel`.

:data:`CLARABEL_CLAIMS` maps a Clarabel status to the (primal, dual, problem) claims in
PICOS's words (the strings of PICOS's ``SS_*``/``PS_*`` constants; a test checks they agree).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from types import MappingProxyType

import numpy as np
import scipy.sparse
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "CERTIFICATE_STATUSES",
    "CLARABEL_CLAIMS",
    "smat",
    "svec",
    "svec_basis",
    "svec_batch",
    "svec_operator",
    "svec_rows",
    "svec_rows_of_vec",
]

_SQRT2 = math.sqrt(2.0)

CLARABEL_CLAIMS: Mapping[str, tuple[str, str, str]] = MappingProxyType(
    {
        "Solved": ("optimal", "optimal", "feasible"),
        # Only the reduced tolerances (reduced_tol_*) were met. PICOS has no
        # "almost" status; "optimal" would let PICOS's default primals=True
        # accept a low-accuracy answer silently, so claim feasibility only.
        "AlmostSolved": ("feasible", "feasible", "feasible"),
        # The Almost* infeasibility claims map like the exact ones (as PICOS's
        # ECOS and QICS interfaces do): PICOS has no weaker infeasibility
        # claim, and no primal point is returned either way.
        "PrimalInfeasible": ("infeasible", "unknown", "infeasible"),
        "AlmostPrimalInfeasible": ("infeasible", "unknown", "infeasible"),
        "DualInfeasible": ("unknown", "infeasible", "unbounded"),
        "AlmostDualInfeasible": ("unknown", "infeasible", "unbounded"),
        "MaxIterations": ("premature", "premature", "unknown"),
        "MaxTime": ("premature", "premature", "unknown"),
        "CallbackTerminated": ("premature", "premature", "unknown"),
        "NumericalError": ("failure", "failure", "unstable"),
        "InsufficientProgress": ("failure", "failure", "unstable"),
        "Unsolved": ("failure", "failure", "unknown"),
    }
)
"""Clarabel status name → PICOS ``(primal, dual, problem)`` status claims.

Any status not listed (a future Clarabel release) maps to
``("unknown", "unknown", "unknown")``.
"""

#: For these statuses Clarabel's x and z are infeasibility certificates (or
#: meaningless), not primal and dual points.
CERTIFICATE_STATUSES = frozenset(
    {"PrimalInfeasible", "AlmostPrimalInfeasible", "DualInfeasible", "AlmostDualInfeasible"}
)


@functools.lru_cache(maxsize=64)
def svec_rows(n: int) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
    r"""Index map of Clarabel's triangular PSD cone of order ``n``: (rows, cols, scale).

    Entry ``k`` of :math:`\operatorname{svec}(M)` is ``scale[k] * M[rows[k], cols[k]]``:
    the upper triangle, column by column, i.e. for ``n = 3`` the order (0,0), (0,1),
    (1,1), (0,2), (1,2), (2,2), with off-diagonal entries scaled by √2 (1 on the
    diagonal). ``rows <= cols``; length n (n + 1) / 2. Read-only arrays, shared between
    calls.

    Raises
    ------
    ValueError
        For ``n < 0``.
    """
    if n < 0:
        raise ValueError(f"svec needs a matrix order n >= 0, got n = {n}.")
    # The lower triangle row by row, transposed, is the upper column by column.
    lower_rows, lower_cols = np.tril_indices(n)
    rows = lower_cols.astype(np.intp)
    cols = lower_rows.astype(np.intp)
    out = (rows, cols, np.where(rows == cols, 1.0, _SQRT2))
    for a in out:
        a.flags.writeable = False
    return out


def svec_basis(n: int) -> np.ndarray:
    """The orthonormal basis E_k of symmetric matrices with Q = Σ_k svec(Q)_k E_k, (m, n, n)."""
    rows, cols, _ = svec_rows(n)
    m = rows.size
    E = np.zeros((m, n, n))
    k = np.arange(m)
    w = np.where(rows == cols, 1.0, 1.0 / _SQRT2)
    E[k, rows, cols] = w
    E[k, cols, rows] = w
    return E


def svec_batch(F: np.ndarray) -> np.ndarray:
    """Svec of the last two axes, symmetrised as PICOS does: √2 (F_ij + F_ji)/2 off the diagonal."""
    n = F.shape[-1]
    rows, cols, _ = svec_rows(n)
    off = rows != cols
    out = F[..., rows, cols].copy()
    out[..., off] = (_SQRT2 / 2.0) * (F[..., rows[off], cols[off]] + F[..., cols[off], rows[off]])
    return out


def svec(matrix: ArrayLike) -> NDArray[np.float64]:
    r"""Vectorise a symmetric matrix in Clarabel's PSD-cone format.

    Parameters
    ----------
    matrix
        A symmetric ``n × n`` matrix. Only its upper triangle is read.

    Returns
    -------
    numpy.ndarray
        :math:`\operatorname{svec}(M)` of length ``n (n + 1) / 2``; see
        :func:`svec_rows` for the order and scaling.
    """
    m = np.asarray(matrix, dtype=np.float64)
    if m.ndim != 2 or m.shape[0] != m.shape[1]:
        raise ValueError(f"svec needs a square matrix, got shape {m.shape}.")
    rows, cols, scale = svec_rows(m.shape[0])
    return np.asarray(scale * m[rows, cols], dtype=np.float64)


def smat(vector: ArrayLike) -> NDArray[np.float64]:
    r"""Rebuild the symmetric matrix whose :func:`svec` is ``vector``.

    Parameters
    ----------
    vector
        A vector of length ``n (n + 1) / 2`` for some ``n``.

    Returns
    -------
    numpy.ndarray
        The symmetric ``n × n`` matrix :math:`M` with
        :math:`\operatorname{svec}(M)` equal to ``vector``.
    """
    v = np.asarray(vector, dtype=np.float64).ravel()
    n = (math.isqrt(8 * v.size + 1) - 1) // 2
    if n * (n + 1) // 2 != v.size:
        raise ValueError(
            f"smat needs a vector of length n(n+1)/2, got length {v.size}; "
            f"the nearest valid lengths are {n * (n + 1) // 2} and "
            f"{(n + 1) * (n + 2) // 2}."
        )
    rows, cols, scale = svec_rows(n)
    m = np.zeros((n, n))
    m[rows, cols] = v / scale
    m[cols, rows] = v / scale
    return m


def svec_operator(n: int) -> scipy.sparse.csc_matrix:
    r"""Sparse map from the column-major vectorisation to :func:`svec`.

    Returns :math:`S` with :math:`S \operatorname{vec}(M) =
    \operatorname{svec}(M)` for every symmetric :math:`M`, where
    :math:`\operatorname{vec}` stacks columns (PICOS's internal order:
    entry ``(i, j)`` at position ``i + j n``). Off-diagonal rows average the
    two mirror entries, :math:`\sqrt 2 (M_{ij} + M_{ji}) / 2`, so an
    expression that PICOS accepted as symmetric up to round-off is
    symmetrised rather than read from one triangle.

    Parameters
    ----------
    n
        Order of the matrix.

    Returns
    -------
    scipy.sparse.csc_matrix
        Shape ``(n (n + 1) / 2, n²)``.
    """
    target, weight = svec_rows_of_vec(n)
    return scipy.sparse.csc_matrix(
        (weight, (target, np.arange(n * n))), shape=(n * (n + 1) // 2, n * n)
    )


@functools.lru_cache(maxsize=64)
def svec_rows_of_vec(n: int) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """For each column-major index k = i + j n: its svec row and weight.

    The svec row of (i, j) is that of (min, max), j (j + 1) / 2 + i for
    i ≤ j; the weight is 1 on the diagonal and √2 / 2 off it, so that the two
    mirror entries together contribute √2 (M_ij + M_ji) / 2. Read-only arrays,
    shared between calls.
    """
    i, j = np.divmod(np.arange(n * n), n)[::-1]
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    target = (hi * (hi + 1) // 2 + lo).astype(np.intp)
    weight = np.where(i == j, 1.0, _SQRT2 / 2.0)
    target.flags.writeable = False
    weight.flags.writeable = False
    return target, weight
