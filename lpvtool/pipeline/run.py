"""The main job as one pure function: spec → model (or its covering) → gains → check → report.

``lpvtool check``, ``lpvtool design`` and ``lpvtool batch`` all go through here, so a
batch report is exactly what the single command gives.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, get_args

from lpvtool.errors import (
    DesignError,
    ModelError,
    SolverError,
    SpecError,
    UnsupportedDomain,
    UsageError,
)
from lpvtool.pipeline.budget import (
    WorkEstimate,
    WorkLimits,
    check_pdlf_work,
    check_vertices,
    check_work,
    estimate_work,
    pdlf_lmi_bound,
)
from lpvtool.pipeline.spec_budget import check_spec_vertices
from lpvtool.plant.model import LPVModel, build_model
from lpvtool.progress import ProgressHook, notify
from lpvtool.spec.types import ConditionRequest, DesignSpec, Spec

# The analysis, the design and the LMI modules are imported by the functions that run
# them: `lpvtool vertices` and `prepare` need none of PICOS, scipy.signal, scipy.optimize.
if TYPE_CHECKING:
    from lpvtool.analysis import CheckOptions, CheckResult, TruePlant
    from lpvtool.analysis.actuator import ActuatorCheck
    from lpvtool.analysis.companions import AugmentedCheck, SynthesisCheck
    from lpvtool.analysis.rate_tests import RateCheck, RateOptions
    from lpvtool.design import VertexGains
    from lpvtool.lmi.conic.solve import SolverOptions
    from lpvtool.lmi.pdlf.solve import LyapunovForm, RateBox
    from lpvtool.numerics.exact import Exact
    from lpvtool.plant.discretize import ZohDiscretisation
    from lpvtool.synth import SynthesisOptions, SynthesisResult

__all__ = [
    "CheckRun",
    "DesignRun",
    "Prepared",
    "RateRequest",
    "check_options",
    "check_spec",
    "design_for",
    "design_run",
    "prepare",
    "synthesis_options",
]


@dataclass(frozen=True)
class Prepared:
    """The model the controller and LMIs use, and the true plant when it is a covering."""

    spec: Spec
    path: str
    model: LPVModel
    truth: TruePlant | None = None
    #: The zoh discretisation that ``discretize:`` asked for (``model`` is its discrete
    #: model on the whole box), or None.
    discretisation: ZohDiscretisation | None = None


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
    check_spec_vertices(
        spec.outline(), limits, what=path
    )  # before the classification of build_model
    plant = build_model(spec)
    check_vertices(plant, limits, what=path)
    discretisation = None
    if spec.discretize is not None:
        from lpvtool.pipeline.discretize import discretize_spec

        discretisation = discretize_spec(spec, path, plant)
        plant = discretisation.model
    if discretisation is not None and cover:
        raise UsageError(
            f"{path} asks for discretize; the automatic covering of a discretised plant is not "
            "supported (the remainder would have to be carried through it): drop the "
            "automatic covering"
        )
    if spec.scheduling and cover:
        raise UsageError(
            f"{path} declares scheduling variables ({', '.join(spec.scheduling)}); the "
            "automatic covering would add its own on top, which is not supported: drop the "
            "automatic covering or the scheduling section"
        )
    if not (spec.scheduling or cover):
        _check_gain_count(spec, path, plant, "the box of the declared parameters")
        return Prepared(spec, path, plant, discretisation=discretisation)
    from lpvtool.plant.cover import auto_cover, schedule_model

    if spec.scheduling:
        model, covering = schedule_model(
            plant, spec.scheduling, declared=True, exact=spec.exact_scheduling
        )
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


def synthesis_options(
    prepared: Prepared, *, solver: SolverOptions | None = None
) -> SynthesisOptions:
    """The options of a ``method: synthesis`` spec, solved with ``solver`` (default: Clarabel)."""
    import numpy as np

    from lpvtool.lmi.conic.solve import SolverOptions
    from lpvtool.synth import Region, SynthesisOptions

    spec = prepared.spec
    syn = spec.design.synthesis
    assert syn is not None
    _refuse_region(prepared)
    region = Region(
        decay=syn.region.decay,
        damping=syn.region.damping,
        max_speed=syn.region.max_speed,
        center=syn.region.center,
    )
    return SynthesisOptions(
        objective=syn.objective,
        gamma=syn.gamma,
        max_gain=syn.max_gain,
        region=region,
        Pi=spec.analysis.Pi,
        R=spec.design.R,
        x0=None if syn.x0 is None else np.array(syn.x0, dtype=float),
        solver=solver if solver is not None else SolverOptions(),
    )


def _refuse_region(prepared: Prepared) -> None:
    """A region key without a meaning in the plant's time domain: a located SpecError."""
    from lpvtool.synth.discrete import discrete_region_refusal
    from lpvtool.synth.types import Region

    syn = prepared.spec.design.synthesis
    assert syn is not None
    discrete = prepared.model.domain.kind == "discrete"
    message = key = None
    if discrete:
        region = Region(damping=syn.region.damping)
        refusal = discrete_region_refusal(region)
        if refusal is not None:
            key, message = "damping", "on a discrete plant, " + refusal.split(": ", 1)[1]
    elif syn.region.center is not None:
        key = "center"
        message = (
            "center is a discrete-time key (the disk |z − center| < max_speed); a continuous "
            "plant's disk is centred at the origin: remove it"
        )
    if key is not None and message is not None:
        path = f"design.region.{key}"
        line, col = prepared.spec.where(path)
        raise SpecError(message, file=prepared.path, path=path, line=line, column=col)


def design_run(prepared: Prepared, *, solver: SolverOptions | None = None) -> DesignRun:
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
    from lpvtool.synth.realism import implementation_warnings

    covering = prepared.truth.covering if prepared.truth is not None else None
    plant = prepared.truth.model if prepared.truth is not None else None
    if prepared.spec.design.synthesis.objective == "actuator_region":  # type: ignore[union-attr]
        from lpvtool.analysis.actuator_synthesis import synthesize_from_spec

        result = synthesize_from_spec(prepared.spec, m, prepared.path, solver)
    else:
        options = synthesis_options(prepared, solver=solver)
        result = synthesize(m, options, covering=covering, plant=plant)
    result = replace(result, warnings=implementation_warnings(m, result.K))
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
    from lpvtool.spec.lazy import shape_of

    rows, cols = shape_of(spec.matrices, match.group(1))
    row, col = int(match.group(2)), int(match.group(3))
    if row >= rows or col >= cols:
        return ""
    if spec.exact_matrices is not None:  # the exact reading: no sympy
        denominator, depends = _exact_denominator(
            spec.exact_matrices[match.group(1)][row * cols + col]
        )
    else:
        import sympy

        den = sympy.denom(sympy.together(spec.matrices[match.group(1)][row, col]))
        denominator, depends = str(den), {str(s) for s in den.free_symbols}
    keys = []
    for p in spec.parameters:
        if p.name in depends:
            line = spec.where(f"parameters.{p.name}")[0]
            at = f", line {line}" if line is not None else ""
            keys.append(f"parameters.{p.name} ([{p.lower:g}, {p.upper:g}]{at})")
    if not keys:
        return ""
    return (
        f"; its denominator {denominator} depends on {' and '.join(keys)}: a range on "
        "which it stays away from 0 removes the pole"
    )


def _exact_denominator(entry: Exact) -> tuple[str, set[str]]:
    """An exact entry's denominator as sympy's ``together`` writes it, and its parameters.

    sympy's form is c·N/D with N and D primitive integer polynomials: ``together`` puts
    the denominator of the rational c into D (``-1/(R*C)`` with C = 47/10⁶ is
    ``-1000000/(47*R)``: 47*R). Printed as sympy does when it can (else flint's text).
    """
    from fractions import Fraction
    from math import gcd, lcm

    import flint

    from lpvtool.numerics.exact import Exact as _Exact
    from lpvtool.numerics.exact import sympy_sum_text, sympy_text

    def content(poly: Any) -> Fraction:  # poly = content × a primitive integer polynomial
        coeffs = [Fraction(int(c.p), int(c.q)) for c in poly.coeffs()]
        return Fraction(gcd(*(c.numerator for c in coeffs)), lcm(*(c.denominator for c in coeffs)))

    c_num, c_den = content(entry.num), content(entry.den)
    scale = (c_num / c_den).denominator / c_den
    poly = entry.den * flint.fmpq(scale.numerator, scale.denominator)
    value = _Exact(poly, entry.den.context().from_dict({}) + 1, entry.parameters, entry.atoms)
    text = sympy_text(value) or sympy_sum_text(value) or str(value)
    return text, value.free_parameters()


def _model_path(spec: Spec, message: str) -> str:
    """The parameter a model error names (``parameters.R``), else the ``model`` section."""
    for p in spec.parameters:
        if re.search(rf"(?<![\w.]){re.escape(p.name)}(?![\w(])", message):
            return f"parameters.{p.name}"
    return "model"


@dataclass(frozen=True)
class CheckRun:
    """Everything ``check`` produced: the typed results and the report built from them once."""

    prepared: Prepared
    gains: VertexGains
    result: CheckResult
    report: dict[str, Any]  # JSON: built by lpvtool.report.build.check_report, never patched
    synthesis: SynthesisResult | None = None
    rate_check: RateCheck | None = None
    augmented: AugmentedCheck | None = None
    synthesis_check: SynthesisCheck | None = None
    actuator: ActuatorCheck | None = None
    #: For a ``discretize:`` spec, the same check of the continuous plant before it was
    #: sampled (its report is the ``continuous`` block of this one), else None.
    continuous: CheckRun | None = None


@dataclass(frozen=True)
class RateRequest:
    """What is asked of the rate-bounded (PDLF) tests, validated on construction.

    :func:`check_spec` turns it into :class:`lpvtool.analysis.rate_tests.RateOptions`
    with the spec's declared rate bounds.

    Attributes
    ----------
    lyapunov
        The form of P(θ) (``--lyapunov``); None: affine, and the tests run only when the
        spec declares rate bounds.
    sweep
        Scalings ≥ 0 of the declared rate bounds for the sweep of γ (``--rates``).
    refine
        Adaptive subdivision rounds; None: 6.
    """

    lyapunov: LyapunovForm | None = None
    sweep: tuple[float, ...] = ()
    refine: int | None = None

    def __post_init__(self) -> None:
        from lpvtool.lmi.pdlf.types import LyapunovForm

        forms = get_args(LyapunovForm)
        if self.lyapunov is not None and self.lyapunov not in forms:
            raise ValueError(
                f"RateRequest.lyapunov: expected one of {', '.join(forms)}, found {self.lyapunov!r}"
            )
        sweep = tuple(self.sweep)
        if not all(isinstance(x, (int, float)) and x >= 0 for x in sweep):
            raise ValueError(f"RateRequest.sweep: expected scalings ≥ 0, found {sweep!r}")
        object.__setattr__(self, "sweep", tuple(float(x) for x in sweep))
        refine = self.refine
        if refine is not None and (isinstance(refine, bool) or not isinstance(refine, int)):
            raise ValueError(f"RateRequest.refine: expected an integer ≥ 0, found {refine!r}")
        if refine is not None and refine < 0:
            raise ValueError(f"RateRequest.refine: expected an integer ≥ 0, found {refine}")


def check_options(
    prepared: Prepared,
    *,
    gamma: float | None = None,
    solver: str = "clarabel",
    grid: int = 11,
    scale: bool = True,
    conditions: ConditionRequest | None = None,
    elevate: int | None = None,
    refine_tolerance: float | None = None,
) -> CheckOptions:
    """The options of ``check`` on ``prepared``: the one place they are built.

    ``gamma``, ``conditions`` and ``elevate`` override ``analysis.gamma``,
    ``analysis.conditions`` and ``analysis.elevate``; Π is the spec's;
    ``refine_tolerance`` is where the refinement stops (proven / floor; else the spec's
    ``analysis.tolerance``, else 2 %). The CLI
    (``check``) and the batch jobs build their options here, from their validated flags.

    Raises
    ------
    ValueError
        A value :class:`lpvtool.analysis.CheckOptions` refuses (``grid`` = 1, say).
    lpvtool.errors.SpecError, lpvtool.errors.UsageError
        An elevation that does not fit the parameters.
    """
    from lpvtool.analysis import CheckOptions
    from lpvtool.analysis.refine import RefineBudget
    from lpvtool.lmi.conic.solve import SolverOptions
    from lpvtool.lmi.relaxations.conditions import elevation_for

    analysis = prepared.spec.analysis
    chosen = elevate if elevate is not None else analysis.elevate
    if elevate is None and isinstance(chosen, dict):
        _locate_unknown_elevation(prepared.spec, chosen, prepared.model.parameter_names)
    return CheckOptions(
        gamma=gamma if gamma is not None else analysis.gamma,
        Pi=analysis.Pi,
        solver=SolverOptions(solver=solver, scale=scale),
        grid=grid,
        conditions=conditions if conditions is not None else analysis.conditions,
        elevate=elevation_for(chosen, prepared.model.parameter_names),
        refine=RefineBudget(tolerance=_tolerance(refine_tolerance, analysis.tolerance)),
        rate_limited=tuple(
            p.name
            for p in prepared.spec.parameters
            if p.rate is not None and all(math.isfinite(r) for r in p.rate)
        ),
    )


def _tolerance(asked: float | None, spec: float | None) -> float:
    """Where refinement stops: ``--tolerance``, else ``analysis.tolerance``, else 2 %."""
    from lpvtool.analysis.refine import DEFAULT_TOLERANCE

    return asked if asked is not None else spec if spec is not None else DEFAULT_TOLERANCE


def _locate_unknown_elevation(spec: Spec, chosen: Mapping[str, int], names: Sequence[str]) -> None:
    """The spec's own ``analysis.elevate`` mapping: a name the LMIs do not use, located."""
    unknown = [k for k in chosen if k not in names]
    if unknown:
        path = f"analysis.elevate.{unknown[0]}"
        line, column = spec.where(path)
        raise SpecError(
            f"{', '.join(unknown)} is not a parameter of the LMIs, which use "
            f"({', '.join(names)}) (the scheduling coordinates); elevate those instead",
            file=spec.file,
            path=path,
            line=line,
            column=column,
        )


def work_estimate(prepared: Prepared, options: CheckOptions | None = None) -> WorkEstimate:
    """The LMIs per test and the grid points of :func:`check_spec` with the same options.

    ``check_spec`` refuses above its limits on this estimate; the CLI shows it before
    a large run. Cheap: the model's classification is already cached.
    """
    from lpvtool.lmi.relaxations.conditions import elevation_for

    options = options if options is not None else check_options(prepared)
    truth_model = prepared.truth.model if prepared.truth is not None else None
    estimate = estimate_work(
        prepared.model,
        grid=options.grid,
        truth=truth_model,
        conditions=options.conditions,
        elevation=elevation_for(options.elevate, prepared.model.parameter_names),
    )
    if prepared.discretisation is None:
        return estimate
    # A discretised spec runs the continuous check too (what sampling costs): both count.
    return replace(
        estimate,
        zoh_cells=len(prepared.discretisation.cells),
        companion=work_estimate(_before_sampling(prepared, design=False), options),
    )


def _before_sampling(prepared: Prepared, *, design: bool = True) -> Prepared:
    """The continuous plant that ``discretize:`` sampled, prepared as its own check.

    The design is the spec's own in continuous time: LQR with the same Q and R (the limit of
    dlqr as Ts → 0), the same given gains, and for ``place`` the poles s = ln(p)/Ts whose
    zoh images are the spec's discrete poles p (``design=False``: the spec as it is, for
    the work estimate).

    Raises
    ------
    DesignError
        A pole p = 0 (deadbeat), which no continuous pole samples to.
    """
    import cmath

    zoh = prepared.discretisation
    assert zoh is not None
    spec = prepared.spec
    given = spec.design
    if design and given.method == "place" and given.poles is not None:
        if any(p == 0 for p in given.poles):
            raise DesignError(
                "a pole p = 0 (deadbeat) is the image of no continuous pole: the continuous "
                "design has no counterpart to compare with"
            )
        Ts = zoh.sample_time
        poles = [cmath.log(complex(p)) / Ts for p in given.poles]
        spec = replace(
            spec,
            design=replace(given, poles=tuple(s.real if s.imag == 0 else s for s in poles)),
        )
    return replace(prepared, spec=spec, model=zoh.continuous, discretisation=None)


def check_spec(
    prepared: Prepared,
    options: CheckOptions | None = None,
    *,
    rates: RateRequest | None = None,
    limits: WorkLimits | None = None,
    progress: ProgressHook | None = None,
    tolerance: float | None = None,
) -> CheckRun:
    """Design and run every LMI test, then build the report once.

    ``options`` come from :func:`check_options` (default: the spec's own analysis
    options); their solver name is validated where the flags are read
    (``lpvtool.cli.options.validate_run_options``, for ``check`` and ``batch``). The LMIs
    per test and the grid points are estimated first and refused above ``limits`` (default
    :class:`~lpvtool.pipeline.budget.WorkLimits`). The rate-bounded (PDLF) tests run when
    the spec declares rate bounds or ``rates.lyapunov`` is given (see :class:`RateRequest`).
    ``progress``, when given, is called with a :class:`~lpvtool.progress.ProgressEvent` as
    each stage starts (kind ``stage``) and, from :func:`lpvtool.analysis.run_check`, as each
    piece of its work starts (the core never prints). The refinement of γ_min
    (``options.refine``, :mod:`lpvtool.analysis.refine`) adds at most
    ``limits.max_lmis`` LMIs per test.
    """
    from lpvtool.analysis import run_check
    from lpvtool.report.build import check_report

    def say(stage: str) -> None:
        notify(progress, "stage", stage)

    spec = prepared.spec
    options = options if options is not None else check_options(prepared)
    limits = limits if limits is not None else WorkLimits()
    if options.refine.max_lmis > limits.max_lmis:  # --max-lmis bounds the refinement too
        options = replace(options, refine=replace(options.refine, max_lmis=limits.max_lmis))
    estimate = work_estimate(prepared, options)
    check_work(estimate, limits)
    rate_options = _rate_options(prepared, rates or RateRequest(), limits)
    say(f"designing the vertex gains ({prepared.model.polytope.n_vertices} vertices)")
    designed = design_run(prepared, solver=options.solver)
    gains = designed.gains
    actuator = None
    if spec.input_bounds is not None:  # first: bounds that exclude an equilibrium are exit 2
        say("the certified region under the actuator limits (input_bounds)")
        actuator = _actuator_check(prepared, gains, options)
    say(
        f"building and solving the LMI tests (up to {estimate.n_lmis:,} LMIs each), "
        f"verifying them, then the grid ({estimate.grid_points:,} points)"
    )
    try:
        result = run_check(prepared.model, gains, options, truth=prepared.truth, progress=progress)
    except ModelError as exc:
        where = _model_path(spec, str(exc))
        raise ModelError(_located(spec, prepared.path, str(exc), where)) from exc
    if any(s.controller == "tracking3" for s in spec.simulations):
        say("the augmented loop of eq. (35) (LPV control 3)")
    augmented = _augmented_check(prepared, options, progress)
    rate_check = rate_note = None
    if rate_options is not None:
        try:
            rate_check = _rate_check(prepared, gains, options, rate_options)
        except UnsupportedDomain as exc:  # a discrete plant's per-step rates: not yet tested
            rate_note = f"the rate-bounded tests were not run: {exc}"
    synthesis = None
    if designed.synthesis is not None:
        synthesis = _synthesis_check(prepared, designed.synthesis, options)
    continuous = continuous_failure = None
    if prepared.discretisation is not None:
        say("the same check of the continuous plant before sampling (what sampling costs)")
        try:
            continuous = check_spec(
                _before_sampling(prepared),
                options,
                rates=rates,
                limits=limits,
                progress=progress,
                tolerance=tolerance,
            )
        except (DesignError, SolverError) as exc:  # a comparison: it must not stop the check
            continuous_failure = f"the continuous check could not run: {exc}"
    report = check_report(
        prepared.model,
        gains,
        result,
        prepared.path,
        augmented=augmented,
        rate_check=rate_check,
        synthesis=synthesis,
        spec_sha256=spec.sha256,
        rate_note=rate_note,
        actuator=actuator,
        continuous=continuous.report if continuous is not None else continuous_failure,
    )
    return CheckRun(
        prepared,
        gains,
        result,
        report,
        designed.synthesis,
        rate_check,
        augmented,
        synthesis,
        actuator,
        continuous,
    )


def _actuator_check(prepared: Prepared, gains: VertexGains, options: CheckOptions) -> ActuatorCheck:
    """The test under actuator limits (:mod:`lpvtool.analysis.actuator`), beside the others."""
    from lpvtool.analysis.actuator import actuator_check

    spec = prepared.spec
    assert spec.input_bounds is not None
    return actuator_check(
        prepared.model,
        gains,
        input_bounds=spec.input_bounds,
        scenarios=spec.simulations,
        state_box=spec.state_bounds,
        request=options.conditions,
        elevate=options.elevate,
        solver=options.solver,
        file=prepared.path,
        locate=spec.where,
    )


def _synthesis_check(
    prepared: Prepared, synthesis: SynthesisResult, options: CheckOptions
) -> SynthesisCheck:
    """The synthesis, and beside it the certificate of the spec's LQR design (Q = I, R)."""
    import numpy as np

    from lpvtool.analysis import run_check
    from lpvtool.analysis.companions import SynthesisCheck
    from lpvtool.design import design_at_vertices

    model = prepared.model
    n, m = len(model.states), len(model.inputs)
    R = prepared.spec.design.R if prepared.spec.design.R is not None else np.eye(m)
    try:
        lqr_gains = design_at_vertices(model, DesignSpec("lqr", Q=np.eye(n), R=R))
        lqr_result = run_check(model, lqr_gains, options, truth=prepared.truth)
    except DesignError as exc:
        return SynthesisCheck(synthesis, lqr_failure=f"the LQR design (Q = I, R) failed: {exc}")
    return SynthesisCheck(synthesis, lqr_gains, lqr_result)


def _rate_options(
    prepared: Prepared, request: RateRequest, limits: WorkLimits
) -> RateOptions | None:
    """The rate-bounded tests run when the spec declares rates, or when asked for.

    Their first SDP is refused above ``limits`` (:func:`lpvtool.pipeline.budget.check_pdlf_work`),
    and the refinement stops below them.
    """
    from lpvtool.lmi.pdlf.types import RateBox  # the rate tests' modules only when they run

    spec = prepared.spec
    declared = RateBox(
        tuple(p.name for p in spec.parameters),
        tuple(p.rate for p in spec.parameters),
        per_step=spec.sample_time is not None,
    )
    sweep, lyapunov = request.sweep, request.lyapunov
    if sweep and declared.arbitrary_rates:
        raise UsageError(
            "--rates scales the declared rate bounds, but the spec declares none: give a "
            "parameter as {range: [min, max], rate: r} (units per second)"
        )
    if declared.arbitrary_rates and lyapunov is None and not sweep:
        return None
    from lpvtool.analysis.rate_tests import DEFAULT_REFINE_ROUNDS, RateOptions

    options = RateOptions(
        _scheduling_rates(prepared, declared),
        lyapunov=lyapunov or "affine",
        refine=DEFAULT_REFINE_ROUNDS if request.refine is None else request.refine,
        sweep=sweep,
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
    from lpvtool.numerics.exact import Exact, exact_symbol

    symbols: dict[str, Any]
    if all(isinstance(e, Exact) for e in by_name.values()):  # python-flint: no sympy
        symbols = {n: exact_symbol(n, plant.parameter_names) for n in plant.parameter_names}
    else:
        symbols = dict(zip(plant.parameter_names, plant.symbols, strict=True))
    expressions = [by_name.get(c, symbols.get(c)) for c in truth.covering.coordinates]
    if any(e is None for e in expressions):  # cannot happen; assume nothing if it does
        from lpvtool.lmi.pdlf.solve import RateBox

        return RateBox.arbitrary(truth.covering.coordinates)
    order = [symbols[name] for name in declared.names]  # exact: str() is the name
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
    """The PDLF tests on the plant, held against the true closed loop on the grid.

    Their refinement stops where γ_min's does (``--tolerance``, ``analysis.tolerance``).
    """
    from lpvtool.analysis.grid import grid_data
    from lpvtool.analysis.rate_tests import run_rate_check

    rate_options = replace(rate_options, tolerance=options.refine.tolerance)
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
) -> AugmentedCheck | None:
    """LPV control 3 (eqs. 35–36): certify the ε-augmented closed loop with the same tests.

    Runs when the spec has a ``tracking3`` scenario; reported beside the main tests
    with its own verdict, which does not change the main one (it is another controller).
    """
    scenarios = [s for s in prepared.spec.simulations if s.controller == "tracking3"]
    if not scenarios:
        return None
    from lpvtool.analysis import TruePlant, run_check
    from lpvtool.analysis.companions import AugmentedCheck
    from lpvtool.design.augment import augmented_model, augmented_model_vertices

    eps = scenarios[0].epsilon
    R = prepared.spec.design.R if prepared.spec.design.method == "lqr" else None
    model = augmented_model(prepared.model, eps)
    try:
        design = augmented_model_vertices(prepared.model, eps, R=R)
    except (DesignError, SolverError) as exc:
        # Another controller than the main one: its failure must not stop the main check.
        return AugmentedCheck(scenarios[0].name, eps, failure=str(exc))
    truth = None
    if prepared.truth is not None:
        truth = TruePlant(
            augmented_model(prepared.truth.model, eps),
            prepared.truth.schedule,
            prepared.truth.covering,
        )
    aug_options = replace(options, Pi=None)  # the spec's Π is n×n, not the augmented size
    result = run_check(model, design.gains, aug_options, truth=truth, progress=progress)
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
    return AugmentedCheck(scenarios[0].name, eps, tuple(notes), model, design.gains, result)
