"""Grid validation of certificates against the true closed loop, and frozen-θ analysis.

The LMI certificates are proofs over the vertex data; this module checks them
against what the controller actually does.  On a tensor grid of θ (``N`` points
per axis, endpoints included, so every vertex, edge, face and interior layer is
sampled) — or, when that grid would exceed :data:`GRID_POINT_CAP` points, on a
scrambled Sobol' sample of the box plus every vertex and every edge midpoint
(:func:`theta_points`) — it forms the true closed loop A(θ) − B(θ) K(θ), with
K(θ) = Σ α_i(θ) K_i evaluated exactly as the controller would (eq. 8–9), and

- evaluates the certified LMI (Lyapunov, LQ or bounded-real) with the returned
  Q at every point: a certified test whose LMI fails somewhere on the grid is a
  bug, never a pass;
- gives the eigenvalues of the frozen closed loop A_cl(θ): a necessary
  condition, so a frozen instability means no LPV certificate can exist.

Everything is vectorised over the grid; the frozen H∞ norms are solved only where
they can exceed the largest found so far (:func:`lpvtool.numerics.hinf.hinf_max_over`).

The closed loop on the grid is the same in every time domain (:class:`GridData` records
the plant's). The frozen-θ facts follow the domain: Re λ < 0 and the norm on the imaginary
axis in continuous time; the spectral radius ρ < 1 and the norm on the unit circle in
discrete time, with the instability proof of
:func:`lpvtool.numerics.interval64.prove_not_schur` and the lower bound ‖G(z)‖ at a proven
|z| ≥ 1. The grid check of an LMI certificate is a continuous-time one and refuses a
discrete plant (:func:`lpvtool.plant.time.require_domain`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from lpvtool.lmi.families import Family, get
from lpvtool.lmi.families.ops import Magnitude, MagnitudeArith
from lpvtool.numerics.arrays import eigenvalue_error_bounds, scaled_top_eigenvalues
from lpvtool.numerics.hinf import hinf_max_over
from lpvtool.plant.model import LPVModel
from lpvtool.plant.polytope import GRID_POINT_CAP, Polytope, box_points
from lpvtool.plant.time import CONTINUOUS, TimeDomain

if TYPE_CHECKING:
    import sympy

__all__ = [
    "GRID_POINT_CAP",
    "FrozenAnalysis",
    "FrozenRefutation",
    "FrozenHinf",
    "GridCheck",
    "GridData",
    "GridSampling",
    "check_on_grid",
    "frozen_analysis",
    "frozen_closed_loop_enclosure",
    "frozen_hinf",
    "frozen_hinf_lower_bound",
    "grid_data",
    "refute_frozen_stability",
    "grid_point_count",
    "theta_grid",
    "theta_points",
]

#: Most points of the tensor grid; above it, Sobol' points (this many) plus every
#: vertex and edge midpoint of the box are used instead.


def theta_grid(model: LPVModel, per_axis: int) -> np.ndarray:
    """The tensor grid, shape (per_axis^q, q), endpoints included."""
    p = model.polytope
    axes = [np.linspace(lo, hi, max(per_axis, 2)) for lo, hi in zip(p.lower, p.upper, strict=True)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=-1)


@dataclass(frozen=True)
class GridSampling:
    """Which points of the box were checked.

    ``kind == "tensor"``: the full tensor grid of ``per_axis`` points per parameter.
    ``kind == "sobol"``: the tensor grid would have had more than ``cap`` points, so
    ``sobol`` scrambled Sobol' points (seed 0, reproducible) plus all ``vertices`` and
    ``edge_midpoints`` of the box were used.
    """

    kind: str
    per_axis: int
    points: int
    cap: int
    sobol: int = 0
    vertices: int = 0
    edge_midpoints: int = 0

    def describe(self) -> str:
        """One sentence for reports."""
        if self.kind == "tensor":
            return f"tensor grid, {self.per_axis} points per parameter ({self.points} points)"
        return (
            f"the {self.per_axis}-per-axis grid would exceed {self.cap} points: "
            f"{self.sobol} scrambled Sobol' points, all {self.vertices} vertices and all "
            f"{self.edge_midpoints} edge midpoints ({self.points} points)"
        )

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "kind": self.kind,
            "per_axis": self.per_axis,
            "points": self.points,
            "cap": self.cap,
            "sobol": self.sobol,
            "vertices": self.vertices,
            "edge_midpoints": self.edge_midpoints,
            "description": self.describe(),
        }


def grid_point_count(q: int, per_axis: int, *, max_points: int = GRID_POINT_CAP) -> int:
    """How many points :func:`theta_points` gives for q parameters, without building them."""
    per = max(per_axis, 2)
    if q * np.log2(per) <= np.log2(max(max_points, 1)) and per**q <= max_points:
        return int(per**q)
    sobol = 2 ** max(int(np.floor(np.log2(max(max_points, 1)))), 0)
    return int(sobol + 2**q + q * 2 ** (q - 1))


def theta_points(
    model: LPVModel, per_axis: int, *, max_points: int = GRID_POINT_CAP
) -> tuple[np.ndarray, GridSampling]:
    """The tensor grid, or above ``max_points`` a Sobol' sample plus vertices and edge midpoints."""
    th, sample = box_points(model.polytope, per_axis, max_points=max_points)
    if sample is None:
        return th, GridSampling("tensor", per_axis, int(th.shape[0]), max_points)
    return th, GridSampling("sobol", per_axis, int(th.shape[0]), max_points, *sample)


@dataclass(frozen=True)
class GridData:
    """The true closed loop on the grid: A_cl = A − B K(θ), C_cl = C − D K(θ), B_w, D_w.

    ``domain`` is the plant's time domain: A_cl maps x to ẋ or to x[k+1].
    """

    theta: np.ndarray
    per_axis: int
    A: np.ndarray
    Bw: np.ndarray
    C: np.ndarray
    Dw: np.ndarray
    sampling: GridSampling | None = None
    domain: TimeDomain = CONTINUOUS


def grid_data(
    model: LPVModel,
    K: np.ndarray,
    per_axis: int,
    *,
    controller: Polytope | None = None,
    schedule: Callable[[np.ndarray], np.ndarray] | None = None,
    max_points: int = GRID_POINT_CAP,
) -> GridData:
    """Evaluate the true closed loop on a grid of the plant's own parameters θ.

    ``model`` is the true plant.  The controller interpolates K over the
    ``controller`` polytope (default: the plant's box) at ξ = ``schedule``(θ)
    (default: ξ = θ), exactly as it would run: K(θ) = Σ α_i(ξ(θ)) K_i.
    """
    th, sampling = theta_points(model, per_axis, max_points=max_points)
    poly = controller if controller is not None else model.polytope
    xi = schedule(th) if schedule is not None else th
    Kth = poly.interpolate(K, xi)  # (M, m, n), K = Σ α_i(ξ) K_i
    A = model.evaluate("A", th) - model.evaluate("B", th) @ Kth
    C = model.evaluate("C", th) - model.evaluate("D", th) @ Kth
    return GridData(
        th,
        per_axis,
        A,
        model.evaluate("Bw", th),
        C,
        model.evaluate("Dw", th),
        sampling,
        model.domain,
    )


def _lmi_on_grid(
    family: Family, g: GridData, Q: np.ndarray, Pi: np.ndarray | None, gamma: float | None
) -> tuple[np.ndarray, np.ndarray]:
    """LMI matrices F(θ) and entrywise magnitudes for the rounding bound, (M, k, k)."""
    m_pts = g.A.shape[0]

    def eye(size: int, weight: float | None) -> Magnitude:
        w = 1.0 if weight is None else weight
        F, M = np.zeros((m_pts, size, size)), np.zeros((m_pts, size, size))
        idx = np.arange(size)
        F[:, idx, idx] = -w
        M[:, idx, idx] = w
        return Magnitude(F, M)

    g2 = None
    if family.has_gamma:
        assert gamma is not None
        # (23) only gets easier as γ grows: checking at a γ capped below float overflow is
        # a sufficient test for every larger γ.
        g2 = min(gamma, 1e150) ** 2
    F, Mg = family.batched(_GridArith(eye, g, Q), Pi=Pi, g=g2)
    return F, Mg


class _GridArith(MagnitudeArith):
    """The grid's data at every point, and its products with Q, with their magnitudes."""

    def __init__(self, eye: Callable[[int, float | None], Magnitude], g: GridData, Q: np.ndarray):
        super().__init__(eye)
        self.g, self.Q = g, Q

    def data(self, name: str) -> Magnitude:
        M = getattr(self.g, name)
        return Magnitude(M, np.abs(M))

    def product(self, name: str) -> Magnitude:
        M = getattr(self.g, name)
        return Magnitude(M @ self.Q, np.abs(M) @ np.abs(self.Q))

    def decision(self, weight: float) -> Magnitude:
        shape = (self.g.A.shape[0], *self.Q.shape)
        Q = np.broadcast_to(weight * self.Q, shape)
        return Magnitude(Q, np.abs(Q))

    def zeros(self, rows: int, cols: int) -> Magnitude:
        Z = np.zeros((self.g.A.shape[0], rows, cols))
        return Magnitude(Z, Z)


@dataclass(frozen=True)
class GridCheck:
    """The certified LMI evaluated with its Q on the true closed loop over the grid.

    ``worst_scaled`` is the largest eigenvalue after an exact power-of-two
    diagonal scaling (so it is comparable across points), ``worst_eigenvalue``
    the unscaled one at the same point, ``bound`` the rounding allowance there.
    """

    passed: bool
    points: int
    per_axis: int
    worst_eigenvalue: float
    worst_scaled: float
    bound: float
    at: dict[str, float]
    sampling: GridSampling | None = None

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form (``sampling`` only when the points were sampled)."""
        out: dict[str, object] = {
            "passed": self.passed,
            "points": self.points,
            "per_axis": self.per_axis,
            "worst_eigenvalue": self.worst_eigenvalue,
            "worst_scaled_eigenvalue": self.worst_scaled,
            "rounding_bound": self.bound,
            "at": self.at,
        }
        if self.sampling is not None and self.sampling.kind != "tensor":
            out["sampling"] = self.sampling.as_dict()
        return out


def check_on_grid(
    model: LPVModel,
    g: GridData,
    family: Family | str,
    Q: np.ndarray,
    *,
    Pi: np.ndarray | None = None,
    gamma: float | None = None,
) -> GridCheck:
    """Evaluate a certificate's LMI at every grid point of the true closed loop.

    The family must prove for the model's time domain (the Stein and discrete forms on a
    discrete plant, :mod:`lpvtool.lmi.families.discrete`).
    """
    family = get(family)
    family.require(model.domain)
    F, Mg = _lmi_on_grid(family, g, Q, Pi, gamma)
    F, lam, bound = scaled_top_eigenvalues(F, Mg, terms=4)
    worst = int(np.argmax(lam + bound))
    raw = float(np.linalg.eigvalsh(F[worst])[-1])
    at = {n: float(v) for n, v in zip(model.parameter_names, g.theta[worst], strict=True)}
    passed = bool(np.all(lam < bound))  # a violation must exceed rounding to count
    return GridCheck(
        passed,
        int(len(lam)),
        g.per_axis,
        raw,
        float(lam[worst]),
        float(bound[worst]),
        at,
        g.sampling,
    )


@dataclass(frozen=True)
class FrozenAnalysis:
    """Eigenvalues of A_cl(θ) for θ frozen at each grid point (a necessary condition)."""

    stable: bool
    max_real_part: float
    at: dict[str, float]
    points: int
    unstable: bool = False  # clearly: max Re λ above the tolerance, not just near 0
    error_bound: float = 0.0  # the eigenvalue error bound at the worst point
    sampling: GridSampling | None = None
    #: A discrete plant's largest spectral radius ρ(A_cl) at ``at`` (what decides there:
    #: Schur stable iff ρ < 1); None for a continuous plant (max Re λ decides).
    spectral_radius: float | None = None

    def measure_text(self) -> str:
        """``max Re λ = …`` or, for a discrete plant, ``spectral radius ρ = …``."""
        if self.spectral_radius is None:
            return f"max Re λ = {self.max_real_part:.4g}"
        return f"spectral radius ρ = {self.spectral_radius:.6g}"

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form (``sampling`` only when the points were sampled)."""
        out: dict[str, object] = {
            "stable": self.stable,
            "unstable": self.unstable,
            "max_real_part": self.max_real_part,
            "at": self.at,
            "points": self.points,
            "error_bound": self.error_bound,
            "evaluation": "float64 on the grid (a screen; refutations are re-evaluated on "
            "interval enclosures)",
        }
        if self.spectral_radius is not None:
            out["spectral_radius"] = self.spectral_radius
            out["criterion"] = "discrete time: Schur stable iff the spectral radius ρ < 1"
        if self.sampling is not None and self.sampling.kind != "tensor":
            out["sampling"] = self.sampling.as_dict()
        return out


def frozen_analysis(model: LPVModel, g: GridData) -> FrozenAnalysis:
    """Worst real part (discrete: spectral radius) of the frozen closed loop's eigenvalues."""
    eig, tol = eigenvalue_error_bounds(g.A)
    if not model.domain.is_continuous:
        return _frozen_schur(model, g, eig, tol)
    re = eig.real.max(axis=1)
    worst = int(np.argmax(re))
    at = {n: float(v) for n, v in zip(model.parameter_names, g.theta[worst], strict=True)}
    # Within the error bound a real part is neither called stable nor unstable (marginal).
    stable = bool(np.all(re < -tol))
    unstable = bool(np.any(re > tol))
    return FrozenAnalysis(
        stable, float(re[worst]), at, int(len(re)), unstable, float(tol[worst]), g.sampling
    )


def _frozen_schur(model: LPVModel, g: GridData, eig: np.ndarray, tol: np.ndarray) -> FrozenAnalysis:
    """Discrete time: ρ(A_cl(θ)) against 1, with the same eigenvalue error bound.

    |λ| is 1-Lipschitz in λ, so an error bound on λ bounds the error of |λ|.
    """
    rho = np.abs(eig).max(axis=1)
    worst = int(np.argmax(rho))
    at = {n: float(v) for n, v in zip(model.parameter_names, g.theta[worst], strict=True)}
    stable = bool(np.all(rho - 1.0 < -tol))
    unstable = bool(np.any(rho - 1.0 > tol))
    return FrozenAnalysis(
        stable,
        float(eig[worst].real.max()),
        at,
        int(len(rho)),
        unstable,
        float(tol[worst]),
        g.sampling,
        spectral_radius=float(rho[worst]),
    )


@dataclass(frozen=True)
class FrozenHinf:
    """‖G_zw‖∞ of the frozen closed loop at each grid point.

    Its maximum is a lower bound on every γ that any certificate can give
    (θ constant is an admissible trajectory), so γ_certified / γ_frozen measures
    the conservatism of the certificate.
    """

    max_norm: float
    at: dict[str, float]
    peak_frequency: float
    points: int
    lower: float = 0.0  # σ_max(G(jω)) attained there, in float64: an estimate of the bound
    refined: bool = False  # the grid's best point was improved by a local search
    #: The proven lower bound on any γ: ‖G(jω)‖ at ``proven_at`` (the peak moved into the
    #: declared box) by interval arithmetic, rounded down (:func:`frozen_hinf_lower_bound`);
    #: None when it was not evaluated.
    proven: float | None = None
    proven_at: dict[str, float] | None = None
    #: A discrete plant's Ts: the norm is on the unit circle, ``peak_frequency`` ω in
    #: [0, π/Ts] rad/s (z = e^{jωTs}); None: the imaginary axis.
    sample_time: float | None = None

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        out = self._parts()
        if self.sample_time is not None:
            out["sample_time"] = self.sample_time
            out["algorithm"] = (
                f"{out['algorithm']}; discrete time: the norm on the unit circle, through the "
                "Cayley map z = (1 + s)/(1 − s), the peak re-evaluated at z = e^{jωTs}"
            )
        return out

    def _parts(self) -> dict[str, object]:
        return {
            "max_norm": self.max_norm,
            "lower_bound": self.proven,
            "lower_bound_at": self.proven_at,
            "attained": self.lower,
            "at": self.at,
            "peak_frequency": self.peak_frequency,
            "points": self.points,
            "algorithm": "Hamiltonian iteration (Bruinsma–Steinbuch), per grid point"
            + (", then a bounded local search from the best point" if self.refined else ""),
        }


def frozen_hinf(model: LPVModel, g: GridData, *, rtol: float = 1e-6) -> FrozenHinf:
    """Largest H∞ norm z ← w of the frozen closed loop over the grid (inf if unstable).

    ``rtol`` is the relative accuracy of each norm (:func:`lpvtool.numerics.hinf.hinf_norm`);
    points that cannot beat the maximum found so far are not solved
    (:func:`lpvtool.numerics.hinf.hinf_max_over`).
    """
    k, r = hinf_max_over(g.A, g.Bw, g.C, g.Dw, rtol=rtol, sample_time=model.domain.sample_time)
    at = {n: float(v) for n, v in zip(model.parameter_names, g.theta[k], strict=True)}
    return FrozenHinf(
        float(r.norm),
        at,
        float(r.peak_frequency),
        int(len(g.theta)),
        float(r.lower),
        sample_time=model.domain.sample_time,
    )


@dataclass(frozen=True)
class FrozenRefutation:
    """Whether the frozen closed loop at one θ is proven unstable on interval enclosures.

    The plant's matrices, the controller's α(ξ(θ)) and K(θ) = Σ α_i K_i and the
    product B K are enclosed in intervals (:mod:`lpvtool.numerics.intervals`), the same
    evaluation as the certificates.  ``proven`` means that every matrix of that
    enclosure has an eigenvalue with Re λ > 0, by the inertia theorem
    (:func:`lpvtool.numerics.interval64.prove_unstable`; ``how`` says how or why not): a frozen
    instability, so no LPV certificate can exist.  ``max_real_part`` and ``bound`` (the
    eigenvalue error estimate of :func:`lpvtool.numerics.arrays.eigenvalue_error_bounds`) are the
    float64 picture, for the message only.
    """

    proven: bool
    at: dict[str, float]
    max_real_part: float
    bound: float
    how: str = ""
    #: Discrete plants: the float64 spectral radius at ``at`` (the proof is |λ| > 1); None
    #: for continuous ones (Re λ > 0).
    spectral_radius: float | None = None

    def measure_text(self) -> str:
        """``max Re λ ≈ …`` or, for a discrete plant, ``ρ ≈ …``, in float64."""
        if self.spectral_radius is None:
            return f"max Re λ ≈ {self.max_real_part:.4g}"
        return f"spectral radius ρ ≈ {self.spectral_radius:.6g}"

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        out: dict[str, object] = {
            "proven": self.proven,
            "at": self.at,
            "max_real_part": self.max_real_part,
            "error_bound": self.bound,
            "proof": self.how,
            "evaluation": "interval enclosures (arb balls, 170 bits) of A, B, α and K",
        }
        if self.spectral_radius is not None:
            out["spectral_radius"] = self.spectral_radius
        return out


def _is_exact(value: object) -> bool:
    from lpvtool.numerics.exact import Exact

    return isinstance(value, Exact)


def frozen_closed_loop_enclosure(
    plant: LPVModel,
    theta: np.ndarray,
    K: np.ndarray,
    *,
    controller: Polytope,
    schedule: Sequence[sympy.Expr] | None = None,
) -> dict[str, np.ndarray]:
    """Interval enclosures of A_cl, B_w, C_cl, D_w of the frozen closed loop at one θ.

    A plant with a remainder (:mod:`lpvtool.plant.remainder`) has each matrix widened by it,
    so that a refutation proven on these enclosures holds for the true plant.

    ``schedule`` gives ξ(θ) as expressions of the plant's parameters (None: ξ = θ);
    K(θ) = Σ α_i(ξ) K_i with α of eq. (8) over the ``controller`` box.  A model with a
    remainder (a discretised plant) has each matrix widened by it, on the model of the
    cell that holds θ when it has cells: the enclosures hold the true plant's matrices.
    """
    from lpvtool.numerics.intervals import IV, IV_OPS, enclose

    point = np.asarray(theta, dtype=float)
    local = next(
        (
            c
            for c in plant.cells
            if np.all(point >= c.polytope.lower) and np.all(point <= c.polytope.upper)
        ),
        plant,
    )  # a zoh model's cell that holds θ: its own polynomial and remainder
    enc = {n: local.enclose_at(n, point)[0] for n in plant.matrices}
    if local.remainder is not None and not local.remainder.is_zero:  # the true plant is within it
        for n in enc:
            bound = local.remainder.bound(n, enc[n].shape)
            if np.any(bound):
                pm = np.empty(bound.shape, dtype=object)
                for idx, v in np.ndenumerate(bound):
                    pm[idx] = IV.mpf([-float(v), float(v)])
                enc[n] = enc[n] + pm
    if schedule is None:
        xi = [IV.mpf(float(v)) for v in point]
    elif all(_is_exact(e) for e in schedule):  # python-flint values: arb balls, no sympy
        at = dict(zip(plant.parameter_names, (float(v) for v in point), strict=True))
        xi = [e.enclose(at) for e in schedule]
    else:
        box = {s: IV.mpf(float(v)) for s, v in zip(plant.symbols, point, strict=True)}
        by_name = {str(s): s for s in plant.symbols}
        xi = [
            enclose(
                e.xreplace({f: by_name[str(f)] for f in e.free_symbols if str(f) in by_name}), box
            )
            for e in schedule
        ]
    s = [
        (x - IV.mpf(float(lo))) / (IV.mpf(float(hi)) - IV.mpf(float(lo)))
        for x, lo, hi in zip(xi, controller.lower, controller.upper, strict=True)
    ]
    n_rows, n_cols = K.shape[1], K.shape[2]
    K_iv = np.full((n_rows, n_cols), IV.mpf(0), dtype=object)
    for i in range(controller.n_vertices):
        weight = IV.mpf(1)
        for j, sj in enumerate(s):
            weight = weight * (sj if (i >> j) & 1 else 1 - sj)
        K_iv = K_iv + IV_OPS.const(K[i]) * weight
    return {
        "A": enc["A"] - np.dot(enc["B"], K_iv),
        "Bw": enc["Bw"],
        "C": enc["C"] - np.dot(enc["D"], K_iv),
        "Dw": enc["Dw"],
    }


def refute_frozen_stability(
    plant: LPVModel,
    theta: np.ndarray,
    K: np.ndarray,
    *,
    controller: Polytope,
    schedule: Sequence[sympy.Expr] | None = None,
) -> FrozenRefutation:
    """Try to prove the frozen closed loop at θ unstable, on interval enclosures.

    Continuous time: an eigenvalue with Re λ > 0
    (:func:`~lpvtool.numerics.interval64.prove_unstable`); discrete time: one with |λ| > 1
    (:func:`~lpvtool.numerics.interval64.prove_not_schur`).
    """
    from lpvtool.numerics.interval64 import Interval, prove_not_schur, prove_unstable
    from lpvtool.numerics.intervals import mid_rad

    discrete = not plant.domain.is_continuous
    enc = frozen_closed_loop_enclosure(plant, theta, K, controller=controller, schedule=schedule)
    mid, rad = mid_rad(enc["A"])
    at = {n: float(v) for n, v in zip(plant.parameter_names, theta, strict=True)}
    if not (np.all(np.isfinite(mid)) and np.all(np.isfinite(rad))):
        return FrozenRefutation(False, at, float("nan"), float("inf"))
    eigs, bound = eigenvalue_error_bounds(mid[None], float(np.linalg.norm(rad)))
    worst = float(np.max(eigs[0].real))
    rho = float(np.max(np.abs(eigs[0]))) if discrete else None
    proof = (prove_not_schur if discrete else prove_unstable)(Interval(mid, rad))
    return FrozenRefutation(proof.proven, at, worst, float(bound[0]), proof.how, rho)


def frozen_hinf_lower_bound(
    plant: LPVModel,
    theta: np.ndarray,
    omega: float,
    K: np.ndarray,
    *,
    controller: Polytope,
    schedule: Sequence[sympy.Expr] | None = None,
) -> float:
    """A rigorous lower bound on ‖G(jω)‖ of the frozen closed loop at θ (0.0 if none).

    G(z) = C (zI − A)⁻¹ B_w + D_w at z = x + jy with every matrix enclosed in intervals
    (:func:`frozen_closed_loop_enclosure`); (zI − A) X = B_w is solved as the real
    system [[xI − A, −yI], [yI, xI − A]] [X_r; X_i] = [B_w; 0] by interval Gaussian
    elimination.  For the real unit vector v of the float SVD, ‖G v‖ ≤ ‖G‖, and its
    lower end is the bound.  Continuous time: z = jω.  Discrete time: z is the float
    point (cos ωTs, sin ωTs), moved outward until x² + y² ≥ 1 holds in exact rational
    arithmetic; a bound there bounds the ℓ2 gain, since any certificate of γ makes the
    frozen loop Schur stable and then sup over |z| ≥ 1 of σ_max(G(z)) is the norm on the
    unit circle (the maximum modulus principle; G is analytic on |z| ≥ 1, ∞ included).
    """
    from lpvtool.numerics.intervals import IV, lower, mid_rad

    enc = frozen_closed_loop_enclosure(plant, theta, K, controller=controller, schedule=schedule)
    A, Bw, C, Dw = (enc[n] for n in ("A", "Bw", "C", "Dw"))
    n, nw = A.shape[0], Bw.shape[1]
    x, y = (
        (0.0, float(omega))
        if plant.domain.is_continuous
        else _outside_unit_circle(float(omega) * float(plant.domain.sample_time or 0.0))
    )
    w, re = IV.mpf(y), IV.mpf(x)
    eye = np.array([[IV.mpf(1 if i == j else 0) for j in range(n)] for i in range(n)])
    M = np.block([[eye * re - A, -(eye * w)], [eye * w, eye * re - A]])
    rhs = np.vstack([Bw, np.full((n, nw), IV.mpf(0), dtype=object)])
    X = _interval_solve(M, rhs)
    if X is None:
        return 0.0
    Gr, Gi = np.dot(C, X[:n]) + Dw, np.dot(C, X[n:])
    Gr_mid, Gi_mid = mid_rad(Gr)[0], mid_rad(Gi)[0]
    if not (np.all(np.isfinite(Gr_mid)) and np.all(np.isfinite(Gi_mid))):
        return 0.0
    _, _, vh = np.linalg.svd(Gr_mid + 1j * Gi_mid)
    best = 0.0
    for part in (vh[0].real, vh[0].imag):
        norm = float(np.linalg.norm(part))
        if norm == 0:
            continue
        v = [IV.mpf(float(x)) for x in part]
        sq = IV.mpf(0)
        for g in (Gr, Gi):
            for k in range(g.shape[0]):
                sq = sq + sum((g[k, j] * v[j] for j in range(nw)), IV.mpf(0)) ** 2
        if not sq >= 0:
            continue
        vnorm = IV.sqrt(sum((x * x for x in v), IV.mpf(0)))
        # the lower end, rounded down to a float
        best = max(best, lower(IV.sqrt(sq) / vnorm))
    return best


def _outside_unit_circle(phi: float) -> tuple[float, float]:
    """Floats (x, y) near (cos φ, sin φ) with x² + y² ≥ 1 exactly (checked in fractions)."""
    from fractions import Fraction

    x, y = math.cos(phi), math.sin(phi)
    while Fraction(x) ** 2 + Fraction(y) ** 2 < 1:
        x = float(np.nextafter(x, math.copysign(math.inf, x)))
        y = float(np.nextafter(y, math.copysign(math.inf, y)))
    return x, y


def _interval_solve(M: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
    """Enclose the solution of M X = rhs (interval objects) by Gaussian elimination, or None."""
    from lpvtool.numerics.intervals import mid_rad

    M, rhs = M.copy(), rhs.copy()
    size = M.shape[0]
    for k in range(size):
        mags = np.abs(mid_rad(M[k:, k])[0])
        if not np.all(np.isfinite(mags)) or mags.max(initial=0.0) == 0:
            return None
        p = k + int(np.argmax(mags))
        if p != k:
            M[[k, p]], rhs[[k, p]] = M[[p, k]], rhs[[p, k]]
        pivot = M[k, k]
        if not (pivot > 0 or pivot < 0):
            return None
        for i in range(k + 1, size):
            factor = M[i, k] / pivot
            M[i, k:] = M[i, k:] - M[k, k:] * factor
            rhs[i] = rhs[i] - rhs[k] * factor
    X = np.empty(rhs.shape, dtype=object)
    for i in range(size - 1, -1, -1):
        acc = rhs[i] - (np.dot(M[i, i + 1 :], X[i + 1 :]) if i + 1 < size else 0)
        X[i] = acc / M[i, i]
    _, rad = mid_rad(X)
    return X if np.all(np.isfinite(rad)) else None
