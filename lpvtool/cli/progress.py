"""Progress and cost on stderr for ``check`` and ``design``; the core only calls back.

The core never prints: :func:`lpvtool.pipeline.run.check_spec` accepts a ``progress``
hook and calls it with a :class:`lpvtool.progress.ProgressEvent` as each stage, and
each solve, verification and grid check of the analysis, starts. Here that hook
drives a rich status line on stderr (shown only in a terminal), and
:func:`announce_work` says what a large run will cost before it starts.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING

from rich.text import Text

from lpvtool.cli.base import err
from lpvtool.progress import ProgressEvent, ProgressHook

if TYPE_CHECKING:
    from rich.console import Console

    from lpvtool.analysis import CheckOptions
    from lpvtool.pipeline.run import Prepared

__all__ = ["LARGE_GRID", "LARGE_LMIS", "announce_work", "stage_progress", "work_line"]

#: Above these an estimate is shown before the run (always with -v).
LARGE_LMIS = 100
LARGE_GRID = 2_000


def work_line(prepared: Prepared, options: CheckOptions | None = None) -> tuple[str, bool]:
    """What ``check`` will do, in one line, and whether that is large.

    Parameters
    ----------
    prepared
        The prepared spec.
    options
        The options ``check`` will run with (:func:`lpvtool.pipeline.run.check_options`;
        default: the spec's), so that the line counts the LMIs of the conditions the run
        will use (:func:`lpvtool.pipeline.run.work_estimate`).

    Returns
    -------
    tuple
        The line, and True when it exceeds :data:`LARGE_LMIS` or :data:`LARGE_GRID`.
    """
    from lpvtool.pipeline.run import work_estimate

    model = prepared.model
    est = work_estimate(prepared, options)
    n = len(model.states)
    size = n + len(model.disturbances) + len(model.outputs)
    grid_part = (
        f"grid {est.grid_per_axis}^{est.grid_parameters} = {est.grid_points:,} points"
        if est.grid_points
        else "no grid"
    )
    line = (
        f"cost: {est.n_vertices:,} vertices (q = {est.n_coordinates}); up to "
        f"{est.n_lmis:,} LMIs per test ({est.conditions}), each {n}×{n} "
        f"(L2: {size}×{size}); {grid_part}"
    )
    companion = est.companion
    if companion is not None:  # discretize: the zoh cells, and the continuous check too
        line += (
            f"; zoh on {est.zoh_cells} cell{'s' if est.zoh_cells != 1 else ''}, then the "
            f"continuous check beside it (up to {companion.n_lmis:,} LMIs per test, "
            f"{companion.grid_points:,} grid points)"
        )
        large = companion.n_lmis > LARGE_LMIS or companion.grid_points > LARGE_GRID
        return line, large or est.n_lmis > LARGE_LMIS or est.grid_points > LARGE_GRID
    return line, est.n_lmis > LARGE_LMIS or est.grid_points > LARGE_GRID


def announce_work(
    prepared: Prepared,
    options: CheckOptions,
    *,
    verbose: bool,
    quiet: bool,
) -> None:
    """Say on stderr what a large ``check`` will cost (every one with ``-v``), before it runs."""
    if quiet:
        return
    line, large = work_line(prepared, options)
    if large or verbose:
        err.print(Text(line, style="dim" if not large else "yellow"))


@contextmanager
def stage_progress(
    *, quiet: bool = False, console: Console | None = None
) -> Iterator[ProgressHook | None]:
    """A progress hook (:mod:`lpvtool.progress`) that shows the work under way on stderr.

    In a terminal it is a transient status line with a spinner: the current stage,
    and under it what the analysis is doing (``solving l2_gain (3/5)``, ``grid check
    of lq_cost (1/3)``); it disappears when the run ends, so a short run leaves no
    trace. Piped or quiet, the hook is None and nothing is shown (logs and ``--json``
    output stay clean: it only ever writes to stderr).

    ``console`` is where the status line goes: stderr's console
    (:data:`lpvtool.cli.base.err`) unless another is given, a test's say.
    """
    out = err if console is None else console
    if quiet or not out.is_terminal:
        yield None
        return
    with out.status("starting", spinner="dots") as status:
        stage = ["starting"]

        def progress(event: ProgressEvent) -> None:
            if event.kind == "stage":
                stage[0] = event.message
                status.update(Text(event.message))
            else:
                line = Text(stage[0])
                line.append("\n  " + event.text(), style="dim")
                status.update(line)

        yield progress
