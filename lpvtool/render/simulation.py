"""Rich tables of simulation results: one row per run, then the notes."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from rich.console import Console
from rich.table import Table
from rich.text import Text

from lpvtool.render.style import number_text
from lpvtool.render.tables import borderless_table

if TYPE_CHECKING:
    from lpvtool.simulate import SimulationResult

__all__ = ["FLAGS", "render_simulations"]

#: What each tag of the ``flags`` column means (each is explained in a warning).
FLAGS: dict[str, str] = {
    "goal": "x does not reach its target",
    "u-range": "u leaves input_bounds",
    "box": "θ leaves the box",
    "u_d": "x_d is not a steady state",
    "stopped": "the run ended early",
}


def _runs_table(result: SimulationResult) -> Table:
    """Metrics down, runs across: one row per metric and state, so the table stays narrow."""
    sc = result.scenario
    table = borderless_table()
    table.add_column("")
    for run in result.runs:
        label = run.scheduling + (f"\n({run.alpha_variant})" if run.alpha_variant else "")
        table.add_column(Text(label), justify="right", overflow="fold")
    runs = result.runs

    def row(name: str, cells: Sequence[str | Text]) -> None:
        table.add_row(Text(name), *cells)

    row(
        "t_end [s]",
        [
            Text(
                number_text(r.t_end) + ("" if r.stopped is None else " stopped"),
                style="bold yellow" if r.stopped else "",
            )
            for r in runs
        ],
    )
    for k, u in enumerate(result.inputs):
        row(f"peak |{u}|", [number_text(r.metrics.peak_abs_u[k]) for r in runs])
    for k, x in enumerate(result.states):
        row(f"settling {x} [s]", [number_text(r.metrics.settling_time[k], ".3g") for r in runs])
    target = "" if sc.controller == "regulation" else " − x_d"
    for k, x in enumerate(result.states):
        row(
            f"{x}(t_end){target}",
            [number_text(r.metrics.steady_state_error[k], ".3g") for r in runs],
        )
    row(
        "outside box [s]",
        [
            Text(
                number_text(r.metrics.time_outside_box),
                style="yellow" if r.metrics.time_outside_box else "",
            )
            for r in runs
        ],
    )
    if any(r.gain is not None for r in runs):  # a scenario with a disturbance w(t)
        row(
            "‖z‖₂/‖w‖₂",
            [
                "–" if r.gain is None or r.gain.ratio is None else number_text(r.gain.ratio, ".4g")
                for r in runs
            ],
        )
    row("steps / nfev", [f"{r.stats.steps} / {r.stats.nfev}" for r in runs])
    row(
        "flags",
        [Text(", ".join(r.flags) or "–", style="bold yellow" if r.flags else "") for r in runs],
    )
    return table


def render_simulations(results: Sequence[SimulationResult], console: Console) -> None:
    """Print one table per scenario (metrics down, runs across), then its notes.

    Parameters
    ----------
    results
        The simulated scenarios.
    console
        Where to print.
    """
    for result in results:
        sc = result.scenario
        console.print(
            Text(
                f"{result.model_name} · {sc.name} · {sc.controller} · plant {sc.plant}",
                style="bold",
            )
        )
        console.print(_runs_table(result))
        shown = [f for f in FLAGS if any(f in run.flags for run in result.runs)]
        if shown:
            legend = "; ".join(f"{f}: {FLAGS[f]}" for f in shown)
            console.print(Text(f"flags: {legend} (see the warnings)", style="yellow"))
        notes = [*result.notes]
        for run in result.runs:
            notes.extend(
                f"[{run.scheduling}] {n}" if len(result.runs) > 1 else n for n in run.notes
            )
        for note in notes:
            console.print(Text(f"note: {note}", style="dim"))
