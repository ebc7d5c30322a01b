"""Progress of a long run, as events the core sends to a callback it is given.

The core never prints: :func:`lpvtool.analysis.run_check` and
:func:`lpvtool.pipeline.run.check_spec` take ``progress: ProgressHook | None`` (keyword,
default None: nothing is sent) and call it with a :class:`ProgressEvent` as each piece
of work starts. :mod:`lpvtool.cli.progress` renders them on stderr; a test records them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

__all__ = ["ProgressEvent", "ProgressHook", "ProgressKind", "notify"]

#: What starts: a stage of the pipeline (design, the LMI tests, the augmented loop),
#: building the LMI data, the solve (with its verification) of one test, another
#: verification, or a check on the validation grid.
ProgressKind = Literal["stage", "build", "solve", "verify", "grid"]


@dataclass(frozen=True)
class ProgressEvent:
    """One piece of work that starts now.

    Parameters
    ----------
    kind
        See :data:`ProgressKind`.
    message
        What starts, in plain words (e.g. ``"solving closed_loop_qs"``).
    index, total
        For counted work: this is item ``index`` (1-based) of ``total``; both 0 when
        the work is not counted.
    test
        The test concerned, if any (e.g. ``"l2_gain"``).
    """

    kind: ProgressKind
    message: str
    index: int = 0
    total: int = 0
    test: str | None = None

    def __post_init__(self) -> None:
        if self.total < 0 or not 0 <= self.index <= self.total:
            raise ValueError(f"progress {self.index}/{self.total}: expected 0 ≤ index ≤ total")

    def text(self) -> str:
        """The event in one line: the message, then ``(index/total)`` when counted."""
        return f"{self.message} ({self.index}/{self.total})" if self.total else self.message


#: The callback: called with each event, returns nothing. It must not raise.
ProgressHook = Callable[[ProgressEvent], None]


def notify(
    progress: ProgressHook | None,
    kind: ProgressKind,
    message: str,
    *,
    index: int = 0,
    total: int = 0,
    test: str | None = None,
) -> None:
    """Send one event to ``progress`` (nothing when it is None)."""
    if progress is not None:
        progress(ProgressEvent(kind, message, index, total, test))
