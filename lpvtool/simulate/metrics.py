"""Performance figures of one trajectory: peak input, settling, overshoot, steady-state error."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lpvtool.simulate.results import Metrics

__all__ = [
    "SETTLING_FLOOR",
    "SETTLING_FRACTION",
    "TRANSIENT_BAND",
    "settling_band",
    "transient_end",
    "trajectory_metrics",
]

#: The band of :func:`transient_end`, relative to the signal's range.
TRANSIENT_BAND = 0.02

#: The settling band, as a fraction of the largest distance to the final value.
SETTLING_FRACTION = 0.02

#: The absolute floor of the settling band, relative to max(1, max_t |x_j(t)|):
#: below it a state is numerically at rest.
SETTLING_FLOOR = 1e-9


def settling_floor(y: np.ndarray) -> float:
    """The absolute floor of the settling band of y (M,): float64 noise, not motion."""
    peak = float(np.max(np.abs(y))) if y.size else 0.0
    return SETTLING_FLOOR * max(1.0, peak if np.isfinite(peak) else 1.0)


def settling_band(y: np.ndarray) -> float:
    """The 2 % settling band of y (M,) around its final value y[-1].

    2 % of the largest error max_t |y(t) − y(t_end)| (the convention of MATLAB's
    ``lsiminfo`` for responses that are not steps), with the absolute floor
    :func:`settling_floor`. The error is measured from the final value, so a state
    that starts at 0, swings and returns to 0 gets a band of 2 % of its swing, not
    2 % of |y(t_end) − y(0)| ≈ 0.
    """
    error = np.abs(y - y[-1])
    largest = float(error.max()) if error.size else 0.0
    if not np.isfinite(largest):
        largest = 0.0
    return max(SETTLING_FRACTION * largest, settling_floor(y))


def trajectory_metrics(
    t: np.ndarray,
    x: np.ndarray,
    u: np.ndarray,
    x_d: np.ndarray | None,
    intervals: Sequence[tuple[float, float]],
) -> Metrics:
    """The :class:`Metrics` of samples t (M,), x (M, n), u (M, m); x_d None for regulation."""
    n = x.shape[1]
    peak = tuple(float(np.max(np.abs(u[:, k]))) for k in range(u.shape[1]))

    def settle(y: np.ndarray, target: float, band: float) -> float | None:
        outside = np.flatnonzero(np.abs(y - target) > band)
        if outside.size == 0:
            return float(t[0])
        last = int(outside[-1])
        if last == y.size - 1:
            return None
        return float(t[last + 1])

    settling: list[float | None] = []
    settling_ref: list[float | None] = []
    overshoot: list[float | None] = []
    for j in range(n):
        y = x[:, j]
        final, start = float(y[-1]), float(y[0])
        band = settling_band(y)
        settling.append(settle(y, final, band))
        span = abs(final - start)
        if span <= band:
            # The state ends where it started (a state excited through coupling
            # and regulated back to 0): there is no step to overshoot.
            overshoot.append(None)
        else:
            beyond = (y - final) * np.sign(final - start)
            overshoot.append(float(max(0.0, float(beyond.max())) / span * 100.0))
        if x_d is not None:
            ref_span = abs(float(x_d[j]) - start) or abs(float(x_d[j]))
            ref_band = max(SETTLING_FRACTION * ref_span, settling_floor(y))
            settling_ref.append(settle(y, float(x_d[j]), ref_band) if ref_span else None)
    sse = x[-1] - (x_d if x_d is not None else 0.0)
    outside = float(sum(b - a for a, b in intervals))
    return Metrics(
        peak_abs_u=peak,
        settling_time=tuple(settling),
        settling_time_reference=tuple(settling_ref) if x_d is not None else None,
        overshoot=tuple(overshoot),
        steady_state_error=tuple(float(v) for v in sse),
        time_outside_box=outside,
    )


def transient_end(t: np.ndarray, y: np.ndarray, *, until: float) -> float:
    """When y (M,) stops moving on [t_0, until]: the end of its transient.

    The time after which y stays within :data:`TRANSIENT_BAND` of its range
    (max − min over the interval) around its value at ``until``; t_0 for a constant y.
    Used to pick the zoom window of the plots (the buck regulation is over in about
    2 ms of a 50 ms run).
    """
    inside = t <= until
    if inside.sum() < 2:
        return float(t[0])
    ts, ys = t[inside], y[inside]
    span = float(ys.max() - ys.min())
    if span == 0.0 or not np.isfinite(span):
        return float(ts[0])
    outside = np.flatnonzero(np.abs(ys - ys[-1]) > TRANSIENT_BAND * span)
    if outside.size == 0:
        return float(ts[0])
    return float(ts[min(int(outside[-1]) + 1, ts.size - 1)])
