"""The parameter box, its 2^q vertices in the order of eq. (8), and α(θ).

Eq. (8) of the paper (after Pellanda, Apkarian and Tuan) gives the
multilinear interpolation weights

    α_i(θ) = (1/Γ) Π_j  w_ij(θ_j),    Γ = Π_j (θ̄_j − θ_j_lower),

with w_ij = θ_j − θ_j_lower when bit j−1 of (i−1) is set and θ̄_j − θ_j
otherwise.  So θ_1 varies fastest, vertex 1 is the all-lower corner and vertex
2^q the all-upper corner.  α_i ≥ 0 and Σ α_i = 1 on the box, α at vertex k is
the unit vector e_k, and Σ α_i(θ) θ_i = θ (the weights reproduce every
multi-affine function exactly).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from lpvtool.errors import ModelError
from lpvtool.numerics.arrays import readonly

__all__ = ["GRID_POINT_CAP", "Polytope", "alpha_from_theta", "box_points", "vertex_coordinates"]

#: Most points of a tensor grid over the box; above it, a sample (:func:`box_points`).
GRID_POINT_CAP = 4096

#: Default relative tolerance (of each parameter's width) within which a θ on the
#: boundary counts as inside the box; it is then clipped onto the box.
BOX_TOLERANCE = 1e-12


def vertex_coordinates(lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Return the 2^q corners of the box, shape (2^q, q), in eq. (8) order."""
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    q = lower.size
    index = np.arange(2**q)[:, None]
    bits = (index >> np.arange(q)[None, :]) & 1
    return np.where(bits == 1, upper[None, :], lower[None, :])


def alpha_from_theta(
    theta: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    names: Sequence[str] | None = None,
    box_tolerance: float = BOX_TOLERANCE,
) -> np.ndarray:
    """Interpolation weights α(θ) of eq. (8), vectorised over many θ.

    Parameters
    ----------
    theta
        Shape (q,) or (M, q).
    lower, upper
        The box bounds, shape (q,).
    names
        Parameter names, used in the error message.
    box_tolerance
        Relative tolerance (of each parameter's width) within which a θ outside
        the box counts as on it (it is then clipped onto it).

    Returns
    -------
    numpy.ndarray
        Shape (2^q,) or (M, 2^q); every row is ≥ 0 and sums to 1.

    Raises
    ------
    ModelError
        If some θ lies outside the box (no silent extrapolation).
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    th = np.asarray(theta, dtype=float)
    single = th.ndim == 1
    th = np.atleast_2d(th)
    q = lower.size
    if th.shape[1] != q:
        raise ModelError(f"θ has {th.shape[1]} components, expected {q}")
    width = upper - lower
    tol = box_tolerance * width
    outside = (th < lower - tol) | (th > upper + tol) | ~np.isfinite(th)
    if outside.any():
        row, col = np.argwhere(outside)[0]
        label = names[col] if names is not None else f"θ_{col + 1}"
        raise ModelError(
            f"{label} = {th[row, col]:g} is outside the parameter box "
            f"[{lower[col]:g}, {upper[col]:g}]; α(θ) of eq. (8) is only defined inside it"
        )
    s = (np.clip(th, lower, upper) - lower) / width  # in [0, 1], shape (M, q)
    # Vertex i has bit j of i set when θ_{j+1} is at its upper bound, so the weights
    # over the first j+1 axes are those over the first j, times (1 − s_j) then times
    # s_j: O(M 2^q) memory, and the products are formed in the order j = 1, …, q.
    alpha = np.ones((th.shape[0], 1))
    for j in range(q):
        sj = s[:, j : j + 1]
        alpha = np.concatenate([alpha * (1.0 - sj), alpha * sj], axis=1)
    return alpha[0] if single else alpha


@dataclass(frozen=True)
class Polytope:
    """The parameter box with its vertices in eq. (8) order."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        names = tuple(self.names)
        lower = readonly(np.atleast_1d(np.asarray(self.lower, dtype=float)).ravel())
        upper = readonly(np.atleast_1d(np.asarray(self.upper, dtype=float)).ravel())
        if len(set(names)) != len(names) or not all(isinstance(n, str) and n for n in names):
            raise ModelError(f"Polytope: expected distinct parameter names, found {names}")
        if lower.shape != (len(names),) or upper.shape != (len(names),):
            raise ModelError(
                f"Polytope: expected {len(names)} lower and upper bounds for {names}, found "
                f"{lower.size} and {upper.size}"
            )
        bad = [
            f"{n} ∈ [{lo:g}, {hi:g}]"
            for n, lo, hi in zip(names, lower, upper, strict=True)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi)
        ]
        if bad:
            raise ModelError(
                "Polytope: expected finite bounds with min < max, found " + "; ".join(bad)
            )
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)

    @cached_property
    def vertices(self) -> np.ndarray:
        """Vertex coordinates, shape (2^q, q)."""
        return vertex_coordinates(self.lower, self.upper)

    @property
    def n_vertices(self) -> int:
        """N = 2^q."""
        return 2 ** len(self.names)

    @property
    def center(self) -> np.ndarray:
        """The central point, where α_1 = … = α_N = 1/N."""
        return (np.asarray(self.lower) + np.asarray(self.upper)) / 2

    def alpha(self, theta: np.ndarray) -> np.ndarray:
        """α(θ) of eq. (8); see :func:`alpha_from_theta`."""
        return alpha_from_theta(theta, self.lower, self.upper, names=self.names)

    def interpolate(self, values: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Σ α_i(θ) V_i for vertex values V (N, ...), e.g. K(θ) of eq. (9).

        θ of shape (q,) gives one value; (M, q) gives M values.
        """
        alpha = self.alpha(theta)
        return np.tensordot(alpha, np.asarray(values, dtype=float), axes=(-1, 0))

    def vertex_theta(self, index: int) -> dict[str, float]:
        """Coordinates of vertex ``index`` (0-based) as {name: value}."""
        return {n: float(v) for n, v in zip(self.names, self.vertices[index], strict=True)}

    def vertex_label(self, index: int) -> str:
        """Human label, 1-based as in the paper: ``vertex 2 (E=40, R=0.1)``."""
        coords = ", ".join(f"{n}={v:g}" for n, v in self.vertex_theta(index).items())
        return f"vertex {index + 1} ({coords})"

    @property
    def labels(self) -> tuple[str, ...]:
        """Labels of all vertices."""
        return tuple(self.vertex_label(i) for i in range(self.n_vertices))


def box_points(
    poly: Polytope, per_axis: int, *, max_points: int = GRID_POINT_CAP
) -> tuple[np.ndarray, tuple[int, int, int] | None]:
    """The tensor grid of the box, or above ``max_points`` a sample that never builds it.

    Returns (θ points (M, q), None) for the tensor grid of ``per_axis`` points per
    parameter (endpoints included), else (θ points, (Sobol' points, vertices, edge
    midpoints)): 2^⌊log₂ max_points⌋ scrambled Sobol' points (seed 0, reproducible),
    every vertex and every edge midpoint of the box.
    """
    q = len(poly.names)
    per = max(per_axis, 2)
    lower, upper = np.asarray(poly.lower, dtype=float), np.asarray(poly.upper, dtype=float)
    if q * np.log2(per) <= np.log2(max(max_points, 1)) and per**q <= max_points:
        axes = [np.linspace(lo, hi, per) for lo, hi in zip(lower, upper, strict=True)]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=-1), None
    from scipy.stats import qmc

    m = max(int(np.floor(np.log2(max(max_points, 1)))), 0)
    unit = qmc.Sobol(d=q, scramble=True, seed=0).random_base2(m)
    sobol = lower + unit * (upper - lower)
    vertices = poly.vertices
    bits = (np.arange(vertices.shape[0])[:, None] >> np.arange(q)[None, :]) & 1
    centre = (lower + upper) / 2
    mids = []
    for j in range(q):
        edge = vertices[bits[:, j] == 0].copy()
        edge[:, j] = centre[j]
        mids.append(edge)
    edges = np.concatenate(mids, axis=0)
    th = np.clip(np.concatenate([vertices, edges, sobol], axis=0), lower, upper)
    return th, (int(sobol.shape[0]), int(vertices.shape[0]), int(edges.shape[0]))
