"""One spec's job: what a worker runs for it, containing every error.

What one spec gives is exactly what ``lpvtool check SPEC --json`` gives for the
same path: the parent reads the file's bytes once (with the spec loader's
reading), and the worker decodes and parses them under the same name, through
the same pipeline function as the command.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from lpvtool.batch.discover import sha256_hex
from lpvtool.batch.types import (
    NO_SCENARIOS,
    BatchOptions,
    JobFunction,
    SpecFailure,
    SpecJob,
    SpecResult,
)
from lpvtool.errors import Outcome

if TYPE_CHECKING:
    from lpvtool.pipeline.run import Prepared
    from lpvtool.simulate import SimulationResult

__all__ = ["execute", "run_job", "run_spec"]


def _check(path: str, data: bytes, options: BatchOptions) -> tuple[dict[str, Any], Prepared]:
    """``lpvtool check PATH --json``, on the given bytes: the same pipeline functions.

    The check's options are built by the constructor ``lpvtool check`` uses
    (:func:`lpvtool.pipeline.run.check_options`), from the batch's validated options.
    Returns the report and the prepared spec, so that a simulation schedules the
    controller exactly as the check did (``--cover`` included).
    """
    import hashlib

    from lpvtool.pipeline.budget import WorkLimits
    from lpvtool.pipeline.run import check_options, check_spec, prepare
    from lpvtool.pipeline.spec_budget import check_spec_work
    from lpvtool.spec import decode_spec, parse_spec

    def budget(outline: Any) -> None:  # as check does, before the model is built
        if not options.cover:
            check_spec_work(outline, WorkLimits(), what=path, solver=options.solver)

    spec = parse_spec(
        decode_spec(data, file=path),
        file=path,
        sha256=hashlib.sha256(data).hexdigest(),
        outline=budget,
    )
    prepared = prepare(spec, path, cover=options.cover)
    run = check_spec(
        prepared,
        check_options(
            prepared,
            gamma=options.gamma,
            solver=options.solver,
            grid=options.grid,
            scale=options.scale,
        ),
    )
    return run.report, run.prepared


def _simulate(
    prepared: Prepared,
    path: str,
    simulate: Callable[[Prepared], Sequence[SimulationResult]] | None,
) -> tuple[dict[str, Any] | None, str | None]:
    """Run the spec's scenarios as ``lpvtool simulate SPEC --json`` does.

    Through :func:`lpvtool.pipeline.simulate.simulate_spec` (unless ``simulate`` replaces it)
    on the check's own ``Prepared``, so declared scheduling variables and ``--cover``
    reach the controller. A spec without a ``simulations:`` section gets a note, not an
    error (``lpvtool simulate`` alone would exit 2 on it; a batch folder may mix specs).
    """
    from lpvtool.report.build import jsonable, simulation_report

    if not prepared.spec.simulations:
        return None, NO_SCENARIOS
    if simulate is None:
        from lpvtool.pipeline.simulate import simulate_spec

        simulate = simulate_spec
    return jsonable(simulation_report(simulate(prepared), path)), None


def run_spec(
    path: str,
    data: bytes,
    options: BatchOptions,
    *,
    simulate: Callable[[Prepared], Sequence[SimulationResult]] | None = None,
) -> SpecResult:
    """Design and check one spec (and simulate it), containing every error.

    Parameters
    ----------
    path
        The spec's path, used in the report and in messages.
    data
        The spec file's bytes.
    options
        What to run.
    simulate
        Runs the prepared spec's scenarios; None is
        :func:`lpvtool.pipeline.simulate.simulate_spec`, what ``lpvtool simulate`` runs.

    Returns
    -------
    SpecResult
        The ``check`` report and its verdict, or an ``error`` outcome with the
        message ``lpvtool check`` would print (``refuted``, with that message, when a
        synthesis proved that no gain exists). With ``options.simulate``, the
        scenarios run after the check, as ``lpvtool simulate SPEC --json`` runs
        them; a spec without scenarios gets a note. A failing simulation makes
        the outcome ``error`` but keeps the check report.
    """
    start = time.perf_counter()
    report: dict[str, Any] | None = None
    simulation: dict[str, Any] | None = None
    notes: list[str] = []
    failure: SpecFailure | None = None
    try:
        report, prepared = _check(path, data, options)
        if options.simulate:
            simulation, note = _simulate(prepared, path, simulate)
            if note:
                notes.append(note)
    except Exception as exc:  # contained: reported as this spec's error
        failure = SpecFailure.of(exc)
    outcome: Outcome = "error" if failure or report is None else report["verdict"]
    if report is None and failure is not None and failure.kind == "infeasible":
        outcome = "refuted"  # a synthesis proved that no gain exists: exit 1, as check
    return SpecResult(
        spec=path,
        sha256=sha256_hex(data),
        outcome=outcome,
        report=report,
        error=failure,
        simulation=simulation,
        notes=tuple(notes),
        seconds=time.perf_counter() - start,
    )


def run_job(job: SpecJob, options: BatchOptions) -> SpecResult:
    """The job of one spec that was read: :func:`run_spec` on its bytes."""
    from lpvtool.numerics.precision import working_precision

    if job.data is None:
        failure = SpecFailure("bad_input", job.read_error or f"{job.path}: cannot read")
        return SpecResult(job.path, None, "error", error=failure)
    with working_precision():  # arb at the precision `lpvtool check` runs at: the same report
        return run_spec(job.path, job.data, options)


def execute(function: JobFunction, job: SpecJob, options: BatchOptions) -> SpecResult:
    """What a worker runs: ``function(job, options)``, with any escaping error contained."""
    start = time.perf_counter()
    try:
        return function(job, options)
    except Exception as exc:
        failure = SpecFailure.of(exc)
        return SpecResult(
            job.path, job.sha256, "error", error=failure, seconds=time.perf_counter() - start
        )
