"""``design: {method: synthesis, objective: actuator_region}``: gains for given starts.

The spec asks for vertex gains K_i whose certified region under the actuator limits
(``input_bounds``) contains a set of initial states, given as

- ``initial_states: scenarios`` (the default): the x0 of every simulation scenario whose
  equilibrium is covered (:func:`lpvtool.analysis.actuator.scenario_equilibria`:
  regulation, and ``tracking2`` with measured scheduling), each around its own
  equilibrium x_eq; or
- ``initial_states: {state: [lo, hi], ...}``: a box of states around the origin
  (regulation); E(Q) is convex, so it contains the box when it contains its 2^n corners.

One SDP for all of them (:func:`lpvtool.synth.actuator.synthesize_region`): a common Q and
Y_i = K_i Q with (S1) or (S1d) under the synthesis conditions, (S2) at ū = the smallest
room of the equilibria involved (entrywise), and (S3) for every e = x0 − x_eq. The
same E(Q) centred at each equilibrium is then a certified region there: (E1) does not
depend on the centre, and (E2) at the smallest ū implies it at each equilibrium's own.

The gains are proven as ``check`` proves any gains: (E1)/(E1d) on interval enclosures (the
model's remainder widened in), (E2) exactly on Q rescaled onto the limits, and each start
placed in E(Q) in rational arithmetic. If that proof fails, no gains are returned (the
solver's word is never enough). ``check`` on the spec then certifies the region of the
gains again, on its own, and places the scenarios' x0 (:mod:`lpvtool.analysis.actuator`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from lpvtool.analysis.actuator import Equilibrium, input_room, scenario_equilibria
from lpvtool.errors import SpecError, SynthesisInfeasible
from lpvtool.lmi.conic.solve import SolverOptions
from lpvtool.plant.model import LPVModel
from lpvtool.synth.types import Region, SynthesisProblem, SynthesisResult

__all__ = ["ACTUATOR_REGION_THEOREM", "synthesize_for_starts", "synthesize_from_spec"]

ACTUATOR_REGION_THEOREM = (
    "gains whose invariant ellipsoid in the linear region contains the initial states "
    "(Tarbouriech et al. 2011, with Y_i = K_i Q): (S1) eq. (11), or (S1d) the Stein "
    "inequality, under the synthesis conditions; (S2) y_(j,i) Q⁻¹ y_(j,i)ᵀ ≤ ū_j² "
    "(a Schur complement); (S3) eᵀ Q⁻¹ e ≤ 1 − δ for every start e = x0 − x_eq"
)


def _starts(
    model: LPVModel,
    box: tuple[Sequence[float], Sequence[float]] | None,
    scenarios: Sequence[Any],
    file: str | None,
    locate: Any,
) -> tuple[list[tuple[Equilibrium, np.ndarray]], str]:
    """(equilibrium, starts) pairs, and what the starts are, for the message."""
    if box is not None:
        from lpvtool.synth.actuator import box_corners

        n, m = len(model.states), len(model.inputs)
        origin = Equilibrium(
            "regulation (x_eq = 0)",
            np.zeros(n),
            np.zeros(m),
            np.zeros(m),
            "A(θ)·0 + B(θ)·0 = 0 for every θ",
        )
        lo, hi = (np.asarray(b, dtype=float) for b in box)
        corners = np.unique(box_corners(lo, hi), axis=0)
        return [(origin, corners)], f"the {len(corners)} corners of the box of initial states"
    equilibria, skipped = scenario_equilibria(model, scenarios)
    out = []
    for eq in equilibria:
        x0s = [np.asarray(s.x0, dtype=float) for s in scenarios if s.name in eq.scenarios]
        if x0s:
            out.append((eq, np.array(x0s)))
    if not out:
        why = "; ".join(skipped) if skipped else "no scenario is a regulation or tracking2 one"
        line, column = locate("design.objective") if locate is not None else (None, None)
        raise SpecError(
            "objective 'actuator_region' with initial_states: scenarios found no scenario whose "
            f"equilibrium is covered ({why}); give a box: initial_states: {{state: [lo, hi]}}",
            file=file,
            path="design.objective",
            line=line,
            column=column,
        )
    count = sum(len(x) for _, x in out)
    return out, f"the x0 of {count} scenario{'s' if count > 1 else ''}"


def synthesize_for_starts(
    model: LPVModel,
    *,
    input_bounds: tuple[np.ndarray, np.ndarray],
    scenarios: Sequence[Any] = (),
    box: tuple[Sequence[float], Sequence[float]] | None = None,
    solver: SolverOptions | None = None,
    file: str | None = None,
    locate: Any = None,
) -> SynthesisResult:
    """Vertex gains whose certified region under ``input_bounds`` contains the starts.

    Raises
    ------
    SpecError
        The bounds exclude an equilibrium input, or no start is given (exit 2).
    SynthesisInfeasible
        The solver found no gains, or their region is not proven to contain every start
        (sufficient conditions: nothing is proven impossible; exit 3).
    """
    from lpvtool.synth.actuator import synthesize_region
    from lpvtool.synth.run import synthesis_conditions

    groups, what = _starts(model, box, scenarios, file, locate)
    rooms = [input_room(eq, input_bounds, model.inputs, file, locate) for eq, _ in groups]
    u_bar = np.min(np.stack(rooms), axis=0)
    X = np.concatenate([x for _, x in groups])
    centres = np.concatenate([np.broadcast_to(eq.x_eq, x.shape) for eq, x in groups])
    found = synthesize_region(model, X, x_eq=centres, u_bar=u_bar, options=solver)
    if not found.contains or found.region.Q is None or found.region.invariance is None:
        raise SynthesisInfeasible(
            f"no gains found: the synthesised gains' region is not proven to contain "
            f"{what} ({found.region.message}; √ρ = "
            f"{', '.join(f'{v:.4g}' for v in found.levels)})"
        )
    _, qs = synthesis_conditions(model)
    labels = ", ".join(eq.label for eq, _ in groups)
    message = (
        f"certified region under the actuator limits contains {what} (around {labels}; "
        f"largest √ρ = {max(found.levels):.4g} ≤ 1, proven in rational arithmetic; "
        f"ū = {[float(v) for v in u_bar]}): {found.region.message}"
    )
    problem = SynthesisProblem(
        theorem=ACTUATOR_REGION_THEOREM,
        objective="actuator_region",
        conditions=qs.kind,
        reason=qs.reason,
        hypotheses=qs.hypotheses,
        n_lmis=len(qs.terms),
        gamma=None,
        max_gain=None,
        region=Region(),
        gain_bound="none",
    )
    return SynthesisResult(
        found.K,
        found.region.Q,
        problem,
        found.claim,
        (("actuator_region", found.region.invariance),),
        message=message,
    )


def synthesize_from_spec(
    spec: Any, model: LPVModel, path: str, solver: SolverOptions | None
) -> SynthesisResult:
    """:func:`synthesize_for_starts` with a spec's ``input_bounds``, scenarios and box."""
    syn = spec.design.synthesis
    assert spec.input_bounds is not None  # the loader refuses the objective without them
    box = syn.initial_states
    return synthesize_for_starts(
        model,
        input_bounds=spec.input_bounds,
        scenarios=spec.simulations,
        box=None if isinstance(box, str) else box,
        solver=solver,
        file=path,
        locate=spec.where,
    )
