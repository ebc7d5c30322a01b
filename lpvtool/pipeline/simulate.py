"""``lpvtool simulate``'s pipeline: a prepared spec's scenarios on its designed controller.

The controller is designed exactly as for ``check`` (:mod:`lpvtool.pipeline.run`); the
scenarios run in :mod:`lpvtool.simulate`. Split from :mod:`lpvtool.pipeline.run` so that
each module stays under the size limit; nothing here is specific to one command's output.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING

from lpvtool.errors import SpecError, UsageError
from lpvtool.pipeline.run import Prepared, _actuator_check, check_options, design_for

if TYPE_CHECKING:
    from lpvtool.design import VertexGains
    from lpvtool.design.augment import AugmentedOptions
    from lpvtool.simulate import RunBudget, SimulationResult
    from lpvtool.spec.scenarios import Scenario

__all__ = ["simulate_spec"]


def simulate_spec(
    prepared: Prepared,
    *,
    names: Sequence[str] | None = None,
    progress: Callable[[str, float], None] | None = None,
    augmented: AugmentedOptions | None = None,
    budget: RunBudget | None = None,
    sample_time: float | None = None,
) -> tuple[SimulationResult, ...]:
    """Run the spec's scenarios (all, or those named) on the prepared model.

    The controller is designed on ``prepared.model`` exactly as for ``check``: with
    declared scheduling variables or a covering it interpolates over ξ(θ), and the
    plant is simulated over θ.

    Parameters
    ----------
    prepared
        From :func:`prepare`.
    names
        Scenario names to run; None runs them all, in file order.
    progress
        Called with (scenario name, fraction done).
    augmented
        Options of the eq. (35) redesign of ``tracking3`` scenarios.
    budget
        What each run may spend (evaluations, a stop request); None: the default.
    sample_time
        Sampled data: the controller at t_k = k·Ts with u held (zero-order hold) on the
        continuous plant; None: continuous control (or the difference equation of a
        discrete plant). The gains are the spec's design; a discretised spec's discrete
        gains with the continuous plant go through ``SampledData(Ts, plant=...)``.

    Returns
    -------
    tuple of SimulationResult
        One per scenario run.

    Raises
    ------
    SpecError
        No scenarios, an unknown name, or a scenario the design cannot run.
    """
    from lpvtool.simulate import CoveringSchedule, simulate
    from lpvtool.simulate.sampled import SampledData
    from lpvtool.spec.expr import did_you_mean

    spec = prepared.spec
    if not spec.simulations:
        raise SpecError(
            "the spec has no simulations; add a simulations: mapping of scenarios "
            "(see the table of scenario keys in docs/simulation.md)",
            file=spec.file,
            path="simulations",
        )
    by_name = {s.name: s for s in spec.simulations}
    if names:
        for nm in names:
            if nm not in by_name:
                raise SpecError(
                    f"no scenario '{nm}'{did_you_mean(nm, by_name)} "
                    f"(scenarios: {', '.join(by_name)})",
                    file=spec.file,
                    path="simulations",
                )
        chosen = [by_name[nm] for nm in dict.fromkeys(names)]
    else:
        chosen = list(spec.simulations)
    # A discretised spec (``discretize:``) runs what runs on the processor: its discrete
    # gains (on prepared.model, the zoh model) at Ts, u held, driving the continuous plant
    # it was sampled from. A continuous spec holds its continuous gains on its own model.
    zoh = prepared.discretisation
    sampled: SampledData | None
    if zoh is not None:
        if sample_time is not None and sample_time != zoh.sample_time:
            raise UsageError(
                f"this spec is discretised at Ts = {zoh.sample_time:g} s (discretize:); its "
                f"controller runs at that sample time, not {sample_time:g} s",
                option="sample_time",
            )
        sampled = SampledData(zoh.sample_time, plant=zoh.continuous)
    else:
        sampled = None if sample_time is None else SampledData(sample_time)
    model = prepared.model
    gains = design_for(prepared)
    for sc in chosen:
        _check_scenario(prepared, gains, sc)
    covering = None
    if prepared.truth is not None:
        covering = CoveringSchedule(
            plant=prepared.truth.model,
            schedule=prepared.truth.schedule,
            coordinates=tuple(prepared.truth.covering.coordinates),
        )
    results = []
    for sc in chosen:
        cb = None
        if progress is not None:

            def cb(frac: float, name: str = sc.name) -> None:
                assert progress is not None
                progress(name, frac)

        results.append(
            simulate(
                model,
                gains,
                sc,
                design=spec.design,
                entry_texts=spec.entry_texts,
                covering=covering,
                augmented=augmented,
                progress=cb,
                rates=tuple(p.rate for p in spec.parameters),
                budget=budget,
                sampled=sampled,
            )
        )
    return _region_notes(prepared, gains, tuple(results))


def _region_notes(
    prepared: Prepared, gains: VertexGains, results: tuple[SimulationResult, ...]
) -> tuple[SimulationResult, ...]:
    """Each run whose x0 the certified region under actuator limits places gets a note.

    Outside the region it is a warning: nothing then certifies that u stays within
    ``input_bounds``. The region is ``check``'s (:mod:`lpvtool.analysis.actuator`), with the
    spec's own analysis options; if it cannot be computed, the runs are left as they are
    (``check`` reports why).
    """
    from lpvtool.errors import LpvError

    if prepared.spec.input_bounds is None:
        return results
    if not any(r.scenario.controller in ("regulation", "tracking2") for r in results):
        return results
    try:
        actuator = _actuator_check(prepared, gains, check_options(prepared))
    except LpvError:
        return results
    places = {p.scenario: p for region in actuator.regions for p in region.placements}
    out = []
    for r in results:
        p = places.get(r.scenario.name)
        if p is None:
            out.append(r)
        elif p.inside:
            note = (
                f"x0 lies inside the certified region under the actuator limits (√ρ = "
                f"{p.level:.4g} ≤ 1): u stays within input_bounds and x converges for any θ(t) "
                "in the box (check, the test under actuator limits)"
            )
            out.append(replace(r, notes=(*r.notes, note)))
        else:
            warning = (
                f"x0 starts outside the certified region under the actuator limits (√ρ = "
                f"{p.level:.4g} > 1): nothing certifies that u stays within input_bounds"
            )
            out.append(replace(r, warnings=(*r.warnings, warning)))
    return tuple(out)


def _check_scenario(prepared: Prepared, gains: VertexGains, scenario: Scenario) -> None:
    """What a scenario needs of the design and of the scheduling box, with its location."""
    spec = prepared.spec
    path = f"simulations.{scenario.name}"
    if scenario.controller == "tracking1" and any(g.P is None for g in gains.gains):
        line, column = spec.where(f"{path}.controller")
        raise SpecError(
            "controller tracking1 needs the Riccati solutions P_i of an LQR vertex design "
            f"(design.method: lqr); found design.method: {spec.design.method}",
            file=spec.file,
            path=f"{path}.controller",
            line=line,
            column=column,
        )
    n_vertices = prepared.model.polytope.n_vertices
    if scenario.initial_vertex >= n_vertices:
        line, column = spec.where(f"{path}.initial_vertex")
        raise SpecError(
            f"expected a vertex number 1..{n_vertices} (eq. 8 order), found "
            f"{scenario.initial_vertex + 1}",
            file=spec.file,
            path=f"{path}.initial_vertex",
            line=line,
            column=column,
        )
