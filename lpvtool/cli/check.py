"""The spec commands: ``vertices``, ``design``, ``check``, ``cover`` and ``schema``."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer
from rich.text import Text

from lpvtool.cli.base import (
    EXIT_CODES_HELP,
    LpvCommand,
    check_write_targets,
    emit,
    epilog,
    err,
    exit_code,
    find_spec,
    refuse_overwriting,
    run_command,
)
from lpvtool.cli.baseline import (
    AllowStaleOpt,
    BaselineOpt,
    BaselineRun,
    ToleranceOpt,
    UpdateBaselineOpt,
    baseline_outcome,
    prepare_baseline,
    print_comparison,
)
from lpvtool.cli.options import (
    ConditionsOpt,
    CoverOpt,
    ElevateOpt,
    GammaOpt,
    GridOpt,
    JsonOpt,
    LyapunovOpt,
    MaxLmisOpt,
    MaxMemoryOpt,
    NoScaleOpt,
    OutOpt,
    QuietOpt,
    RatePlotOpt,
    RatesOpt,
    RefineOpt,
    RefineToleranceOpt,
    SolverOpt,
    SpecArg,
    VerboseOpt,
    check_options,
    conditions_request,
    rate_request,
    rate_scalings,
    resolve_run_options,
    validate_run_options,
)

if TYPE_CHECKING:
    from lpvtool.pipeline.budget import WorkLimits
    from lpvtool.pipeline.run import Prepared

__all__ = ["check", "cover_command", "design", "register", "schema", "vertices"]


def _limits(max_lmis: int | None, max_memory: float | None = None) -> WorkLimits:
    """The work limits of ``--max-lmis`` and ``--max-memory`` in GiB (None: the defaults)."""
    from lpvtool.pipeline.budget import WorkLimits

    given: dict[str, int] = {} if max_lmis is None else {"max_lmis": max_lmis}
    if max_memory is not None:
        given["max_memory"] = max(int(max_memory * 2**30), 1)
    return WorkLimits(**given)


def _load(
    spec: Path | None,
    *,
    cover: bool = False,
    output: Path | None = None,
    max_lmis: int | None = None,
    budget: Callable[[Any], object] | None = None,
) -> Prepared:
    """Find and load SPEC, then apply its scheduling variables or --cover's.

    The vertex count, then ``budget`` (given the spec's outline), are checked while the
    spec is read, before any expression is parsed (:mod:`lpvtool.pipeline.spec_budget`).
    """
    from lpvtool.pipeline.spec_budget import check_spec_vertices
    from lpvtool.spec import load_spec

    check_write_targets(output=output)
    path = find_spec(spec)
    refuse_overwriting(path, output)

    def outline(found: Any) -> None:
        check_spec_vertices(found, _limits(max_lmis), what=str(path))
        if budget is not None:
            budget(found)

    loaded = load_spec(path, outline=outline)  # spec errors come before the pipeline's imports
    from lpvtool.pipeline.run import prepare

    return prepare(loaded, str(path), cover=cover, limits=_limits(max_lmis))


#: A report and the function that renders it on a console.
Report = tuple[dict[str, Any], Callable[[dict[str, Any], Any], None]]


def _spec_report_command(build: Callable[[Prepared], Report]) -> Callable[..., None]:
    """The command ``SPEC [--cover] [--json] [-o FILE] [--max-lmis N]`` of ``build``'s report.

    ``build`` receives the prepared spec and returns the report and its renderer; its
    name and docstring are the command's.
    """

    def command(
        spec: SpecArg = None,
        cover: CoverOpt = False,
        as_json: JsonOpt = False,
        output: OutOpt = None,
        max_lmis: MaxLmisOpt = None,
    ) -> None:
        def body() -> int:
            report, render = build(_load(spec, cover=cover, output=output, max_lmis=max_lmis))
            emit(report, as_json=as_json, output=output, render=render)
            return 0

        run_command(body)

    command.__name__ = command.__qualname__ = build.__name__
    command.__doc__ = build.__doc__
    return command


@_spec_report_command
def vertices(loaded: Prepared) -> Report:
    """List the 2^q vertices in eq. (8) order and how each matrix depends on θ."""
    from lpvtool.render.tables import render_vertices
    from lpvtool.report.build import vertices_report

    return vertices_report(loaded.model, loaded.path), render_vertices


@_spec_report_command
def design(loaded: Prepared) -> Report:
    """Design K_i at every vertex: vertices, gains and closed-loop poles."""
    from lpvtool.cli.progress import stage_progress
    from lpvtool.pipeline.run import design_run
    from lpvtool.progress import notify
    from lpvtool.render.tables import render_design
    from lpvtool.report.build import design_report

    with stage_progress() as progress:
        vertices = loaded.model.polytope.n_vertices
        notify(progress, "stage", f"designing the vertex gains ({vertices} vertices)")
        designed = design_run(loaded)
    report = design_report(loaded.model, designed.gains, loaded.path, synthesis=designed.synthesis)
    return report, render_design


def check(
    spec: SpecArg = None,
    gamma: GammaOpt = None,
    solver: SolverOpt = None,
    grid: GridOpt = None,
    cover: CoverOpt = False,
    no_scale: NoScaleOpt = False,
    as_json: JsonOpt = False,
    output: OutOpt = None,
    conditions: ConditionsOpt = None,
    elevate: ElevateOpt = None,
    lyapunov: LyapunovOpt = None,
    rates: RatesOpt = None,
    refine: RefineOpt = None,
    plot: RatePlotOpt = None,
    max_lmis: MaxLmisOpt = None,
    max_memory: MaxMemoryOpt = None,
    verbose: VerboseOpt = False,
    quiet: QuietOpt = False,
    baseline: BaselineOpt = None,
    update_baseline: UpdateBaselineOpt = False,
    tolerance: ToleranceOpt = None,
    allow_stale_baseline: AllowStaleOpt = False,
    refine_tolerance: RefineToleranceOpt = None,
) -> None:
    """Run every LMI test: a line per test, then the verdict line with γ (-v: all detail)."""

    def body() -> int:
        base = BaselineRun.of(
            baseline, update=update_baseline, tolerance=tolerance, allow_stale=allow_stale_baseline
        )
        solver_, grid_ = resolve_run_options(solver=solver, grid=grid)
        validate_run_options(gamma=gamma, solver=solver_)
        limits = _limits(max_lmis, max_memory)

        def budget(outline: Any) -> object:  # before the model is built
            from lpvtool.pipeline.spec_budget import check_spec_work

            if cover:  # the covering's coordinates are known only from the model
                return None
            request = conditions_request(conditions)
            return check_spec_work(
                outline,
                limits,
                what=outline.file,
                conditions=request,
                elevate=elevate,
                solver=solver_,
            )

        loaded = _load(spec, cover=cover, output=output, max_lmis=max_lmis, budget=budget)
        held = prepare_baseline(base, base.path, _read_sha(loaded)) if base is not None else None
        from lpvtool.cli.progress import announce_work, stage_progress
        from lpvtool.pipeline.run import (
            check_spec,  # after the spec: its errors come before imports
        )
        from lpvtool.render.tables import render_check

        scalings = rate_scalings(rates)
        _check_plot(plot, scalings)
        options = check_options(
            loaded,
            gamma=gamma,
            solver=solver_,
            grid=grid_,
            scale=not no_scale,
            conditions=conditions,
            elevate=elevate,
            refine_tolerance=refine_tolerance,
        )
        rate_req = rate_request(lyapunov=lyapunov, rates=scalings, refine=refine)
        announce_work(loaded, options, verbose=verbose, quiet=quiet)
        with stage_progress(quiet=quiet) as progress:
            run = check_spec(loaded, options, rates=rate_req, limits=limits, progress=progress)
        if plot is not None and "rate_sweep" in run.report:
            from lpvtool.render.rates import rate_sweep_figure
            from lpvtool.report.files import write_bytes_atomic

            fmt = plot.suffix.lower().lstrip(".")
            write_bytes_atomic(plot, rate_sweep_figure(run.report["rate_sweep"], fmt=fmt))  # type: ignore[arg-type]
            err.print(Text(f"wrote {plot}"), soft_wrap=True, highlight=False)

        def render(report: dict[str, Any], console: Any) -> None:
            render_check(report, console, verbose=verbose, quiet=quiet)

        emit(run.report, as_json=as_json, output=output, render=render)
        if held is not None:
            code, lines = baseline_outcome(held, run.report)
            print_comparison(lines)
            return code
        return exit_code(run.result.verdict)

    run_command(body)


def _read_sha(loaded: Prepared) -> str:
    """The spec's sha256 as the loader hashed its bytes (the report names it the same)."""
    assert loaded.spec.sha256 is not None  # load_spec hashes every file it reads
    return loaded.spec.sha256


def _check_plot(plot: Path | None, scalings: tuple[float, ...] | None) -> None:
    """``--plot`` draws the rate sweep: it needs ``--rates`` and a .png or .svg name."""
    from lpvtool.errors import UsageError

    if plot is None:
        return
    if not scalings:
        raise UsageError("--plot draws the rate sweep: give --rates too (e.g. --rates 0,0.5,1,2)")
    if plot.suffix.lower() not in (".png", ".svg"):
        raise UsageError(
            f"--plot {plot}: expected a .png or .svg file name, found {plot.suffix or 'none'}"
        )


def cover_command(
    spec: SpecArg = None,
    as_json: JsonOpt = False,
    output: OutOpt = None,
    max_lmis: MaxLmisOpt = None,
) -> None:
    """Find the non-multi-affine terms and cover them with fictitious parameters."""

    def body() -> int:
        from lpvtool.errors import UsageError
        from lpvtool.render.tables import render_cover
        from lpvtool.report.build import cover_report

        loaded = _load(spec, cover=not _declares_scheduling(spec), output=output, max_lmis=max_lmis)
        if loaded.truth is None:
            raise UsageError("nothing to cover")
        report = cover_report(loaded.truth.model, loaded.model, loaded.truth.covering, loaded.path)
        emit(report, as_json=as_json, output=output, render=render_cover)
        return 0

    run_command(body)


def _declares_scheduling(spec: Path | None) -> bool:
    from lpvtool.spec import load_spec

    return bool(load_spec(find_spec(spec)).scheduling)


def schema() -> None:
    """Print the JSON Schema of the spec format."""
    from lpvtool.spec import SPEC_SCHEMA

    sys.stdout.write(json.dumps(SPEC_SCHEMA, indent=2) + "\n")


def register(app: typer.Typer) -> None:
    """Add the spec commands to ``app``, in the order ``--help`` lists them.

    Parameters
    ----------
    app
        The typer application (``lpvtool.cli.app``).
    """
    for name, fn, example in (
        ("vertices", vertices, "lpvtool vertices specs/buck.yaml"),
        ("design", design, "lpvtool design specs/buck.yaml --json -o design.json"),
        ("check", check, "lpvtool check specs/buck.yaml --gamma 500 -v"),
        ("cover", cover_command, "lpvtool cover specs/buck.yaml"),
        ("schema", schema, "lpvtool schema > spec.schema.json"),
    ):
        app.command(name, cls=LpvCommand, epilog=epilog(example, codes=_CODES[name]))(fn)


#: Each command's own exit codes, as its help lists them.
_CODES = {
    "vertices": "Exit codes: 0 vertices listed · 2 bad input or usage · 3 internal error.",
    "design": "Exit codes: 0 gains designed · 1 a synthesis proved that no gain exists · "
    "2 bad input or usage · 3 the synthesis LMIs found no gains (which disproves "
    "nothing), solver failure or internal error.",
    "check": EXIT_CODES_HELP,
    "cover": "Exit codes: 0 covering built · 2 bad input or usage · 3 solver failure or "
    "internal error.",
    "schema": "Exit codes: 0 schema printed · 2 bad input or usage.",
}
