"""``lpvtool batch``: design and check folders of specs, for CI.

The command parses options, calls :func:`lpvtool.batch.run_batch`, shows a
progress bar on stderr and a summary table on stdout, writes the JUnit XML and
JSON files atomically, and maps the results to one exit code. SIGTERM and SIGHUP
(what ``timeout`` or a cancelled CI job sends) stop every worker, as Ctrl-C does.

Exit code: the worst over all specs, with the precedence 2 > 3 > 1 > 0.
Per spec: 0 certified, 1 refuted, 3 inconclusive, conditions infeasible, solver failure,
internal error, timeout or dead worker, 2 bad input (a malformed spec, an
impossible design). Bad input ranks first because it is a mistake in the
repository that no rerun fixes; 3 ranks above 1 because an unproven or
unfinished check may hide a broken certificate.
"""

from __future__ import annotations

import json
import os
import signal
import sys
from collections.abc import Iterable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

if TYPE_CHECKING:  # the engine is imported when a batch runs, not for --help
    from lpvtool.batch import BatchOptions, BatchResult, SpecResult
from lpvtool.cli.base import (
    LpvCommand,
    check_write_targets,
    epilog,
    err,
    exit_code,
    out,
    refuse_overwriting,
    run_command,
)
from lpvtool.cli.baseline import (
    AllowStaleOpt,
    BaselineOpt,
    BaselineRun,
    ToleranceOpt,
    UpdateBaselineOpt,
    baseline_file,
    baseline_outcome,
    prepare_baseline,
    print_comparison,
)
from lpvtool.cli.options import (
    CoverOpt,
    GammaOpt,
    GridOpt,
    NoScaleOpt,
    SolverOpt,
    resolve_run_options,
    validate_run_options,
)

__all__ = [
    "EXIT_PRECEDENCE",
    "batch",
    "register",
    "spec_exit_code",
    "stop_workers_on_signals",
    "worst_exit_code",
]

#: Worst first: the batch exits with the first of these that any spec has.
EXIT_PRECEDENCE = (2, 3, 1, 0)

#: The signals that stop a batch and its workers (SIGINT already does, as Ctrl-C).
STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


def spec_exit_code(result: SpecResult) -> int:
    """The exit code ``lpvtool check`` would give for this spec (3 for timeouts and crashes).

    Parameters
    ----------
    result
        One spec's result.

    Returns
    -------
    int
        0 certified, 1 refuted, 2 bad input, 3 anything else that is not proven either way.
    """
    return exit_code(result.outcome, result.error.kind if result.error is not None else None)


def worst_exit_code(codes: Iterable[int]) -> int:
    """The worst code under :data:`EXIT_PRECEDENCE`; 0 for none.

    Parameters
    ----------
    codes
        Per-spec exit codes.

    Returns
    -------
    int
        The batch's exit code.
    """
    return min(codes, key=EXIT_PRECEDENCE.index, default=0)


class _Stopped(BaseException):
    """Raised in the main thread by SIGTERM or SIGHUP, so that every ``finally`` runs."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


@contextmanager
def stop_workers_on_signals() -> Iterator[None]:
    """Within the block, SIGTERM and SIGHUP stop the batch's workers, then this process.

    The signal raises an exception in the main thread; :func:`lpvtool.batch.run_batch`
    stops every worker on its way out (as it does for Ctrl-C), and then the process
    ends by the same signal, with the default action, so that its parent sees why.
    Outside the main thread (where handlers cannot be set) the block runs unchanged.
    """

    def handler(signum: int, _frame: object) -> None:
        for s in STOP_SIGNALS:
            signal.signal(s, signal.SIG_IGN)  # a second signal must not cut the cleanup short
        raise _Stopped(signum)

    try:
        previous = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    except _Stopped as stopped:
        for s in STOP_SIGNALS:
            signal.signal(s, signal.SIG_DFL)
        os.kill(os.getpid(), stopped.signum)
        raise  # only if the default action did not end the process
    finally:
        for s, old in previous.items():
            signal.signal(s, old)


PathsArg = Annotated[
    list[Path],
    typer.Argument(
        metavar="PATH",
        help="Spec files, or folders searched recursively for *.yaml and *.yml.",
        show_default=False,
    ),
]


def batch(
    paths: PathsArg,
    jobs: Annotated[
        int | None,
        typer.Option(
            "-j",
            "--jobs",
            min=1,
            metavar="N",
            help="Worker processes (default: the cores); with --dask, tasks in flight.",
        ),
    ] = None,
    junit: Annotated[
        Path | None, typer.Option("--junit", help="Write JUnit XML to FILE, atomically.")
    ] = None,
    as_json: Annotated[
        bool,
        typer.Option(
            "--json", help="Print the JSON summary (every report) on stdout, and nothing else."
        ),
    ] = False,
    output: Annotated[
        Path | None,
        typer.Option("--output", "-o", help="Write the JSON summary with every report to FILE."),
    ] = None,
    json_file: Annotated[
        Path | None,
        typer.Option("--json-file", hidden=True, help="Deprecated name of --output."),
    ] = None,
    simulate: Annotated[
        bool, typer.Option("--simulate", help="Also run each spec's simulation scenarios.")
    ] = False,
    dask: Annotated[
        str | None,
        typer.Option(
            "--dask",
            metavar="ADDRESS",
            help="Run on a Dask cluster: the scheduler address, "
            "e.g. tcp://HOST:8786 (needs the optional dask extra).",
        ),
    ] = None,
    timeout: Annotated[
        float | None,
        typer.Option(
            "--timeout", metavar="S", help="Stop a spec that runs longer than S seconds (exit 3)."
        ),
    ] = None,
    exclude: Annotated[
        list[str] | None,
        typer.Option(
            "--exclude",
            metavar="GLOB",
            help="Skip specs matching GLOB (relative path, file name or "
            "folder), e.g. 'drafts/*' or '*_wip.yaml'. Repeatable.",
        ),
    ] = None,
    cache: Annotated[
        Path | None,
        typer.Option(
            "--cache", metavar="DIR", help="Reuse reports of unchanged specs kept in DIR."
        ),
    ] = None,
    gamma: GammaOpt = None,
    solver: SolverOpt = None,
    grid: GridOpt = None,
    cover: CoverOpt = False,
    no_scale: NoScaleOpt = False,
    baseline: BaselineOpt = None,
    update_baseline: UpdateBaselineOpt = False,
    tolerance: ToleranceOpt = None,
    allow_stale_baseline: AllowStaleOpt = False,
) -> None:
    """Design and check every spec under PATH...; exit with the worst result (2 > 3 > 1 > 0)."""

    def body() -> int:
        from lpvtool.cli.config import load_config

        summary_file = _summary_file(output, json_file)
        if json_file is not None:
            check_write_targets(junit=junit, json_file=json_file)
            _deprecated("--json-file is deprecated; use --output/-o")
        else:
            check_write_targets(junit=junit, output=output)
        base = BaselineRun.of(
            baseline,
            update=update_baseline,
            tolerance=tolerance,
            allow_stale=allow_stale_baseline,
            folder=True,
        )
        solver_, grid_ = resolve_run_options(solver=solver, grid=grid)
        validate_run_options(gamma=gamma, solver=solver_)  # before any work
        from lpvtool.batch import BatchOptions

        options = BatchOptions(
            gamma=gamma,
            solver=solver_,
            grid=grid_,
            scale=not no_scale,
            cover=cover,
            simulate=simulate,
            timeout=timeout,
        )
        result = _run_with_progress(
            paths,
            options,
            exclude=(*load_config().exclude, *(exclude or ())),
            workers=jobs,
            dask=dask,
            cache=cache,
            outputs=(junit, summary_file),
        )
        return _report(
            result, options, junit=junit, json_file=summary_file, as_json=as_json, baseline=base
        )

    run_command(body)


def _run_with_progress(
    paths: list[Path],
    options: BatchOptions,
    *,
    exclude: Sequence[str],
    workers: int | None,
    dask: str | None,
    cache: Path | None,
    outputs: tuple[Path | None, ...],
) -> BatchResult:
    """Find the specs, then run them with a progress bar (and each error) on stderr."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.text import Text

    from lpvtool.batch.cache import SpecCache
    from lpvtool.batch.discover import find_specs, read_jobs
    from lpvtool.batch.pool import run_batch
    from lpvtool.batch.types import count_outcomes
    from lpvtool.cli.cache_key import cache_secret
    from lpvtool.errors import UsageError
    from lpvtool.render.batch import batch_counts_markup

    specs = find_specs(paths, exclude=exclude)
    if not specs:
        where = ", ".join(str(p) for p in paths)
        raise UsageError(f"no *.yaml or *.yml specs found in {where} (after --exclude)")
    for found in specs:
        refuse_overwriting(Path(found), *outputs)
    spec_jobs = read_jobs(specs)
    seen: list[SpecResult] = []
    progress = Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[counts]}"),
        TimeElapsedColumn(),
        console=err,
        disable=not err.is_terminal,  # piped: no bar (rich would print it, cut, once)
    )
    with stop_workers_on_signals(), progress:
        task = progress.add_task(
            "batch", total=len(spec_jobs), counts=batch_counts_markup(count_outcomes(()))
        )

        def on_result(r: SpecResult) -> None:
            seen.append(r)
            if r.error is not None:
                prefix = "" if r.error.message.startswith(r.spec) else f"{r.spec}: "
                line = Text(prefix, style="bold")
                line.append(r.error.message)
                progress.console.print(line, soft_wrap=True, highlight=False)
            progress.update(task, advance=1, counts=batch_counts_markup(count_outcomes(seen)))

        return run_batch(
            spec_jobs,
            options,
            workers=workers,
            dask=dask,
            cache=SpecCache(cache, secret=cache_secret()) if cache is not None else None,
            on_result=on_result,
        )


def _summary_file(output: Path | None, json_file: Path | None) -> Path | None:
    """``--output/-o``, or its deprecated name ``--json-file``."""
    from lpvtool.errors import UsageError

    if json_file is None:
        return output
    if output is not None:
        raise UsageError("--json-file is the old name of --output/-o: give one of them")
    return json_file


def _deprecated(text: str) -> None:
    from rich.text import Text

    line = Text("warning: ", style="bold yellow")
    line.append(text)
    err.print(line, soft_wrap=True, highlight=False)


def _report(
    result: BatchResult,
    options: BatchOptions,
    *,
    junit: Path | None,
    json_file: Path | None,
    as_json: bool,
    baseline: BaselineRun | None = None,
) -> int:
    """Write the JSON summary and JUnit files, print the table and the totals; the exit code.

    With ``--baseline`` a spec's code is its comparison's (0, or 1 on a regression), or
    2 when its baseline is missing or stale; a spec without a report keeps its own.
    """
    from rich.text import Text

    from lpvtool.batch.junit import batch_summary, junit_xml
    from lpvtool.render.batch import batch_table
    from lpvtool.report.files import write_atomic, write_json_atomic

    codes = [spec_exit_code(r) for r in result.results]
    compared: dict[str, tuple[bool, str]] = {}
    if baseline is not None:
        codes, compared = _compare_baselines(result.results, codes, baseline)
    code = worst_exit_code(codes)
    summary = batch_summary(result, options)
    summary["exit_code"] = code
    for entry, spec_code in zip(summary["specs"], codes, strict=True):
        entry["exit_code"] = spec_code
    if json_file is not None:
        write_json_atomic(json_file, summary)
        err.print(Text(f"wrote {json_file}"), soft_wrap=True, highlight=False)
    if junit is not None:
        write_atomic(junit, junit_xml(result.results, seconds=result.seconds, baselines=compared))
        err.print(Text(f"wrote {junit}"), soft_wrap=True, highlight=False)
    if as_json:
        sys.stdout.write(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    else:
        out.print(batch_table(result, codes))
    c = result.counts
    err.print(
        Text(
            f"{c['total']} specs: {c['certified']} certified, {c['refuted']} refuted, "
            f"{c['conditions_infeasible']} conditions infeasible, "
            f"{c['inconclusive']} inconclusive, {c['error']} error"
            f" ({c['cached']} cached) in {result.seconds:.1f} s; exit {code}"
        ),
        soft_wrap=True,
        highlight=False,
    )
    return code


def _compare_baselines(
    results: Sequence[SpecResult], codes: list[int], options: BaselineRun
) -> tuple[list[int], dict[str, tuple[bool, str]]]:
    """Each spec's code against its baseline, and (passed, message) for the JUnit file."""
    from lpvtool.errors import UsageError

    new_codes = list(codes)
    compared: dict[str, tuple[bool, str]] = {}
    for i, r in enumerate(results):
        if r.report is None or r.sha256 is None:
            continue
        file = baseline_file(options.path, r.spec)
        try:
            held = prepare_baseline(options, file, r.sha256)
            new_codes[i], lines = baseline_outcome(held, r.report)
        except UsageError as exc:
            new_codes[i], lines = 2, [f"error: {exc}"]
        print_comparison([f"{r.spec}: {lines[0]}", *lines[1:]])
        compared[r.spec] = (new_codes[i] == 0, "\n".join(lines))
    return new_codes, compared


def register(app: typer.Typer) -> None:
    """Add the ``batch`` command to a typer app (``lpvtool.cli.app``).

    Parameters
    ----------
    app
        The app to extend.
    """
    app.command(
        "batch",
        cls=LpvCommand,
        epilog=epilog(
            "lpvtool batch specs/ -j 2 --junit junit.xml -o summary.json",
            codes="Exit codes, the worst over all specs (2 > 3 > 1 > 0): 0 certified · "
            "1 not certified (refuted) · 2 bad input or usage · 3 inconclusive, conditions "
            "infeasible, solver failure, timeout or dead worker.",
        ),
    )(batch)
