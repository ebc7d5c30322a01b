"""Rich output of ``lpvtool batch``: the summary table and the progress counts."""

from __future__ import annotations

from collections.abc import Sequence

from rich.console import Group, RenderableType
from rich.padding import Padding
from rich.text import Text

from lpvtool.batch.types import BatchResult, SpecResult
from lpvtool.render.tables import VERDICT_STYLE

__all__ = ["batch_counts_markup", "batch_table"]

#: A batch outcome is a verdict of ``check``, styled as ``check`` styles it, or ``error``.
_OUTCOME_STYLE = {**VERDICT_STYLE, "error": "bold magenta"}


def batch_counts_markup(counts: dict[str, int]) -> str:
    """The running counts, as rich markup (for a progress bar's field)."""
    return (
        f"[green]{counts['certified']} certified[/] · "
        f"[red]{counts['refuted']} refuted[/] · "
        f"[yellow]{counts['conditions_infeasible']} conditions infeasible[/] · "
        + f"[yellow]{counts['inconclusive']} inconclusive[/] · "
        f"[magenta]{counts['error']} error[/]"
        + (f" · {counts['cached']} cached" if counts["cached"] else "")
    )


def _details(r: SpecResult) -> list[str]:
    """The error (``file:line:col: key: message``), or the report's summary, and the notes."""
    parts = []
    if r.error is not None:
        parts.append(r.error.message)
    elif r.report is not None:
        parts.append(str(r.report.get("summary", "")))
    parts.extend(r.notes)
    return [p for p in parts if p]


def batch_table(batch: BatchResult, exit_codes: Sequence[int]) -> Group:
    """One block per spec: its full path, outcome, exit code and time, then its details.

    Stacked rather than in columns, so that a long path and a located error
    (``file:line:col``) are shown whole at any width.

    Parameters
    ----------
    batch
        The batch's results.
    exit_codes
        The exit code of each result, in the same order (the CLI decides them).

    Returns
    -------
    rich.console.Group
        The lines, ready to print.
    """
    lines: list[RenderableType] = [Text("lpvtool batch", style="bold")]
    for r, code in zip(batch.results, exit_codes, strict=True):
        head = Text(r.spec, style="bold")
        head.append("  ")
        head.append(r.outcome.replace("_", " "), style=_OUTCOME_STYLE[r.outcome])
        head.append(f"  exit {code}  ")
        head.append("cached" if r.cached else f"{r.seconds:.2f} s", style="dim")
        lines.append(head)
        for detail in _details(r):
            lines.append(Padding(Text(detail), (0, 0, 0, 4)))
    return Group(*lines)
