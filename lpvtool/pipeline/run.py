"""The main job as one pure function: spec → model (or its covering) → gains → check → report.

``lpvtool check``, ``lpvtool design`` and ``lpvtool batch`` all go through here, so a
batch report is exactly what the single command gives.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import sympy

from lpvtool.errors import DesignError, ModelError, SolverError, SpecError, UsageError
from lpvtool.pipeline.budget import (
    WorkEstimate,
    WorkLimits,
    check_pdlf_work,
    check_vertices,
    check_work,
    estimate_work,
    pdlf_lmi_bound,
)
from lpvtool.plant.cover import auto_cover, schedule_model
from lpvtool.plant.model import LPVModel, build_model
from lpvtool.progress import ProgressHook, notify
from lpvtool.spec.types import ConditionRequest, DesignSpec, Spec

# The analysis, the design and the LMI modules are imported by the functions that run
# them: `lpvtool vertices` and `prepare` need none of PICOS, scipy.signal, scipy.optimize.
if TYPE_CHECKING:
    from lpvtool.analysis import CheckOptions, CheckResult, TruePlant
    from lpvtool.analysis.rate_tests import RateCheck, RateOptions
    from lpvtool.design import VertexGains
    from lpvtool.design.augment import AugmentedOptions
    from lpvtool.lmi.pdlf.solve import LyapunovForm, RateBox
    from lpvtool.simulate import SimulationResult
    from lpvtool.spec.scenarios import Scenario
    from lpvtool.synth import SynthesisResult

__all__ = [
    "CheckRun",
    "DesignRun",
    "Prepared",
    "check_spec",
    "design_for",
    "design_run",
    "prepare",
    "simulate_spec",
    "synthesis_options",
]


@dataclass(frozen=True)
class Prepared:
    """The model the controller and LMIs use, and the true plant when it is a covering."""

    spec: Spec
    path: str
    model: LPVModel
    truth: TruePlant | None = None


def prepare(
    spec: Spec, path: str, *, cover: bool = False, limits: WorkLimits | None = None
) -> Prepared:
    """Apply the spec's declared scheduling variables, or the automatic covering's (``cover``).

    The vertex count of the plant and of its covering is checked against ``limits``
    (default :class:`~lpvtool.pipeline.budget.WorkLimits`) before any vertex is built, and the
    number of given gains (``method: gains``) is checked here, once, against the box the
    controller is really scheduled on.
    """
    try:
        return _prepare(spec, path, cover=cover, limits=limits or WorkLimits())
    except ModelError as exc:
        message = str(exc) + _singular_cause(spec, str(exc))
        raise ModelError(_located(spec, path, message, _model_path(spec, message))) from exc


def _prepare(spec: Spec, path: str, *, cover: bool, limits: WorkLimits) -> Prepared:
    plant = build_model(spec)
    check_vertices(plant, limits, what=path)
    if spec.scheduling and cover:
        raise UsageError(
            f"{path} declares scheduling variables ({', '.join(spec.scheduling)}); the "
            "automatic covering would add its own on top, which is not supported: drop the "
            "automatic covering or the scheduling section"
        )
    if not (spec.scheduling or cover):
        _check_gain_count(spec, path, plant, "the box of the declared parameters")
        return Prepared(spec, path, plant)
    if spec.scheduling:
        model, covering = schedule_model(plant, spec.scheduling, declared=True)
        box = "the scheduling box of the declared scheduling variables"
    else:
        model, covering = auto_cover(plant)
        box = "the box of the automatic covering"
    check_vertices(
        model, limits, what=f"the covering of {path} ({', '.join(covering.coordinates)})"
    )
    _check_gain_count(spec, path, model, box)
    from lpvtool.analysis.results import TruePlant

    truth = TruePlant(plant, covering.schedule(plant.parameter_names), covering)
    return Prepared(spec, path, model, truth)


def _check_gain_count(spec: Spec, path: str, model: LPVModel, box: str) -> None:
    """One K_i per vertex of the box the controller is scheduled on, or a located error."""
    gains = spec.design.gains
    N = model.polytope.n_vertices
    if gains is None or len(gains) == N:
        return
    names = model.parameter_names
    q = len(names)
    line, col = spec.where("design.gains")
    found = f"{len(gains)} matri{'x' if len(gains) == 1 else 'ces'}"
    raise SpecError(
        f"design.gains has {found}, expected {N}: one K_i per vertex of {box} "
        f"({', '.join(names)}), 2^q = {N} for q = {q} parameter{'' if q == 1 else 's'}, in "
        "the order of eq. (8)",
        file=path,
        path="design.gains",
        line=line,
        column=col,
    )


@dataclass(frozen=True)
class DesignRun:
    """The vertex gains and, for ``method: synthesis``, the synthesis that found them."""

    gains: VertexGains
    synthesis: SynthesisResult | None = None


def synthesis_options(prepared: Prepared, *, solver: str = "clarabel", scale: bool = True) -> Any:
    """The :class:`lpvtool.synth.SynthesisOptions` of a ``method: synthesis`` spec."""
    import numpy as np

    from lpvtool.lmi.conic.solve import SolverOptions
    from lpvtool.synth import Region, SynthesisOptions

    spec = prepared.spec
    syn = spec.design.synthesis
    assert syn is not None
    region = Region(
        decay=syn.region.decay, damping=syn.region.damping, max_speed=syn.region.max_speed
    )
    return SynthesisOptions(
        objective=syn.objective,
        gamma=syn.gamma,
        max_gain=syn.max_gain,
        region=region,
        Pi=spec.analysis.Pi,
        R=spec.design.R,
        x0=None if syn.x0 is None else np.array(syn.x0, dtype=float),
        solver=SolverOptions(solver=solver, scale=scale),
    )


def design_run(prepared: Prepared, *, solver: str = "clarabel", scale: bool = True) -> DesignRun:
    """Design (or synthesise) the vertex gains K_i at the vertices of the scheduling box.

    Raises
    ------
    SynthesisInfeasible
        ``method: synthesis`` found no gains (the message says why).
    """
    m = prepared.model
    if prepared.spec.design.method != "synthesis":
        return DesignRun(design_for(prepared))
    from lpvtool.design import design_at_vertices
    from lpvtool.synth import synthesize

    covering = prepared.truth.covering if prepared.truth is not None else None
    result = synthesize(
        m, synthesis_options(prepared, solver=solver, scale=scale), covering=covering
    )
    # Each K_i is checked and its poles computed exactly as for ``method: gains``.
    given = design_at_vertices(m, DesignSpec("gains", gains=tuple(result.K)))
    return DesignRun(replace(given, method="synthesis"), result)


def design_for(prepared: Prepared) -> VertexGains:
    """The vertex gains K_i at the vertices of the scheduling box.

    A design error is re-raised with the spec location of the entry concerned: the
    gain of that vertex (``design.gains[i]``), else the ``design`` section.
    """
    from lpvtool.design import design_at_vertices

    m = prepared.model
    if prepared.spec.design.method == "synthesis":
        return design_run(prepared).gains
    try:
        return design_at_vertices(m, prepared.spec.design)
    except (DesignError, SolverError) as exc:
        path = _design_path(prepared, str(exc))
        raise type(exc)(_located(prepared.spec, prepared.path, str(exc), path)) from exc
    except ModelError as exc:
        message = str(exc) + _singular_cause(prepared.spec, str(exc))
        path = _model_path(prepared.spec, message)
        raise ModelError(_located(prepared.spec, prepared.path, message, path)) from exc


def _design_path(prepared: Prepared, message: str) -> str:
    match = re.match(r"vertex (\d+)\b", message)
    if match and prepared.spec.design.gains is not None:
        return f"design.gains[{int(match.group(1)) - 1}]"
    return "design"


def _located(spec: Spec, file: str, message: str, path: str) -> str:
    """``file:line:column: path: message`` for the key path, as far as it is known."""
    line, col = spec.where(path)
    if line is None:
        path = path.split("[")[0].split(".")[0]
        line, col = spec.where(path)
    if message.startswith(file):
        return message
    loc = file + (f":{line}" if line is not None else "")
    loc += f":{col}" if line is not None and col is not None else ""
    return f"{loc}: {path}: {message}"


def _singular_cause(spec: Spec, message: str) -> str:
    """Which parameter keys the denominator of a non-finite model entry depends on.

    The model names the entry (``A[0][0] = '-1/(R*C)' is not finite at (E=0, R=0)``);
    this adds the parameters whose range lets that denominator reach 0, with the
    line of their key, so that the message says which range to change.
    """
    match = re.search(r"(?<![\w.])(\w+)\[(\d+)\]\[(\d+)\] = .* is not finite at", message)
    if match is None or match.group(1) not in spec.matrices:
        return ""
    matrix = spec.matrices[match.group(1)]
    row, col = int(match.group(2)), int(match.group(3))
    if row >= matrix.shape[0] or col >= matrix.shape[1]:
        return ""
    denominator = sympy.denom(sympy.together(matrix[row, col]))
    keys = []
    for p in spec.parameters:
        if p.symbol in denominator.free_symbols:
            line = spec.where(f"parameters.{p.name}")[0]
            at = f", line {line}" if line is not None else ""
            keys.append(f"parameters.{p.name} ([{p.lower:g}, {p.upper:g}]{at})")
    if not keys:
        return ""
    return (
        f"; its denominator {denominator} depends on {' and '.join(keys)}: a range on "
        "which it stays away from 0 removes the pole"
    )


def _model_path(spec: Spec, message: str) -> str:
    """The parameter a model error names (``parameters.R``), else the ``model`` section."""
    for p in spec.parameters:
        if re.search(rf"(?<![\w.]){re.escape(p.name)}(?![\w(])", message):
            return f"parameters.{p.name}"
    return "model"


@dataclass(frozen=True)
class CheckRun:
    """Everything ``check`` produced: the gains, the result and the JSON-ready report."""

    prepared: Prepared
    gains: VertexGains
    result: CheckResult
    report: dict[str, Any]
    synthesis: SynthesisResult | None = None
    rate_check: RateCheck | None = None


def _conditions(
    prepared: Prepared, conditions: ConditionRequest | None, elevate: int | None
) -> tuple[ConditionRequest, tuple[int, ...]]:
    """The conditions request and the Bernstein elevation: the overrides, else the spec's."""
    from lpvtool.lmi.relaxations.conditions import elevation_for

    analysis = prepared.spec.analysis
    request = conditions if conditions is not None else analysis.conditions
    chosen = elevate if elevate is not None else analysis.elevate
    return request, elevation_for(chosen, prepared.model.parameter_names)


def work_estimate(
    prepared: Prepared,
    *,
    grid: int = 11,
    conditions: ConditionRequest | None = None,
    elevate: int | None = None,
) -> WorkEstimate:
    """The LMIs per test and the grid points of :func:`check_spec` with the same options.

    ``check_spec`` refuses above its limits on this estimate; the CLI shows it before
    a large run. Cheap: the model's classification is already cached.
    """
    request, elevation = _conditions(prepared, conditions, elevate)
    truth_model = prepared.truth.model if prepared.truth is not None else None
    return estimate_work(
        prepared.model, grid=grid, truth=truth_model, conditions=request, elevation=elevation
    )


def check_spec(
    prepared: Prepared,
    *,
    gamma: float | None = None,
    solver: str = "clarabel",
    grid: int = 11,
    scale: bool = True,
    conditions: ConditionRequest | None = None,
    elevate: int | None = None,
    lyapunov: LyapunovForm | None = None,
    rates: Sequence[float] | None = None,
    refine: int | None = None,
    limits: WorkLimits | None = None,
    progress: ProgressHook | None = None,
    tolerance: float | None = None,
) -> CheckRun:
    """Design and run every LMI test.

    ``gamma``, ``conditions`` and ``elevate`` override ``analysis.gamma``,
    ``analysis.conditions`` and ``analysis.elevate``.  The LMIs per test and the grid
    points are estimated first and refused above ``limits`` (default
    :class:`~lpvtool.pipeline.budget.WorkLimits`). The solver name is validated once, where the
    options are built (``lpvtool.cli.options.validate_run_options``, for ``check`` and
    ``batch``); an unknown name given here fails at the first solve.  The rate-bounded
    (PDLF) tests run when the spec declares rate bounds or ``lyapunov`` is given; ``rates``
    are scalings of the declared bounds for the sweep of γ; ``refine`` the adaptive
    subdivision rounds; ``tolerance`` where the refinement of γ_min stops
    (:mod:`lpvtool.analysis.refine`; its LMI budget is at most ``limits.max_lmis``).
    ``progress``, when given, is called with a
    :class:`~lpvtool.progress.ProgressEvent` as each stage starts (kind ``stage``) and,
    from :func:`lpvtool.analysis.run_check`, as each piece of its work starts (the core
    never prints).
    """
    from lpvtool.analysis import CheckOptions, run_check
    from lpvtool.analysis.refine import DEFAULT_MAX_LMIS, DEFAULT_TOLERANCE, RefineBudget
    from lpvtool.lmi.conic.solve import SolverOptions
    from lpvtool.report.build import check_report, rate_check_report

    def say(stage: str) -> None:
        notify(progress, "stage", stage)

    spec = prepared.spec
    request, elevation = _conditions(prepared, conditions, elevate)
    limits = limits if limits is not None else WorkLimits()
    estimate = work_estimate(prepared, grid=grid, conditions=conditions, elevate=elevate)
    check_work(estimate, limits)
    rate_options = _rate_options(prepared, lyapunov, rates, refine, limits)
    say(f"designing the vertex gains ({prepared.model.polytope.n_vertices} vertices)")
    designed = design_run(prepared, solver=solver, scale=scale)
    gains = designed.gains
    options = CheckOptions(
        gamma=gamma if gamma is not None else spec.analysis.gamma,
        Pi=spec.analysis.Pi,
        solver=SolverOptions(solver=solver, scale=scale),
        grid=grid,
        conditions=request,
        elevate=elevation,
        refine=RefineBudget(
            tolerance=DEFAULT_TOLERANCE if tolerance is None else tolerance,
            max_lmis=min(DEFAULT_MAX_LMIS, limits.max_lmis),
        ),
    )
    say(
        f"building and solving the LMI tests (up to {estimate.n_lmis:,} LMIs each), "
        f"verifying them, then the grid ({estimate.grid_points:,} points)"
    )
    try:
        result = run_check(prepared.model, gains, options, truth=prepared.truth, progress=progress)
    except ModelError as exc:
        where = _model_path(spec, str(exc))
        raise ModelError(_located(spec, prepared.path, str(exc), where)) from exc
    report = check_report(prepared.model, gains, result, prepared.path)
    if any(s.controller == "tracking3" for s in spec.simulations):
        say("the augmented loop of eq. (35) (LPV control 3)")
    augmented = _augmented_check(prepared, options, progress)
    if augmented is not None:
        report["augmented"] = augmented
    rate_check = None
    if rate_options is not None:
        rate_check = _rate_check(prepared, gains, options, rate_options)
        report.update(rate_check_report(rate_check))
    if designed.synthesis is not None:
        report["synthesis"] = _synthesis_part(prepared, designed, result, options)
    return CheckRun(prepared, gains, result, report, designed.synthesis, rate_check)


def _synthesis_part(
    prepared: Prepared, designed: DesignRun, result: CheckResult, options: CheckOptions
) -> dict[str, Any]:
    """The synthesis problem, and its certificate beside that of the spec's LQR design."""
    import numpy as np

    from lpvtool.analysis import run_check
    from lpvtool.design import design_at_vertices
    from lpvtool.report.build import synthesis_report

    model = prepared.model
    n, m = len(model.states), len(model.inputs)
    R = prepared.spec.design.R if prepared.spec.design.R is not None else np.eye(m)
    lqr: tuple[VertexGains, CheckResult] | str
    try:
        lqr_gains = design_at_vertices(model, DesignSpec("lqr", Q=np.eye(n), R=R))
        lqr = (lqr_gains, run_check(model, lqr_gains, options, truth=prepared.truth))
    except DesignError as exc:
        lqr = f"the LQR design (Q = I, R) failed: {exc}"
    assert designed.synthesis is not None
    return synthesis_report(model, designed.synthesis, (designed.gains, result), lqr)


def _rate_options(
    prepared: Prepared,
    lyapunov: LyapunovForm | None,
    sweep: Sequence[float] | None,
    refine: int | None,
    limits: WorkLimits,
) -> RateOptions | None:
    """The rate-bounded tests run when the spec declares rates, or when asked for.

    Their first SDP is refused above ``limits`` (:func:`lpvtool.pipeline.budget.check_pdlf_work`),
    and the refinement stops below them.
    """
    from lpvtool.analysis.rate_tests import RateOptions
    from lpvtool.lmi.pdlf.solve import RateBox

    spec = prepared.spec
    declared = RateBox(
        tuple(p.name for p in spec.parameters), tuple(p.rate for p in spec.parameters)
    )
    if sweep and declared.arbitrary_rates:
        raise UsageError(
            "--rates scales the declared rate bounds, but the spec declares none: give a "
            "parameter as {range: [min, max], rate: r} (units per second)"
        )
    if declared.arbitrary_rates and lyapunov is None and not sweep:
        return None
    options = RateOptions(
        _scheduling_rates(prepared, declared),
        lyapunov=lyapunov or "affine",
        refine=6 if refine is None else refine,
        sweep=tuple(sweep or ()),
        max_lmis=limits.max_lmis,
    )
    cells = options.cells ** len(prepared.model.parameter_names)
    first = pdlf_lmi_bound(
        prepared.model, depends=options.depends, elevate=options.elevate, cells=cells
    )
    check_pdlf_work(first, limits, cells=cells)
    return options


def _scheduling_rates(prepared: Prepared, declared: RateBox) -> RateBox:
    """The rates of the controller's coordinates: θ's own, or those of ξ(θ) by (R1).

    On a covering or declared ``scheduling:`` variables the controller, and P(ξ), are
    functions of ξ = f(θ); :func:`lpvtool.lmi.pdlf.rate_map.rates_through` bounds ξ̇ from the
    declared bounds of θ̇ over the θ box.
    """
    if prepared.truth is None:
        return declared
    from lpvtool.lmi.pdlf.rate_map import rates_through

    truth = prepared.truth
    plant = truth.model
    by_name = {f.name: f.expression for f in truth.covering.fictitious}
    symbols = dict(zip(plant.parameter_names, plant.symbols, strict=True))
    expressions = [by_name.get(c, symbols.get(c)) for c in truth.covering.coordinates]
    if any(e is None for e in expressions):  # cannot happen; assume nothing if it does
        from lpvtool.lmi.pdlf.solve import RateBox

        return RateBox.arbitrary(truth.covering.coordinates)
    order = [symbols[name] for name in declared.names]
    return rates_through(
        truth.covering.coordinates,
        expressions,
        order,
        plant.polytope.lower,
        plant.polytope.upper,
        declared,
    )


def _rate_check(
    prepared: Prepared, gains: VertexGains, options: CheckOptions, rate_options: RateOptions
) -> RateCheck:
    """The PDLF tests on the plant, held against the true closed loop on the grid."""
    from lpvtool.analysis.grid import grid_data
    from lpvtool.analysis.rate_tests import run_rate_check

    model = prepared.model
    g = grid_data(model, gains.K, options.grid) if options.grid else None
    check = run_rate_check(
        model,
        gains.K,
        rate_options,
        Pi=options.Pi,
        solver=options.solver,
        grid=(g.theta, (g.A, g.Bw, g.C, g.Dw)) if g is not None else None,
        grid_per_axis=options.grid or 11,
    )
    if prepared.truth is None:
        return check
    coords = ", ".join(prepared.truth.covering.coordinates)
    note = (
        f"the controller and P are scheduled on ({coords}); their rates are bounded from the "
        "declared rates of θ by the chain rule over the θ box (eq. R1 of "
        "lpvtool.lmi.pdlf.rate_map), a box that contains every rate θ(t) can produce; the grid "
        "checks the certificate on the box of the scheduling coordinates"
    )
    return replace(check, note=note)


def _augmented_check(
    prepared: Prepared, options: CheckOptions, progress: ProgressHook | None = None
) -> dict[str, Any] | None:
    """LPV control 3 (eqs. 35–36): certify the ε-augmented closed loop with the same tests.

    Runs when the spec has a ``tracking3`` scenario; reported beside the main tests
    with its own verdict, which does not change the main one (it is another controller).
    """
    from lpvtool.analysis import TruePlant, run_check
    from lpvtool.design.augment import augmented_model, augmented_model_vertices
    from lpvtool.report.build import check_report

    scenarios = [s for s in prepared.spec.simulations if s.controller == "tracking3"]
    if not scenarios:
        return None
    eps = scenarios[0].epsilon
    R = prepared.spec.design.R if prepared.spec.design.method == "lqr" else None
    model = augmented_model(prepared.model, eps)
    try:
        design = augmented_model_vertices(prepared.model, eps, R=R)
    except (DesignError, SolverError) as exc:
        # Another controller than the main one: its failure must not stop the main check.
        return {
            "scenario": scenarios[0].name,
            "epsilon": eps,
            "counts_toward_verdict": False,
            "verdict": "inconclusive",
            "summary": f"the augmented design failed: {exc}",
            "tests": [],
            "gains": [],
            "design_notes": [],
        }
    truth = None
    if prepared.truth is not None:
        truth = TruePlant(
            augmented_model(prepared.truth.model, eps),
            prepared.truth.schedule,
            prepared.truth.covering,
        )
    aug_options = replace(options, Pi=None)  # the spec's Π is n×n, not the augmented size
    result = run_check(model, design.gains, aug_options, truth=truth, progress=progress)
    report = check_report(model, design.gains, result, prepared.path)
    notes = list(design.notes)
    if not scenarios[0].epsilon_in_plant:
        notes.append(
            f"scenario {scenarios[0].name} sets epsilon_in_plant: false, so it simulates "
            "another loop than this one: the certified loop is eq. (35) with its εx_o term"
        )
    others = sorted({s.epsilon for s in scenarios} - {eps})
    if others:
        notes.append(f"certified for ε = {eps:g} only; other tracking3 scenarios use {others}")
    if prepared.truth is not None:
        notes.append(
            "certified with the controller scheduled on the covering "
            f"({', '.join(prepared.truth.covering.coordinates)}), as simulate runs it"
        )
    return {
        "scenario": scenarios[0].name,
        "epsilon": eps,
        "design_notes": notes,
        "counts_toward_verdict": False,
        "tests": report["tests"],
        "gains": report["gains"],
        "verdict": result.verdict,
        "summary": result.summary,
    }


def simulate_spec(
    prepared: Prepared,
    *,
    names: Sequence[str] | None = None,
    progress: Callable[[str, float], None] | None = None,
    augmented: AugmentedOptions | None = None,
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
            )
        )
    return tuple(results)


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
