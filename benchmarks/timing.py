"""CPU timing for the benchmarks: interleaved runs, the minimum of each.

One load spike on this shared machine lengthens whatever runs during it. Run back to
back, a spike can land on all the runs of one contender and none of the other, and a
median then moves a ratio; interleaved (a, b, c, a, b, c, …), the contenders share the
spikes, and the minimum over rounds is the run that the machine disturbed least.
CPU time (``time.process_time``: user + system of this process) rather than the wall
clock, which counts the time other processes held the cores.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

__all__ = ["cpu_once", "interleaved_min"]


def cpu_once(fn: Callable[[], object]) -> float:
    """The CPU time of one call of ``fn``."""
    start = time.process_time()
    fn()
    return time.process_time() - start


def interleaved_min(
    fns: Mapping[str, Callable[[], object]], repeat: int | Mapping[str, int] = 3
) -> dict[str, float]:
    """Least CPU time of each of ``fns`` over interleaved rounds, after one warm-up each.

    ``repeat`` is the number of rounds, for all or per name (a slow peer may take part
    in the first rounds only); every round runs each remaining function once, in turn.
    """
    counts = {k: repeat[k] if isinstance(repeat, Mapping) else repeat for k in fns}
    for fn in fns.values():
        fn()
    best = {k: float("inf") for k in fns}
    for r in range(max(counts.values(), default=0)):
        for k, fn in fns.items():
            if r < counts[k]:
                best[k] = min(best[k], cpu_once(fn))
    return best
