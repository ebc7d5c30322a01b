"""The test under actuator limits: the certified linear region of each equilibrium.

With ``input_bounds`` declared, ``check`` adds, beside its main tests (it does not change
the verdict: another property), the largest ellipsoid E(Q) around each equilibrium of the
spec's scenarios inside which the controller never leaves the bounds and the closed loop
converges for arbitrary θ(t) (:mod:`lpvtool.lmi.invariant_ellipsoid`, eqs. E1–E2; on a
discrete-time plant (E1d), the Stein inequality, for arbitrary θ[k], with the enclosures
widened by the model's remainder if it has one).

The equilibrium is the scenario's own:

- ``regulation``: x_eq = 0, u_eq = 0 (A(θ)·0 + B(θ)·0 = 0 for every θ);
- ``tracking2`` (u = u_d − K(θ)(x − x_d), Fig. 8 and eq. 34) with measured scheduling:
  x_eq = x_d and u_eq = u_d(θ), the exact solution of 0 = A(θ) x_d + B(θ) u_d(θ) that
  the simulated controller computes. It is proven exact on the whole box in the exact
  layer (python-flint): the rows of B that are identically zero must have
  (A(θ) x_d)_r ≡ 0, the others (as many as inputs, one input) give
  u_d(θ) = −(A(θ) x_d)_s / b_s(θ). Its range over the box is enclosed by arb on a
  subdivision of the box, and ū_j = min(u_hi − max u_d, min u_d − u_lo);
- ``tracking1`` and ``tracking3``: other control laws (eq. 33's reference model, eq.
  35's integrator); not covered, the reason is reported.

Then, for each scenario of that equilibrium, whether its x0 lies in the region, proven
in rational arithmetic: ρ = (x0 − x_eq)ᵀ Q⁻¹ (x0 − x_eq) ≤ 1, and √ρ, the factor by which
the region would have to grow to reach x0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import product
from typing import Any

import numpy as np

from lpvtool.design import VertexGains
from lpvtool.errors import SpecError
from lpvtool.lmi.conic.solve import SolverOptions
from lpvtool.lmi.invariant_ellipsoid import (
    DISCRETE_THEOREM,
    THEOREM,
    EllipsoidResult,
    ellipsoid_level,
    largest_invariant_ellipsoid,
    region_conditions,
    region_problem,
)
from lpvtool.plant.model import LPVModel
from lpvtool.spec.types import ConditionRequest

__all__ = [
    "ActuatorCheck",
    "ActuatorRegion",
    "Equilibrium",
    "Placement",
    "RegionGains",
    "RegionSize",
    "actuator_check",
    "input_room",
    "placement",
    "region_size",
    "scenario_equilibria",
]

#: Cells of the subdivision on which u_d(θ) is enclosed, at most.
UD_CELLS = 4096


@dataclass(frozen=True)
class Equilibrium:
    """x_eq, and the range [u_lo, u_hi] of u_eq(θ) over the box (equal when constant)."""

    label: str
    x_eq: np.ndarray
    u_lo: np.ndarray
    u_hi: np.ndarray
    how: str
    scenarios: tuple[str, ...] = ()


@dataclass(frozen=True)
class RegionSize:
    """Semi-axes √λ(Q) (largest first) with their directions, the largest ball, the volume."""

    semi_axes: tuple[float, ...]
    axes: tuple[tuple[float, ...], ...]
    ball_radius: float
    volume: float
    volume_ratio: float | None  # vol E(Q) / vol(state box); None without a state box
    box_note: str

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "semi_axes": list(self.semi_axes),
            "axes": [list(a) for a in self.axes],
            "ball_radius": self.ball_radius,
            "volume": self.volume,
            "volume_ratio": self.volume_ratio,
            "box_note": self.box_note,
        }


@dataclass(frozen=True)
class Placement:
    """Whether a scenario's x0 lies in the region: ρ = (x0 − x_eq)ᵀ Q⁻¹ (x0 − x_eq)."""

    scenario: str
    inside: bool
    level: float  # √ρ: ≤ 1 inside; the factor the region must grow by to reach x0
    message: str

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "scenario": self.scenario,
            "inside": self.inside,
            "level": self.level,
            "message": self.message,
        }


@dataclass(frozen=True)
class RegionGains:
    """Gains synthesised so that the region contains the scenarios' x0 (not the run's gains)."""

    scenarios: tuple[str, ...]
    status: str  # that region's status (certified: every x0 proven inside), or "infeasible"
    message: str
    K: np.ndarray | None = None
    levels: tuple[float, ...] = ()

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "scenarios": list(self.scenarios),
            "status": self.status,
            "message": self.message,
            "gains": None if self.K is None else self.K.tolist(),
            "x0_levels": list(self.levels),
        }


@dataclass(frozen=True)
class ActuatorRegion:
    """One equilibrium's region: its half-widths ū, the ellipsoid, its size and x0s."""

    equilibrium: Equilibrium
    u_bar: np.ndarray
    result: EllipsoidResult
    size: RegionSize | None = None
    placements: tuple[Placement, ...] = ()
    #: When some x0 lies outside: gains whose certified region contains them all, or why not.
    synthesis: RegionGains | None = None
    #: The region of attraction of the saturated loop (generalised sector condition).
    saturated: EllipsoidResult | None = None
    saturated_size: RegionSize | None = None

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        eq = self.equilibrium
        return {
            "equilibrium": eq.label,
            "scenarios": list(eq.scenarios),
            "x_eq": eq.x_eq.tolist(),
            "u_eq_range": [eq.u_lo.tolist(), eq.u_hi.tolist()],
            "equilibrium_proof": eq.how,
            "u_bar": self.u_bar.tolist(),
            **self.result.as_dict(),
            "size": None if self.size is None else self.size.as_dict(),
            "x0": [p.as_dict() for p in self.placements],
            "synthesis": None if self.synthesis is None else self.synthesis.as_dict(),
            "saturated": None if self.saturated is None else self.saturated.as_dict(),
            "saturated_size": None
            if self.saturated_size is None
            else self.saturated_size.as_dict(),
        }


@dataclass(frozen=True)
class ActuatorCheck:
    """The test under actuator limits: one region per equilibrium, and what is not covered."""

    theorem: str
    conditions: str
    regions: tuple[ActuatorRegion, ...]
    not_covered: tuple[str, ...] = ()
    hypotheses: tuple[str, ...] = field(default_factory=tuple)

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "theorem": self.theorem,
            "conditions": self.conditions,
            "regions": [r.as_dict() for r in self.regions],
            "not_covered": list(self.not_covered),
            "hypotheses": list(self.hypotheses),
        }


# --------------------------------------------------------------------------- geometry


def region_size(Q: np.ndarray, state_box: tuple[np.ndarray, np.ndarray] | None) -> RegionSize:
    """Semi-axes, largest inscribed ball and volume of E(Q) (float64; for the report)."""
    w, V = np.linalg.eigh(0.5 * (Q + Q.T))
    order = np.argsort(w)[::-1]
    semi = tuple(float(math.sqrt(max(w[k], 0.0))) for k in order)
    axes = tuple(tuple(float(v) for v in V[:, k]) for k in order)
    n = Q.shape[0]
    unit_ball = math.pi ** (n / 2) / math.gamma(n / 2 + 1)
    volume = unit_ball * float(np.prod(semi))
    if state_box is None:
        return RegionSize(
            semi,
            axes,
            semi[-1],
            volume,
            None,
            "no state box: declare one with state_bounds: {x: [lo, hi], ...} (docs/spec.md)",
        )
    lo, hi = state_box
    box = float(np.prod(np.asarray(hi, dtype=float) - np.asarray(lo, dtype=float)))
    ratio = volume / box if box > 0 and math.isfinite(box) else None
    note = "relative to the declared state_bounds" if ratio is not None else "unbounded state box"
    return RegionSize(semi, axes, semi[-1], volume, ratio, note)


def placement(name: str, x0: np.ndarray, x_eq: np.ndarray, Q: np.ndarray) -> Placement:
    """Whether x0 lies in E(Q) around x_eq, decided exactly on the float data."""
    e = [Fraction(float(a)) - Fraction(float(b)) for a, b in zip(x0, x_eq, strict=True)]
    rho = ellipsoid_level(Q, e) if any(e) else Fraction(0)
    level = math.sqrt(float(rho))
    inside = rho <= 1
    msg = (
        f"x0 lies inside the certified region (√ρ = {level:.4g}: at {level:.1%} of the way "
        "to its boundary, proven in rational arithmetic)"
        if inside
        else f"x0 lies outside the certified region: √ρ = {level:.4g} > 1 (the region would "
        f"have to grow {level:.4g}×); nothing is certified about this start under the limits"
    )
    return Placement(name, bool(inside), level, msg)


# --------------------------------------------------------------------------- equilibria


def _cells(lower: np.ndarray, upper: np.ndarray) -> list[list[tuple[float, float]]]:
    """A subdivision of the box into at most UD_CELLS cells, as (mid, rad) per axis."""
    q = len(lower)
    k = max(1, min(64, int(UD_CELLS ** (1.0 / q)))) if q else 1
    axes = []
    for lo, hi in zip(lower, upper, strict=True):
        edges = np.linspace(float(lo), float(hi), k + 1)
        axes.append(
            [
                (0.5 * (a + b), 0.5 * (b - a) * (1 + 2.0**-40) + 1e-300)
                for a, b in zip(edges[:-1], edges[1:], strict=True)
            ]
        )
    return [list(c) for c in product(*axes)]


def _ud_range(u_d: Any, model: LPVModel) -> tuple[float, float]:
    """A rigorous float enclosure of u_d(θ) over the box (arb on a subdivision)."""
    import flint

    from lpvtool.numerics.exact import arb_to_floats

    names = u_d.parameters
    box = model.polytope
    index = [model.parameter_names.index(p) for p in names]
    lo, hi = math.inf, -math.inf
    for cell in _cells(box.lower[index], box.upper[index]):
        point = {p: flint.arb(m, r) for p, (m, r) in zip(names, cell, strict=True)}
        a, b = arb_to_floats(u_d.enclose(point))
        lo, hi = min(lo, a), max(hi, b)
    return lo, hi


def tracking_equilibrium(model: LPVModel, x_d: np.ndarray) -> tuple[Any, str] | str:
    """u_d(θ) (an Exact, one input) with 0 = A(θ) x_d + B(θ) u_d(θ) on the whole box, or why not.

    Proven in the exact layer: every row r of B that is identically zero has
    (A(θ) x_d)_r ≡ 0 (a reduced rational function equal to 0), and the one row s left
    gives u_d(θ) = −(A(θ) x_d)_s / b_s(θ).  On a discrete plant the equilibrium is
    x_d = A(θ) x_d + B(θ) u_d(θ), i.e. the same with A − I in place of A.  A model with a
    remainder is refused: the true plant's equilibrium input is not the model's.
    """
    from lpvtool.numerics.exact import exact_number

    if model.exact is None:
        return "the plant is beyond the exact layer (python-flint), which proves the equilibrium"
    if model.remainder is not None:
        return (
            "the model carries a remainder (discretize:), so the true plant's equilibrium "
            "input u_d(θ) is not the model's: tracking equilibria are not covered"
        )
    n, m = len(model.states), len(model.inputs)
    if m != 1:
        return f"tracking equilibria with {m} inputs are not covered yet (one input only)"
    A, B = model.exact["A"], model.exact["B"]
    params = A[0].parameters
    x = [exact_number(Fraction(float(v)), params) for v in x_d]
    g = []  # (A(θ) x_d)_r, or (A(θ) x_d − x_d)_r on a discrete plant (x_d = A x_d + B u_d)
    for r in range(n):
        total = exact_number(Fraction(0), params)
        for c in range(n):
            total = total + A[r * n + c] * x[c]
        g.append(total if model.domain.is_continuous else total - x[r])
    zero_rows = [r for r in range(n) if B[r].rational() == 0]
    rows = [r for r in range(n) if r not in zero_rows]
    if len(rows) != 1:
        return (
            f"B(θ) has {len(rows)} rows that are not identically zero; the exact equilibrium "
            "is proven for one such row (u enters one state equation)"
        )
    bad = [model.states[r] for r in zero_rows if g[r].rational() != 0]
    if bad:
        return (
            f"x_d = {list(map(float, x_d))} is not an equilibrium for every θ of the box: "
            f"(A(θ) x_d) ≠ 0 in the equation{'s' if len(bad) > 1 else ''} of "
            f"{', '.join(bad)}, which u does not enter (the tracking error does not vanish "
            "there, so no region around x_d is invariant)"
        )
    s = rows[0]
    u_d = -(g[s] / B[s])
    law = "0 = A(θ) x_d + B(θ) u_d(θ)"
    if not model.domain.is_continuous:
        law = "x_d = A(θ) x_d + B(θ) u_d(θ)"
    return u_d, f"{law} holds identically (exact layer), with u_d(θ) = {u_d}"


def scenario_equilibria(
    model: LPVModel, scenarios: Sequence[Any]
) -> tuple[list[Equilibrium], list[str]]:
    """The equilibria of the scenarios (regulation first), and why the others are not covered."""
    n, m = len(model.states), len(model.inputs)
    out: list[Equilibrium] = []
    skipped: list[str] = []
    regulation = [s.name for s in scenarios if s.controller == "regulation"]
    out.append(
        Equilibrium(
            "regulation (x_eq = 0)",
            np.zeros(n),
            np.zeros(m),
            np.zeros(m),
            "A(θ)·0 + B(θ)·0 = 0 for every θ",
            tuple(regulation),
        )
    )
    by_xd: dict[tuple[float, ...], list[str]] = {}
    for s in scenarios:
        if s.controller == "tracking2":
            if any(mode != "measured" for mode in s.scheduling):
                skipped.append(
                    f"{s.name}: tracking2 with {'/'.join(s.scheduling)} scheduling computes "
                    "u_d from estimated α, not the exact u_d(θ): not covered"
                )
                continue
            by_xd.setdefault(tuple(float(v) for v in s.x_d), []).append(s.name)
        elif s.controller in ("tracking1", "tracking3"):
            law = (
                "eq. (33)'s reference model"
                if s.controller == "tracking1"
                else "eq. (35)'s integrator"
            )
            skipped.append(f"{s.name}: {s.controller} ({law}) is another loop: not covered")
    for x_d, names in by_xd.items():
        found = tracking_equilibrium(model, np.array(x_d))
        if isinstance(found, str):
            skipped.append(f"{', '.join(names)}: {found}")
            continue
        u_d, how = found
        lo, hi = _ud_range(u_d, model)
        if not (math.isfinite(lo) and math.isfinite(hi)):
            skipped.append(
                f"{', '.join(names)}: u_d(θ) = {u_d} is not bounded on the box (its "
                "denominator may vanish there): no limits can hold around x_d"
            )
            continue
        out.append(
            Equilibrium(
                f"tracking2 (x_d = [{', '.join(f'{v:g}' for v in x_d)}])",
                np.array(x_d),
                np.array([lo]),
                np.array([hi]),
                how + f"; u_d ∈ [{lo:.6g}, {hi:.6g}] on the box (arb enclosure)",
                tuple(names),
            )
        )
    return out, skipped


def input_room(
    eq: Equilibrium,
    bounds: tuple[np.ndarray, np.ndarray],
    inputs: Sequence[str],
    file: str | None,
    locate: Any,
) -> np.ndarray:
    """ū_j = min(u_hi,j − max u_eq,j, min u_eq,j − u_lo,j), rounded down; < 0 is a SpecError."""
    lo, hi = (np.asarray(b, dtype=float) for b in bounds)
    out = np.empty(len(inputs))
    for j, name in enumerate(inputs):
        rooms = []  # exact differences of the floats, rounded down once
        if np.isfinite(hi[j]):
            rooms.append(Fraction(float(hi[j])) - Fraction(float(eq.u_hi[j])))
        if np.isfinite(lo[j]):
            rooms.append(Fraction(float(eq.u_lo[j])) - Fraction(float(lo[j])))
        exact = min(rooms) if rooms else None
        room = math.inf if exact is None else float(exact)
        if exact is not None and Fraction(room) > exact:
            room = math.nextafter(room, -math.inf)
        if room < 0:
            where = f"input_bounds.{name}"
            line, column = locate(where) if locate is not None else (None, None)
            if line is None and locate is not None:
                line, column = locate("input_bounds")
            rng = (
                f"{eq.u_lo[j]:.6g}"
                if eq.u_lo[j] == eq.u_hi[j]
                else f"[{eq.u_lo[j]:.6g}, {eq.u_hi[j]:.6g}] over the box"
            )
            raise SpecError(
                f"input_bounds of {name} is [{lo[j]:g}, {hi[j]:g}], which does not contain the "
                f"equilibrium input u_eq = {rng} of {eq.label}"
                + (f" (scenarios {', '.join(eq.scenarios)})" if eq.scenarios else "")
                + ": no region of the loop stays within the limits; widen the bounds or "
                "choose another x_d",
                file=file,
                path=where,
                line=line,
                column=column,
            )
        out[j] = max(room, 0.0)
    return out


# --------------------------------------------------------------------------- the test


def _saturated(
    model: LPVModel, K: np.ndarray, u_bar: np.ndarray, solver: SolverOptions | None
) -> EllipsoidResult:
    """The saturated loop's region (:mod:`lpvtool.lmi.sector_region`), over the pair terms."""
    from lpvtool.lmi.sector_region import saturated_region
    from lpvtool.synth.run import synthesis_conditions

    _, qs = synthesis_conditions(model)  # pair terms for (G_ij, B_i): B(θ) enters on its own
    text = f"{qs.kind} conditions ({len(qs.terms)} LMIs) on (G_ij, B_i): {qs.reason}"
    return saturated_region(model, K, u_bar, qs.terms, text, solver)


def _through_starts(
    model: LPVModel,
    K: np.ndarray,
    u_bar: np.ndarray,
    choice: Any,
    eq: Equilibrium,
    scenarios: Sequence[Any],
    solver: SolverOptions | None,
) -> tuple[EllipsoidResult, tuple[Placement, ...]] | None:
    """The largest certified region of the run's gains that contains every x0, or None.

    The largest-volume E(Q) may miss an x0 that a region of another shape contains: the
    same (E1)–(E2) with every e = x0 − x_eq imposed inside (the objective says so).
    """
    from dataclasses import replace

    chosen = [s for s in scenarios if s.name in eq.scenarios]
    E = np.array([np.asarray(s.x0, dtype=float) - eq.x_eq for s in chosen])
    problem = replace(region_problem(model, K, u_bar, choice), starts=E)
    found = largest_invariant_ellipsoid(problem, solver)
    if found.status != "certified" or found.Q is None:
        return None
    places = tuple(
        placement(s.name, np.asarray(s.x0, dtype=float), eq.x_eq, found.Q) for s in chosen
    )
    if not all(p.inside for p in places):
        return None
    result = replace(
        found,
        objective="max (det Q)^(1/n) with every x0 inside",
        message=found.message
        + "; the largest-volume region does not contain every x0, this one (of the same "
        "gains, as large as the x0 allow) does",
    )
    return result, places


def _region_gains(
    model: LPVModel,
    eq: Equilibrium,
    u_bar: np.ndarray,
    scenarios: Sequence[Any],
    solver: SolverOptions | None,
) -> RegionGains:
    """Gains whose certified region contains every x0 of the equilibrium's scenarios."""
    from lpvtool.errors import SolverError, SynthesisInfeasible
    from lpvtool.synth.actuator import synthesize_region

    chosen = [s for s in scenarios if s.name in eq.scenarios]
    x0s = np.array([np.asarray(s.x0, dtype=float) for s in chosen])
    names = tuple(s.name for s in chosen)
    try:
        found = synthesize_region(model, x0s, x_eq=eq.x_eq, u_bar=u_bar, options=solver)
    except (SynthesisInfeasible, SolverError) as exc:
        return RegionGains(names, "infeasible", str(exc))
    status = "certified" if found.contains else "inconclusive"
    msg = (
        f"gains exist whose region contains every x0 ({found.conditions} conditions; "
        f"√ρ ≤ {max(found.levels):.4g}): {found.region.message}"
        if found.contains
        else f"the synthesised gains are not proven: {found.region.message}"
    )
    return RegionGains(names, status, msg, found.K, found.levels)


def actuator_check(
    model: LPVModel,
    gains: VertexGains,
    *,
    input_bounds: tuple[np.ndarray, np.ndarray],
    scenarios: Sequence[Any] = (),
    state_box: tuple[np.ndarray, np.ndarray] | None = None,
    request: ConditionRequest = "auto",
    elevate: Any = 0,
    solver: SolverOptions | None = None,
    file: str | None = None,
    locate: Any = None,
) -> ActuatorCheck:
    """The certified linear region of each equilibrium of the scenarios (module docstring).

    ``locate(path) -> (line, column)`` places the error of bounds that exclude an
    equilibrium input (a :class:`~lpvtool.errors.SpecError`, exit 2).
    """
    K = np.asarray(gains.K, dtype=float)
    theorem = THEOREM if model.domain.is_continuous else DISCRETE_THEOREM
    equilibria, skipped = scenario_equilibria(model, scenarios)
    u_bars = [input_room(eq, input_bounds, model.inputs, file, locate) for eq in equilibria]
    choice = region_conditions(model, K, request=request, elevate=elevate)
    conditions = f"{choice.kind} {choice.n_lmis}"
    regions = []
    by_ubar: dict[tuple[Any, ...], EllipsoidResult] = {}
    for eq, u_bar in zip(equilibria, u_bars, strict=True):
        key = tuple(u_bar.tolist())
        on_limit = [name for name, ub in zip(model.inputs, u_bar, strict=True) if ub == 0]
        if on_limit and key not in by_ubar:
            by_ubar[key] = EllipsoidResult(
                "not_applicable",
                f"the equilibrium input of {', '.join(on_limit)} lies on its limit (ū = 0): "
                "the region is the equilibrium alone",
            )
        if key not in by_ubar:
            problem = region_problem(model, K, u_bar, choice)
            by_ubar[key] = largest_invariant_ellipsoid(problem, solver)
        result = by_ubar[key]
        size = None
        places: tuple[Placement, ...] = ()
        if result.status == "certified" and result.Q is not None:
            size = region_size(result.Q, state_box)
            places = tuple(
                placement(s.name, np.asarray(s.x0, dtype=float), eq.x_eq, result.Q)
                for s in scenarios
                if s.name in eq.scenarios
            )
        outside = result.status != "certified" or not all(p.inside for p in places)
        if outside and eq.scenarios and np.all(u_bar > 0):  # a smaller region may reach them
            through = _through_starts(model, K, u_bar, choice, eq, scenarios, solver)
            if through is not None:
                result, places = through
                size, outside = region_size(result.Q, state_box), False  # type: ignore[arg-type]
        synthesis = None
        if outside and eq.scenarios and np.all(u_bar > 0):
            synthesis = _region_gains(model, eq, u_bar, scenarios, solver)
        saturated = saturated_size = None
        if result.status == "certified":
            key_s = ("saturated", *key)
            if key_s not in by_ubar:
                by_ubar[key_s] = _saturated(model, K, u_bar, solver)
            saturated = by_ubar[key_s]
            if saturated.status == "certified" and saturated.Q is not None:
                saturated_size = region_size(saturated.Q, state_box)
        regions.append(
            ActuatorRegion(eq, u_bar, result, size, places, synthesis, saturated, saturated_size)
        )
    hypotheses = tuple(
        f"{h.statement} ({'holds' if h.holds else 'does not hold'})" for h in choice.hypotheses
    ) + (
        "the controller measures θ exactly and the plant is the spec's model"
        + (
            ""
            if model.remainder is None
            else " up to its rigorous remainder (the enclosures of (E1d) are widened by it)"
        ),
        "between the limits the actuator is the identity (no saturation is used inside E(Q))",
    )
    if not model.domain.is_continuous:
        hypotheses += (
            f"{model.domain.describe()}: u[k] is held over each sample and θ[k] is any "
            "sequence in the box",
        )
    return ActuatorCheck(theorem, conditions, tuple(regions), tuple(skipped), hypotheses)
