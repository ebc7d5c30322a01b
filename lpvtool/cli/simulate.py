"""``lpvtool simulate``: run a spec's scenarios, then plot, write CSV and report JSON.

:func:`register` adds the command to the typer app of :mod:`lpvtool.cli`. Errors go
through the one error-to-exit-code mapping of :mod:`lpvtool.cli.base`: 0 ok (also
when θ(t) leaves the box or a run stops early; both are warned about), 2 bad input
or usage, 3 when ``--timeout`` stopped a run.

File naming: with one scenario, ``--plot FILE`` and ``--csv FILE`` are used as given.
With several, each scenario gets ``STEM_NAME.ext`` beside FILE. A scenario that
compares several scheduling modes writes one CSV per mode, ``STEM[_NAME]_MODE.csv``;
its plot overlays the modes. Scenarios that share x0, θ(t), the reference and t_final
(LPV controls 1 and 2 of Figs. 9–11) also get one overlaid plot, ``STEM_overlay_A_B.ext``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from lpvtool.cli.base import (
    EXIT_INCONCLUSIVE,
    LpvCommand,
    check_write_targets,
    emit,
    epilog,
    err,
    find_spec,
    refuse_overwriting,
    run_command,
)
from lpvtool.cli.options import JsonOpt, OutOpt, SpecArg
from lpvtool.report.files import write_bytes_atomic

if TYPE_CHECKING:
    from lpvtool.simulate import SimulationResult

__all__ = ["csv_paths", "parse_zoom", "plot_path", "register"]


def parse_zoom(text: str) -> str | float:
    """``--zoom``: ``auto``, ``off`` or a window end in the scenario's time unit (> 0)."""
    from lpvtool.errors import UsageError

    if text in ("auto", "off"):
        return text
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise UsageError(f"--zoom {text}: expected auto, off or a positive time such as 0.002")
    return value


def plot_path(path: Path, name: str, *, several: bool) -> Path:
    """Where the plot of scenario ``name`` goes: FILE, or STEM_NAME.ext with several."""
    return path.with_name(f"{path.stem}_{name}{path.suffix}") if several else path


def csv_paths(path: Path, result: SimulationResult, *, several: bool) -> list[Path]:
    """Where the CSV of each run goes (one per scheduling mode), in run order."""
    base = plot_path(path, result.scenario.name, several=several)
    if len(result.runs) == 1:
        return [base]
    return [base.with_name(f"{base.stem}_{run.scheduling}{base.suffix}") for run in result.runs]


_CODES = (
    "Exit codes: 0 simulated (also when θ(t) leaves the box or a run stops early; both are "
    "warned about) · 2 bad input or usage · 3 --timeout stopped a run, a measured ‖z‖₂/‖w‖₂ "
    "exceeds the --against report's certified γ (a bug), or an internal error."
)
_SampleTimeOpt = Annotated[
    float | None,
    typer.Option(
        "--sample-time",
        metavar="TS",
        help="Sampled data: run the controller every TS seconds on the sampled "
        "state, u held by a zero-order hold, the continuous plant integrated "
        "between samples (what runs on a processor).",
    ),
]
_AgainstOpt = Annotated[
    Path | None,
    typer.Option(
        "--against",
        metavar="REPORT",
        help="Compare each run's measured ‖z‖₂/‖w‖₂ (scenarios with a disturbance w) with "
        "the certified γ of this spec's check report (-o REPORT.json): below it is "
        "consistent; above it, on the certified loop, is a bug (exit 3).",
    ),
]


def register(app: typer.Typer) -> None:
    """Add the ``simulate`` command to ``app``.

    Parameters
    ----------
    app
        The typer application (``lpvtool.cli.app``).
    """

    @app.command(
        "simulate",
        cls=LpvCommand,
        epilog=epilog(
            "lpvtool simulate specs/buck.yaml -s regulation --plot run.png",
            codes=_CODES,
        ),
    )
    def simulate_command(
        spec: SpecArg = None,
        scenario: Annotated[
            list[str] | None,
            typer.Option(
                "--scenario",
                "-s",
                metavar="NAME",
                help="Run only this scenario (repeatable). Default: all.",
            ),
        ] = None,
        plot: Annotated[
            Path | None,
            typer.Option(
                "--plot",
                help="Write the plot to FILE.png or FILE.svg (several scenarios: "
                "FILE-stem_NAME.ext each).",
            ),
        ] = None,
        csv: Annotated[
            Path | None,
            typer.Option(
                "--csv",
                help="Write t, states, inputs, θ, α, x_d, u_d and the controller states, "
                "with units, to FILE (several scenarios: FILE-stem_NAME.csv; several modes: "
                "_MODE appended).",
            ),
        ] = None,
        zoom: Annotated[
            str,
            typer.Option(
                "--zoom",
                metavar="auto|off|T",
                help="Plots: auto (a second column over the transient when it is short), "
                "off, or the window end in seconds.",
            ),
        ] = "auto",
        time_axis: Annotated[
            str,
            typer.Option(
                "--time",
                metavar="linear|log",
                help="Plots: linear or log time axis (log: no zoom column).",
            ),
        ] = "linear",
        overlay: Annotated[
            bool,
            typer.Option(
                "--overlay/--no-overlay",
                help="With --plot, also draw one figure per set of scenarios that share x0, "
                "θ(t), reference and t_final (STEM_overlay_A_B.ext), as Figs. 9–11.",
            ),
        ] = True,
        max_evaluations: Annotated[
            int | None,
            typer.Option(
                "--max-evaluations",
                metavar="N",
                help="Stop a run after N right-hand-side evaluations of the integrator "
                "(a partial trajectory, with a warning). Default: 2,000,000.",
            ),
        ] = None,
        timeout: Annotated[
            float | None,
            typer.Option(
                "--timeout",
                metavar="S",
                help="Stop the runs still integrating after S seconds (partial "
                "trajectories, exit 3).",
            ),
        ] = None,
        witness: Annotated[
            Path | None,
            typer.Option(
                "--witness",
                metavar="REPORT",
                help="Replay the witnesses of a check report (-o REPORT.json) of this spec "
                "instead of the scenarios: the θ(t) of each refutation, its measured growth "
                "or amplification against the report's claim; -s names tests. Exit 0 "
                "confirmed, 2 another spec's report, 3 not confirmed.",
            ),
        ] = None,
        sample_time: _SampleTimeOpt = None,
        against: _AgainstOpt = None,
        as_json: JsonOpt = False,
        output: OutOpt = None,
    ) -> None:
        """Simulate the closed loop of each scenario (Section 4): metrics, plots, CSV."""
        if witness is not None:
            from lpvtool.cli.witness import replay_witness

            run_command(lambda: replay_witness(spec, witness, scenario, plot, as_json, output))
            return
        look = _Look(zoom=zoom, time=time_axis, overlay=overlay)
        limits = _Limits(max_evaluations, timeout, sample_time, against)
        run_command(lambda: _simulate(spec, scenario, plot, csv, as_json, output, look, limits))


@dataclass(frozen=True)
class _Look:
    """How the plots are drawn (``--zoom``, ``--time``, ``--overlay``)."""

    zoom: str
    time: str
    overlay: bool


@dataclass(frozen=True)
class _Limits:
    """What the runs may spend (``--max-evaluations``, ``--timeout``)."""

    max_evaluations: int | None
    timeout: float | None
    sample_time: float | None = None
    against: Path | None = None


class _Deadline:
    """``--timeout``: a clock read at the CLI edge, asked by the runs every so often."""

    def __init__(self, seconds: float | None) -> None:
        import time

        self._clock = time.monotonic
        self._end = None if seconds is None else self._clock() + seconds
        self.fired = False

    def __call__(self) -> bool:
        if self._end is not None and self._clock() > self._end:
            self.fired = True
        return self.fired


def _write_overlays(
    results: Sequence[SimulationResult], plot: Path, fmt: str, look: _Look, zoom: str | float
) -> list[Path]:
    """One overlaid figure per set of comparable scenarios; the paths written."""
    from lpvtool.render.plots import render_overlay
    from lpvtool.simulate.compare import overlays

    written = []
    for group in overlays(results) if look.overlay else ():
        target = plot_path(plot, group.name, several=True)
        data = render_overlay(results, group, fmt, zoom=zoom, time=look.time)  # type: ignore[arg-type]
        write_bytes_atomic(target, data)
        written.append(target)
    return written


def _against(
    prepared: Any, results: tuple[SimulationResult, ...], against: Path | None
) -> tuple[tuple[SimulationResult, ...], bool]:
    """``--against``: each run's ‖z‖₂/‖w‖₂ against the report's certified γ; any bug."""
    if against is None:
        return results, False
    import hashlib

    from lpvtool.cli.witness import read_report
    from lpvtool.pipeline.gain_check import compare_with_report

    report = read_report(against, option="--against")
    own = hashlib.sha256(Path(prepared.path).read_bytes()).hexdigest()  # as load_spec hashes
    return compare_with_report(prepared, results, report, where=f"--against {against}", sha256=own)


def _simulate(
    spec: Path | None,
    scenario: list[str] | None,
    plot: Path | None,
    csv: Path | None,
    as_json: bool,
    output: Path | None,
    look: _Look,
    limits: _Limits,
) -> int:
    from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn
    from rich.text import Text

    from lpvtool.errors import UsageError, require_positive
    from lpvtool.pipeline.run import prepare
    from lpvtool.pipeline.simulate import simulate_spec
    from lpvtool.render.simulation import render_simulations
    from lpvtool.report.build import simulation_report, trajectory_csv
    from lpvtool.report.files import write_atomic
    from lpvtool.simulate import MAX_EVALUATIONS, RunBudget
    from lpvtool.spec import decode_spec, parse_spec, read_spec_bytes

    fmt = None
    if plot is not None:  # matplotlib is imported only for a plot (it costs ~0.5 s)
        from lpvtool.render.plots import PLOT_FORMATS

        fmt = plot.suffix.lower().lstrip(".")
        if fmt not in PLOT_FORMATS:
            raise UsageError(
                f"--plot {plot}: expected a .png or .svg file name, found {plot.suffix or 'none'}"
            )
    check_write_targets(output=output, plot=plot, csv=csv)
    require_positive(limits.timeout, what="the time limit", option="timeout")
    require_positive(limits.sample_time, what="the sample time", option="sample_time")
    zoom = parse_zoom(look.zoom)
    if look.time not in ("linear", "log"):
        raise UsageError(f"--time {look.time}: expected linear or log")
    path = find_spec(spec)
    refuse_overwriting(path, output, plot, csv)
    text = decode_spec(read_spec_bytes(path), file=str(path))  # read once, parsed once
    prepared = prepare(parse_spec(text, file=str(path)), str(path))

    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TaskProgressColumn(),
        TimeElapsedColumn(),
        console=err,
        transient=True,
        disable=not err.is_terminal,
    ) as bar:
        tasks: dict[str, Any] = {}

        def progress(name: str, fraction: float) -> None:
            if name not in tasks:
                tasks[name] = bar.add_task(f"simulate {name}", total=1.0)
            bar.update(tasks[name], completed=fraction)

        callback: Callable[[str, float], None] = progress
        deadline = _Deadline(limits.timeout)
        budget = RunBudget(
            max_evaluations=MAX_EVALUATIONS
            if limits.max_evaluations is None
            else limits.max_evaluations,
            should_stop=deadline if limits.timeout is not None else None,
        )
        results = simulate_spec(
            prepared,
            names=scenario or None,
            progress=callback,
            budget=budget,
            sample_time=limits.sample_time,
        )

    results, bug = _against(prepared, results, limits.against)

    def say(line: str, style: str = "") -> None:
        err.print(Text(line, style=style), soft_wrap=True, highlight=False)

    several = len(results) > 1
    if several and (plot is not None or csv is not None):
        say(f"{len(results)} scenarios: writing one file per scenario (FILE-stem_NAME.ext)")
    for result in results:
        if plot is not None:
            from lpvtool.render.plots import render_plot

            target = plot_path(plot, result.scenario.name, several=several)
            data = render_plot(result, fmt, zoom=zoom, time=look.time)  # type: ignore[arg-type]
            write_bytes_atomic(target, data)
            say(f"wrote {target}")
        if csv is not None:
            for target, run in zip(
                csv_paths(csv, result, several=several), result.runs, strict=True
            ):
                write_atomic(target, trajectory_csv(result, run))
                say(f"wrote {target}")
        prefix = f"{result.scenario.name}: " if several else ""
        for warning in result.all_warnings:
            line = Text("warning: ", style="bold yellow")
            line.append(prefix + warning)
            err.print(line, soft_wrap=True, highlight=False)

    if plot is not None and fmt is not None:
        for target in _write_overlays(results, plot, fmt, look, zoom):
            say(f"wrote {target} (overlay)")
    report = simulation_report(results, str(path))
    emit(
        report,
        as_json=as_json,
        output=output,
        render=lambda _report, console: render_simulations(results, console),
    )
    if bug:
        say("BUG: a measured ‖z‖₂/‖w‖₂ exceeds the certified γ (see the warnings)", "bold red")
    return EXIT_INCONCLUSIVE if deadline.fired or bug else 0
