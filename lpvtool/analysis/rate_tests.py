"""Rate-bounded tests of ``check``: the PDLF conditions, their grid validation, the rate sweep.

The conditions and their proof are in :mod:`lpvtool.lmi.pdlf.solve`.  This module runs them on a
designed controller: the three tests (stability, LQ bound, L2 gain) at the spec's declared
rate bounds, each held against the true closed loop on the validation grid at every grid
point × every vertex of the rate box, and the sweep of γ against a scaling of the rates,
from frozen θ (scaling 0) to arbitrarily fast θ (a common P).

Every result carries the rate bounds it assumes (:class:`lpvtool.lmi.pdlf.solve.RateBox`); one
that assumes rates is never presented as holding for arbitrary θ(t).

The rates are per second (|dθ/dt| ≤ ρ) and P(θ) enters through dP/dt, so these are
continuous-time tests: each entry point refuses a discrete plant, whose rates are per step
(:func:`lpvtool.plant.time.require_domain`), except :func:`run_rate_check`, which runs the
discrete stability test with P(θ⁺) at the corners of the per-step rate polygons instead
(:func:`discrete_rate_check`, :mod:`lpvtool.lmi.pdlf.discrete`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from lpvtool.analysis.frozen_peak import FrozenPeak, frozen_peak
from lpvtool.analysis.rate_witness import candidate_points, rate_switching_witness
from lpvtool.analysis.witness import Witness
from lpvtool.lmi.conic.solve import SolverOptions
from lpvtool.lmi.families import BRL, LQ, LYAPUNOV, Family
from lpvtool.lmi.pdlf.floor import pdlf_floor
from lpvtool.lmi.pdlf.solve import (
    LyapunovForm,
    PdlfGridCheck,
    PdlfResult,
    RateBox,
    check_pdlf_on_grid,
    solve_pdlf,
)
from lpvtool.plant.model import LPVModel
from lpvtool.plant.remainder import require_no_remainder
from lpvtool.plant.time import require_domain

if TYPE_CHECKING:
    from lpvtool.lmi.pdlf.discrete import DiscretePdlf

__all__ = [
    "DEFAULT_REFINE_ROUNDS",
    "RateCheck",
    "RateOptions",
    "RateSweep",
    "RateTest",
    "SweepPoint",
    "rate_box",
    "discrete_rate_sweep",
    "rate_sweep",
    "rate_tests",
    "run_rate_check",
]

#: The PDLF tests, in report order: (name, family).
RATE_TESTS: tuple[tuple[str, Family], ...] = tuple(
    (f"{f.test_name}.rate_bounded", f) for f in (LYAPUNOV, LQ, BRL)
)


#: Adaptive subdivision rounds of the rate-bounded tests by default; the stop against the
#: floor (``tolerance``) usually ends them first.
DEFAULT_REFINE_ROUNDS = 10


@dataclass(frozen=True)
class RateOptions:
    """What the rate-bounded tests run.

    ``rates`` are the declared bounds (a parameter without one is arbitrarily fast);
    ``lyapunov`` the form of P(θ); ``cells``, ``refine``, ``max_cells`` and ``elevate``
    the relaxation (:func:`lpvtool.lmi.pdlf.solve.solve_pdlf`); ``max_lmis`` stops the
    refinement before an SDP with more LMIs (None: no limit); ``sweep`` the rate
    scalings of the sweep (empty: no sweep); ``tolerance`` where refinement stops against
    the floor (:func:`lpvtool.lmi.pdlf.floor.pdlf_floor`), computed when a grid is given.
    """

    rates: RateBox
    lyapunov: LyapunovForm = "affine"
    cells: int = 1
    refine: int = DEFAULT_REFINE_ROUNDS
    max_cells: int = 32
    elevate: int = 0
    sweep: tuple[float, ...] = ()
    max_lmis: int | None = None
    tolerance: float = 0.02

    @property
    def depends(self) -> tuple[int, ...]:
        """The parameters P(θ) depends on: the rate-bounded ones, none for ``common``."""
        return () if self.lyapunov == "common" else self.rates.bounded

    def __post_init__(self) -> None:
        if self.max_lmis is not None and self.max_lmis < 1:
            raise ValueError(f"max_lmis must be ≥ 1 or None, got {self.max_lmis}")
        if self.cells < 1 or self.refine < 0 or self.max_cells < 1 or self.elevate < 0:
            raise ValueError(
                "cells and max_cells must be ≥ 1, refine and elevate ≥ 0; got "
                f"{self.cells}, {self.max_cells}, {self.refine}, {self.elevate}"
            )
        for s in self.sweep:
            if not (s >= 0 and (np.isfinite(s) or s == float("inf"))):
                raise ValueError(f"a rate scaling must be ≥ 0 (or inf), got {s}")


@dataclass(frozen=True)
class RateTest:
    """One PDLF test and, when it holds a P(θ), its check on the true closed loop."""

    name: str
    result: PdlfResult
    grid: PdlfGridCheck | None = None
    #: a θ(t) within the rates measured to destabilise the loop (a refutation only when
    #: proven: a discrete plant's product of steps, :mod:`lpvtool.analysis.witness_discrete`)
    witness: Witness | None = None
    #: The PDLF floor on the grid × rate vertices (a necessary condition), if computed.
    floor: float | None = None

    @property
    def status(self) -> str:
        """The result's status, withdrawn to ``inconclusive`` when the grid refutes it."""
        if self.result.status == "certified" and self.grid is not None and not self.grid.passed:
            return "inconclusive"
        if self.refuted:
            return "refuted"
        return self.result.status

    @property
    def refuted(self) -> bool:
        """Whether a proven witness within the declared rates refutes this uncertified row."""
        return (
            self.witness is not None
            and self.witness.proven
            and self.witness.kind == "rate_switching"
            and self.result.status != "certified"
            and self.result.status != "not_applicable"
        )

    @property
    def message(self) -> str:
        """The result's message, with the grid's verdict when it refutes a certificate."""
        if self.result.status == "certified" and self.grid is not None and not self.grid.passed:
            at = ", ".join(f"{k}={v:g}" for k, v in self.grid.at.items())
            rate = ", ".join(f"d{k}/dt={v:g}" for k, v in self.grid.rate.items())
            return (
                f"BUG: the certificate fails on the true closed loop at ({at}) with ({rate}) "
                f"(largest scaled eigenvalue {self.grid.worst_scaled:.3e}); it is withdrawn. "
                f"Please report this. {self.result.message}"
            )
        if self.refuted:
            assert self.witness is not None
            return (
                f"refuted: {self.witness.claim} ({self.witness.how}), so no certificate at "
                f"these rates can exist; the LMI test: {self.result.message}"
            )
        if self.witness is not None and self.status != "certified":
            return f"{self.result.message}; measured, not a refutation: {self.witness.claim}"
        return self.result.message


def _require_continuous(model: LPVModel) -> None:
    require_domain(
        model.domain,
        supported=("continuous",),
        what="the rate-bounded tests (rates per second, dP/dt)",
    )
    require_no_remainder(model.remainder, what="the rate-bounded tests (PDLF)")


def _solve(
    model: LPVModel,
    K: np.ndarray,
    rates: RateBox,
    family: Family,
    options: RateOptions,
    *,
    Pi: np.ndarray | None,
    solver: SolverOptions,
    floor: float | None = None,
) -> PdlfResult:
    return solve_pdlf(
        model,
        K,
        rates,
        family=family,
        form=options.lyapunov,
        Pi=Pi,
        elevate=options.elevate,
        cells=options.cells,
        refine=options.refine,
        max_cells=options.max_cells,
        max_lmis=options.max_lmis,
        solver=solver,
        floor=floor,
        tolerance=options.tolerance,
    )


def rate_tests(
    model: LPVModel,
    K: np.ndarray,
    options: RateOptions,
    *,
    Pi: np.ndarray | None = None,
    solver: SolverOptions | None = None,
    grid: tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] | None = None,
) -> tuple[RateTest, ...]:
    """The three PDLF tests at the declared rates, each checked on ``grid`` when given.

    ``grid`` is (θ points, (A_cl, B_w, C_cl, D_w) of the true closed loop there), as
    :func:`lpvtool.analysis.grid.grid_data` gives them.
    """
    _require_continuous(model)
    solver = solver or SolverOptions()
    out = []
    for name, family in RATE_TESTS:
        floor = None
        if grid is not None and family.bound is not None:
            floor = pdlf_floor(
                model,
                grid[0],
                grid[1],
                family,
                options.rates,
                form=options.lyapunov,
                Pi=Pi,
                solver=solver,
            )
        res = _solve(model, K, options.rates, family, options, Pi=Pi, solver=solver, floor=floor)
        check = None
        if grid is not None and res.P is not None and res.status == "certified":
            check = check_pdlf_on_grid(model, grid[0], grid[1], res, Pi=Pi)
        out.append(RateTest(name, res, check, floor=floor))
    return tuple(out)


@dataclass(frozen=True)
class SweepPoint:
    """γ at one rate scaling: the rates assumed, and the certificate's status."""

    scale: float
    rates: RateBox
    status: str
    gamma: float | None
    message: str
    cells: int = 0

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form (scale inf: arbitrarily fast θ, a common P)."""
        return {
            "scale": self.scale if np.isfinite(self.scale) else "inf",
            "rates_assumed": self.rates.as_dict(),
            "rates_text": self.rates.describe(),
            "status": self.status,
            "gamma": self.gamma,
            "cells": self.cells,
            "message": self.message,
        }


@dataclass(frozen=True)
class RateSweep:
    """γ against the rate scaling: the curve from frozen θ to arbitrarily fast θ.

    ``frozen_lower`` is the frozen H∞ peak, a lower bound on every γ of the curve.
    """

    points: tuple[SweepPoint, ...]
    declared: RateBox
    frozen_lower: float | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "declared_rates": self.declared.as_dict(),
            "frozen_lower_bound": self.frozen_lower,
            "points": [p.as_dict() for p in self.points],
            "notes": list(self.notes),
        }


def rate_sweep(
    model: LPVModel,
    K: np.ndarray,
    options: RateOptions,
    *,
    solver: SolverOptions | None = None,
    frozen_lower: float | None = None,
) -> RateSweep:
    """γ_min of the L2 test at each scaling s of the declared rates (s·ρ_k per parameter).

    s = 0 is frozen θ (the rates 0, P still θ-dependent); s = inf is arbitrarily fast θ
    (a constant P; the point is added when absent, as the end of the curve).
    """
    _require_continuous(model)
    solver = solver or SolverOptions()
    scales = sorted(set(options.sweep) | {float("inf")})
    points = []
    for s in scales:
        if np.isfinite(s):
            rates = options.rates.scaled(s)
        else:
            rates = RateBox.arbitrary(options.rates.names)
        res = _solve(model, K, rates, BRL, options, Pi=None, solver=solver)
        points.append(_sweep_point(s, res.rates, res))
    return _sweep(points, options.rates, frozen_lower)


def _sweep_point(scale: float, rates: RateBox, res: PdlfResult | DiscretePdlf) -> SweepPoint:
    """One point of a sweep: the solve's status, its γ when certified, and its cells."""
    gamma = res.gamma if res.status == "certified" else None
    return SweepPoint(float(scale), rates, res.status, gamma, res.message, len(res.cells))


def _sweep(points: list[SweepPoint], rates: RateBox, frozen_lower: float | None) -> RateSweep:
    """The sweep, with a loud note if a certified γ lies below the proven frozen bound."""
    notes = []
    if frozen_lower is not None:
        low = [p for p in points if p.gamma is not None and p.gamma < frozen_lower * (1 - 1e-9)]
        if low:
            notes.append(
                "BUG: a certified γ lies below the frozen lower bound "
                f"{frozen_lower:.6g} at scaling {low[0].scale:g}; please report this"
            )
    return RateSweep(tuple(points), rates, frozen_lower, tuple(notes))


def discrete_rate_sweep(
    model: LPVModel,
    K: np.ndarray,
    options: RateOptions,
    *,
    solver: SolverOptions | None = None,
    frozen_lower: float | None = None,
) -> RateSweep:
    """:func:`rate_sweep` of a discrete plant: γ_min of (D-PDLF)'s ℓ2 row at s·(per-step rates).

    s = inf is an arbitrary θ[k] (every step across the whole box).
    """
    from lpvtool.lmi.pdlf.discrete import discrete_pdlf

    solver = solver or SolverOptions()
    rates = replace(options.rates, per_step=True)
    points = []
    for s in sorted(set(options.sweep) | {float("inf")}):
        at = (
            rates.scaled(s)
            if np.isfinite(s)
            else replace(RateBox.arbitrary(rates.names), per_step=True)
        )
        res = discrete_pdlf(
            model,
            K,
            at,
            cells=4 * options.cells,
            family="l2",
            max_lmis=options.max_lmis or 20_000,
            solver=solver,
        )
        points.append(_sweep_point(s, at, res))
    return _sweep(points, rates, frozen_lower)


def rate_box(names: Sequence[str], rates: Sequence[tuple[float, float] | None]) -> RateBox:
    """The rate box of a spec's parameters (None: arbitrarily fast)."""
    return RateBox(tuple(names), tuple(rates))


@dataclass(frozen=True)
class RateCheck:
    """The rate-bounded part of ``check``: its own rows, never counted in the verdict.

    ``tests`` at the declared ``rates``; ``frozen_peak`` the frozen H∞ lower bound that no
    γ may undercut; ``sweep`` when asked for; ``note`` says why nothing ran.
    """

    rates: RateBox
    tests: tuple[RateTest, ...] = ()
    frozen_peak: FrozenPeak | None = None
    sweep: RateSweep | None = None
    note: str | None = None


def discrete_rate_check(
    model: LPVModel,
    K: np.ndarray,
    options: RateOptions,
    *,
    Pi: np.ndarray | None = None,
    solver: SolverOptions | None = None,
    grid_per_axis: int = 11,
) -> RateCheck:
    """The rate-bounded tests of a discrete plant: (D-PDLF) at the per-step rates.

    Stability, the LQ bound J = Σ xᵀΠx ≤ β‖x₀‖², and the ℓ2 gain when the plant has
    disturbances and outputs.  P(θ) is piecewise multi-affine on
    4·``options.cells`` cells per axis.  A certified γ below the frozen ℓ2 peak (on the
    unit circle) is withdrawn as a bug, as in continuous time.
    """
    from lpvtool.errors import UnsupportedDomain
    from lpvtool.lmi.families import DBRL, DLQ, STEIN
    from lpvtool.lmi.pdlf.discrete import L2_THEOREM, LQ_THEOREM, THEOREM, discrete_pdlf

    require_no_remainder(model.remainder, what="the rate-bounded tests (PDLF)")
    rates = replace(options.rates, per_step=True)
    has_l2 = model.at_vertices("Bw").shape[2] > 0 and len(model.outputs) > 0
    rows = [("stability", STEIN, THEOREM), ("cost", DLQ, LQ_THEOREM)]
    rows += [("l2", DBRL, L2_THEOREM)] if has_l2 else []
    peak = None
    if has_l2:
        try:
            peak = frozen_peak(model, K, per_axis=max(grid_per_axis, 6))
        except UnsupportedDomain:
            peak = None
    lower = peak.lower if peak is not None and peak.stable else None
    tests = []
    for kind, family, theorem in rows:
        found = discrete_pdlf(
            model,
            K,
            rates,
            cells=4 * options.cells,
            family="l2" if kind == "l2" else "cost" if kind == "cost" else "stability",
            Pi=Pi,
            max_lmis=options.max_lmis or 20_000,
            solver=solver,
        )
        status, message = found.status, found.message
        if lower is not None and found.gamma is not None and found.gamma < lower * (1 - 1e-9):
            status = "inconclusive"
            message = (
                f"BUG: the certified γ = {found.gamma:.6g} is below the frozen ℓ2 peak "
                f"{lower:.6g}; it is withdrawn. Please report this. {message}"
            )
        applies = found.status != "not_applicable"
        result = PdlfResult(
            family=replace(family, pdlf_theorem=theorem),
            form=options.lyapunov,
            rates=rates,
            status=status,  # type: ignore[arg-type]
            message=message,
            gamma=found.gamma if status == "certified" else None,
            cost_bound=found.cost_bound if status == "certified" else None,
            margin=found.claim.objective
            if found.claim is not None and kind == "stability"
            else None,
            claim=found.claim,
            n_lmis=found.n_lmis,
            cells=found.cells,
            hypotheses=(("the closed-loop data multi-affine (B, D free of θ)", applies),),
        )
        tests.append(RateTest(f"{family.test_name}.rate_bounded", result))
    if any(t.status != "certified" for t in tests):
        from lpvtool.analysis.rate_witness import candidate_points, rate_switching_witness

        axes = [
            np.linspace(lo, hi, grid_per_axis)
            for lo, hi in zip(model.polytope.lower, model.polytope.upper, strict=True)
        ]
        mesh = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(axes))
        walk = rate_switching_witness(model, K, rates, candidate_points(model, (mesh, None)))
        tests = [replace(t, witness=walk) if t.status != "certified" else t for t in tests]
    note = (
        "discrete time: the per-step rate-bounded tests (D-PDLF), P(θ) and P(θ[k+1]) at the "
        "corners of the per-step rate polygons"
    )
    sweep = (
        discrete_rate_sweep(model, K, options, solver=solver, frozen_lower=lower)
        if options.sweep
        else None
    )
    return RateCheck(rates, tuple(tests), peak, sweep, note=note)


def run_rate_check(
    model: LPVModel,
    K: np.ndarray,
    options: RateOptions,
    *,
    Pi: np.ndarray | None = None,
    solver: SolverOptions | None = None,
    grid: tuple[np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] | None = None,
    grid_per_axis: int = 11,
    scheduled_on: Sequence[str] | None = None,
) -> RateCheck:
    """The PDLF tests, the frozen peak and (if asked) the sweep, for ``check``.

    ``scheduled_on`` names the controller's coordinates when they are not the plant's
    own parameters (a covering): the declared rates are those of θ, not of ξ(θ), so the
    tests are not run.  A certified γ below the frozen peak is withdrawn as a bug.
    """
    if model.domain.kind == "discrete" and scheduled_on is None:
        return discrete_rate_check(
            model, K, options, Pi=Pi, solver=solver, grid_per_axis=grid_per_axis
        )
    _require_continuous(model)
    if scheduled_on is not None:
        return RateCheck(
            options.rates,
            note="the controller is scheduled on ("
            + ", ".join(scheduled_on)
            + "), not on the parameters whose rates are declared; rate-bounded tests need "
            "the rates of the scheduling coordinates and are not run",
        )
    solver = solver or SolverOptions()
    peak = frozen_peak(model, K, per_axis=max(grid_per_axis, 6))
    lower = peak.lower if peak.stable else None
    tests = []
    for t in rate_tests(model, K, options, Pi=Pi, solver=solver, grid=grid):
        res = t.result
        if lower is not None and res.gamma is not None and res.status == "certified":
            if res.gamma < lower * (1 - 1e-9):
                res = replace(
                    res,
                    status="inconclusive",
                    message=f"BUG: the certified γ = {res.gamma:.6g} is below the frozen H∞ "
                    f"peak {lower:.6g}, which every γ must exceed; it is withdrawn. Please "
                    f"report this. {res.message}",
                )
                t = RateTest(t.name, res, t.grid, witness=t.witness, floor=t.floor)
        tests.append(t)
    if any(t.status != "certified" for t in tests):
        found = rate_switching_witness(model, K, options.rates, candidate_points(model, grid))
        tests = [replace(t, witness=found) if t.status != "certified" else t for t in tests]
    sweep = (
        rate_sweep(model, K, options, solver=solver, frozen_lower=lower) if options.sweep else None
    )
    return RateCheck(options.rates, tuple(tests), peak, sweep)
