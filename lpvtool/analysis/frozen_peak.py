"""A frozen-θ lower bound on every L2 certificate that finds the peak, not just a grid point.

For θ frozen at any point of the box (an admissible trajectory), the closed loop is LTI and
its H∞ norm ‖G_θ‖∞ is a lower bound on every γ that any certificate, quadratic or
parameter-dependent, can give.  :func:`lpvtool.analysis.grid.frozen_hinf` takes the best grid
point; the peak of θ ↦ ‖G_θ‖∞ usually lies between grid points (the buck converter's at
E ≈ 2 V, R = 0.1 Ω, between the grid's E = 0 and E = 4).  :func:`frozen_peak` refines
the best grid points by a bounded local search:

- one parameter: golden-section search (Kiefer 1953) on the grid cell around each start;
- several: Nelder–Mead (Nelder and Mead 1965, with the standard coefficients 1, 2, ½, ½)
  from each start, its points kept in the box, with an initial simplex of one grid step.

Both are written here (a few lines each) so that ``check`` does not import
scipy.optimize, whose import costs more than the search itself.

At each point the norm is computed by the Hamiltonian iteration of :mod:`lpvtool.numerics.hinf`
(Bruinsma–Steinbuch).  The reported ``lower`` is σ_max(G_θ(jω)) actually attained at a
kept (θ, ω): a lower bound whatever the search does; the search only makes it tighter.
The search is local, so the result is a lower bound on the true frozen peak, never an
upper bound.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lpvtool.numerics.hinf import HinfResult, hinf_norm
from lpvtool.plant.model import LPVModel
from lpvtool.plant.polytope import Polytope, box_points

__all__ = ["FrozenPeak", "frozen_peak", "golden_section", "nelder_mead"]


@dataclass(frozen=True)
class FrozenPeak:
    """The largest frozen H∞ norm found: on the grid, then by local refinement.

    ``lower`` is attained (σ_max at ``at``, ``peak_frequency``), so every γ of every
    certificate is ≥ ``lower``; ``grid_lower`` is what the grid alone gave.  ``stable``
    is False when some frozen closed loop met was not Hurwitz (then ``lower`` is inf).
    """

    lower: float
    at: dict[str, float]
    peak_frequency: float
    grid_lower: float
    grid_at: dict[str, float]
    evaluations: int
    starts: int
    stable: bool = True

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "lower_bound": self.lower,
            "at": self.at,
            "peak_frequency": self.peak_frequency,
            "grid_lower_bound": self.grid_lower,
            "grid_at": self.grid_at,
            "evaluations": self.evaluations,
            "starts": self.starts,
            "stable": self.stable,
            "algorithm": "grid, then bounded local search (golden section for q = 1, "
            "Nelder–Mead otherwise) with the Hamiltonian iteration (Bruinsma–Steinbuch) at "
            "each point",
        }


def _closed_loop_norm(
    model: LPVModel,
    K: np.ndarray,
    theta: np.ndarray,
    controller: Polytope,
    schedule: Callable[[np.ndarray], np.ndarray] | None,
    rtol: float,
) -> HinfResult:
    """‖G_θ‖∞ of the true frozen closed loop, K(θ) = Σ α_i(ξ(θ)) K_i (eqs. 8–9)."""
    th = np.atleast_2d(theta)
    xi = schedule(th) if schedule is not None else th
    Kth = controller.interpolate(K, xi)[0]
    A = model.evaluate("A", th)[0] - model.evaluate("B", th)[0] @ Kth
    C = model.evaluate("C", th)[0] - model.evaluate("D", th)[0] @ Kth
    Bw, Dw = model.evaluate("Bw", th)[0], model.evaluate("Dw", th)[0]
    return hinf_norm(A, Bw, C, Dw, rtol=rtol, sample_time=model.domain.sample_time)


_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def golden_section(
    f: Callable[[float], float], a: float, b: float, *, xatol: float, maxiter: int
) -> None:
    """Minimise f on [a, b] by golden-section search (the caller keeps the best point)."""
    c, d = b - _GOLDEN * (b - a), a + _GOLDEN * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(maxiter):
        if b - a <= xatol:
            break
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - _GOLDEN * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + _GOLDEN * (b - a)
            fd = f(d)


def nelder_mead(
    f: Callable[[np.ndarray], float],
    simplex: np.ndarray,
    *,
    xatol: float,
    fatol: float,
    maxfev: int,
    stop: Callable[[], bool] = lambda: False,
) -> None:
    """Minimise f over [0, 1]^q by Nelder–Mead from ``simplex`` (q + 1 rows), clipped to the box.

    Reflection 1, expansion 2, contraction ½, shrink ½; stops when the simplex and its
    values are within ``xatol`` and ``fatol``, after ``maxfev`` evaluations, or when
    ``stop()`` says so.  The caller keeps the best point (see :func:`frozen_peak`).
    """

    def box(x: np.ndarray) -> np.ndarray:
        return np.clip(x, 0.0, 1.0)

    pts = [box(np.asarray(p, dtype=float)) for p in simplex]
    vals = [f(p) for p in pts]
    fev = len(pts)
    while fev < maxfev and not stop():
        order = np.argsort(vals)
        pts, vals = [pts[i] for i in order], [vals[i] for i in order]
        size = max(float(np.max(np.abs(p - pts[0]))) for p in pts[1:])
        spread = max(abs(v - vals[0]) for v in vals[1:])
        if size <= xatol and spread <= fatol:
            break
        centre = np.mean(pts[:-1], axis=0)
        xr = box(2.0 * centre - pts[-1])
        fr = f(xr)
        fev += 1
        if fr < vals[0]:
            xe = box(3.0 * centre - 2.0 * pts[-1])
            fe = f(xe)
            fev += 1
            pts[-1], vals[-1] = (xe, fe) if fe < fr else (xr, fr)
            continue
        if fr < vals[-2]:
            pts[-1], vals[-1] = xr, fr
            continue
        xc = box(centre + 0.5 * ((xr if fr < vals[-1] else pts[-1]) - centre))
        fc = f(xc)
        fev += 1
        if fc < min(fr, vals[-1]):
            pts[-1], vals[-1] = xc, fc
            continue
        for k in range(1, len(pts)):
            pts[k] = box(pts[0] + 0.5 * (pts[k] - pts[0]))
            vals[k] = f(pts[k])
            fev += 1


def frozen_peak(
    model: LPVModel,
    K: np.ndarray,
    *,
    per_axis: int = 11,
    starts: int = 3,
    max_evaluations: int = 150,
    controller: Polytope | None = None,
    schedule: Callable[[np.ndarray], np.ndarray] | None = None,
    rtol: float = 1e-7,
    points: np.ndarray | None = None,
) -> FrozenPeak:
    """The frozen H∞ peak over the box: grid, then a local search from the best points.

    Parameters
    ----------
    model
        The true plant.
    K
        Vertex gains K_i, interpolated over ``controller`` (default: the plant's box) at
        ξ = ``schedule``(θ) (default ξ = θ), exactly as :func:`lpvtool.analysis.grid.grid_data`.
    per_axis
        Grid points per axis (endpoints included); a sample above the cap (:func:`box_points`).
    starts
        How many of the best grid points start a local search.
    max_evaluations
        H∞ evaluations per local search.
    rtol
        Relative accuracy of each H∞ norm.
    points
        Start from these θ (rows) instead of the grid, e.g. the best point a grid
        already found (``per_axis`` then only sets the first step of the search).

    Raises
    ------
    UnsupportedDomain
        A discrete-time model: the norm is taken on the imaginary axis
        (:func:`lpvtool.numerics.hinf.hinf_norm` with the model's sample time).
    """
    poly = controller if controller is not None else model.polytope
    lo = np.asarray(model.polytope.lower, dtype=float)
    hi = np.asarray(model.polytope.upper, dtype=float)
    width = hi - lo
    names = model.parameter_names
    # the given points, or the tensor grid or above its cap a sample (11^10 is 193 GiB)
    given = None if points is None else np.atleast_2d(np.asarray(points, dtype=float))
    grid = box_points(model.polytope, per_axis)[0] if given is None else given
    count = 0

    def norm_at(theta: np.ndarray) -> HinfResult:
        nonlocal count
        count += 1
        return _closed_loop_norm(model, K, theta, poly, schedule, rtol)

    def where(theta: np.ndarray) -> dict[str, float]:
        return {n: float(v) for n, v in zip(names, theta, strict=True)}

    results = [norm_at(th) for th in grid]
    lowers = np.array([r.lower for r in results])
    g_best = int(np.argmax(lowers))
    grid_lower, grid_at = float(lowers[g_best]), where(grid[g_best])
    if not all(r.stable for r in results):
        bad = next(i for i, r in enumerate(results) if not r.stable)
        return FrozenPeak(
            float("inf"),
            where(grid[bad]),
            float("nan"),
            float("inf"),
            where(grid[bad]),
            count,
            0,
            stable=False,
        )
    best = (grid_lower, grid[g_best].copy(), float(results[g_best].peak_frequency))
    stable = True

    def objective(lam: np.ndarray) -> float:
        nonlocal best, stable
        theta = lo + np.clip(lam, 0.0, 1.0) * width
        r = norm_at(theta)
        if not r.stable:
            stable = False
            best = (float("inf"), theta, float("nan"))
            return -1e300
        if r.lower > best[0]:
            best = (float(r.lower), theta, float(r.peak_frequency))
        return -float(r.lower)

    step = 1.0 / max(per_axis - 1, 1)
    order = np.argsort(-lowers)[: max(starts, 0)]
    for idx in order:
        lam0 = (grid[idx] - lo) / np.where(width > 0, width, 1.0)
        if len(names) == 1:
            golden_section(
                lambda s: objective(np.array([s])),
                max(lam0[0] - step, 0.0),
                min(lam0[0] + step, 1.0),
                xatol=1e-6,
                maxiter=max_evaluations,
            )
        else:
            simplex = [lam0]
            for k in range(len(names)):
                v = lam0.copy()
                v[k] = v[k] + step if v[k] + step <= 1.0 else v[k] - step
                simplex.append(v)
            nelder_mead(
                objective,
                np.array(simplex),
                xatol=1e-6,
                fatol=1e-9 * max(grid_lower, 1e-300),
                maxfev=max_evaluations,
                stop=lambda: not stable,
            )
        if not stable:
            break
    lower, theta, omega = best
    return FrozenPeak(
        float(lower), where(theta), omega, grid_lower, grid_at, count, len(order), stable=stable
    )
