"""Plots of simulation results (matplotlib, Agg; PNG or SVG bytes), after Figs. 5–15.

One figure per scenario. The left column holds the states and the inputs, the right
column the parameters θ_j(t) (with the box) and the scheduling weights α_i(t).
Several scheduling modes (``compare``) are overlaid: each mode has one colour and line
style everywhere; in the α panel the colour is the vertex and the line style the mode.
Intervals where θ(t) leaves the box are shaded red in every panel: the LMI
certificate does not cover them.

The time axis shows the transient: when the signals settle early in the run (the buck
regulation is over in about 2 ms of 50 ms), a second column repeats the states and
inputs over the transient (:func:`zoom_windows`; ``zoom`` picks it or turns it off), and
``time="log"`` draws a logarithmic time axis instead. An input's declared range
(``input_bounds``) is drawn as red dashed limits; a run that leaves it, or that does
not reach its target, is tagged in its panel, and the warnings are printed above the
panels. :func:`overlay_figure` draws the runs of several scenarios in one figure
(:func:`lpvtool.simulate.compare.overlays`), as Figs. 9–11 compare LPV controls 1, 2
and the proposed one.

The module is pure: it returns bytes and never writes files or touches pyplot's
global state (figures are built on :class:`matplotlib.figure.Figure` directly).
"""

from __future__ import annotations

import io
import math
import re
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.ticker import EngFormatter  # noqa: E402

from lpvtool.simulate import SimulationResult, Trajectory  # noqa: E402
from lpvtool.simulate.compare import Overlay  # noqa: E402
from lpvtool.simulate.metrics import transient_end  # noqa: E402

__all__ = [
    "PLOT_FORMATS",
    "ZOOM_FRACTION",
    "Zoom",
    "overlay_figure",
    "render_overlay",
    "render_plot",
    "simulation_figure",
    "zoom_windows",
]

#: A zoom column is drawn when a signal's transient window is at most this part of t_final.
ZOOM_FRACTION = 0.25

#: ``auto`` (a zoom column when the transient is short), ``off``, or a window end [s].
Zoom = Literal["auto", "off"] | float
TimeScale = Literal["linear", "log"]

#: File formats :func:`render_plot` writes.
PLOT_FORMATS: tuple[str, ...] = ("png", "svg")

_MODE_STYLE = {
    "measured": ("#1f5fa8", "-"),
    "estimated": ("#d9590b", "--"),
    "nearest": ("#2a8f3a", ":"),
}
_VERTEX_COLOURS = (
    "#4c72b0",
    "#dd8452",
    "#55a868",
    "#c44e52",
    "#8172b3",
    "#937860",
    "#da8bc3",
    "#8c8c8c",
    "#ccb974",
    "#64b5cd",
)
_UNCOVERED = "#e0474c"
_REFERENCE = "#555555"
_CONTROLLER_TITLE = {
    "regulation": "regulation, u = −K(α)x (Sec. 4.1, Figs. 5–7)",
    "tracking1": "LPV control 1, eq. (33) (Figs. 9–11)",
    "tracking2": "LPV control 2, u = u_d − K(α)(x − x_d), eq. (34) (Figs. 9–11)",
    "tracking3": "LPV control 3, integral action, eqs. (35)–(36) (Figs. 13–15)",
}
_GREEK = {
    "alpha",
    "beta",
    "gamma",
    "delta",
    "epsilon",
    "zeta",
    "eta",
    "theta",
    "iota",
    "kappa",
    "lambda",
    "mu",
    "nu",
    "xi",
    "pi",
    "rho",
    "sigma",
    "tau",
    "phi",
    "chi",
    "psi",
    "omega",
    "Gamma",
    "Delta",
    "Theta",
    "Lambda",
    "Xi",
    "Pi",
    "Sigma",
    "Phi",
    "Psi",
    "Omega",
}
_NAME = re.compile(r"([A-Za-z]+)(?:_([A-Za-z0-9]+))?\Z")


def _tex(name: str) -> str:
    r"""A signal name in mathtext: ``v_c`` → $v_{c}$, ``theta`` → $\theta$."""
    match = _NAME.match(name)
    if not match:
        return name.replace("$", r"\$")
    base, sub = match.groups()
    base = f"\\{base}" if base in _GREEK else base
    sub_tex = "" if sub is None else f"_{{\\mathrm{{{sub}}}}}" if len(sub) > 1 else f"_{{{sub}}}"
    return f"${base}{sub_tex}$"


def _label(name: str, units: dict[str, str]) -> str:
    unit = units.get(name)
    return f"{_tex(name)} [{unit}]" if unit else _tex(name)


def _shade(ax: Axes, intervals: Sequence[tuple[float, float]]) -> None:
    for a, b in intervals:
        ax.axvspan(a, b, color=_UNCOVERED, alpha=0.13, lw=0, zorder=0)


def _longest(runs: Sequence[Trajectory]) -> Trajectory:
    return max(runs, key=lambda r: r.t_end)


_LIMIT = "#c0392b"
_WARN = "#8a4b00"


@dataclass(frozen=True)
class _Series:
    """One curve set: a run with its legend label, colour and line style."""

    run: Trajectory
    label: str
    short: str
    colour: str
    style: str | tuple[int, tuple[int, int]]


def _nice_ceil(v: float) -> float:
    """The smallest 1, 2, 2.5 or 5 × 10^k at or above v."""
    e = 10.0 ** math.floor(math.log10(v))
    return next(m * e for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * e >= v * (1 - 1e-9))


def zoom_windows(
    result: SimulationResult, zoom: Zoom = "auto", *, runs: Sequence[Trajectory] | None = None
) -> list[float] | None:
    """The zoom window end of each state and input row, or None for no zoom column.

    ``auto``: the end of the first transient (:func:`lpvtool.simulate.metrics.transient_end`
    up to the first jump of θ), over all runs, times 1.5 and rounded up; a column is
    drawn when some row's window is at most :data:`ZOOM_FRACTION` of t_final, and rows
    within 4× of the widest short window share it; the others keep their own (a slow
    row shows its longer transient). A number: that window for every row. ``off``: None.
    """
    sc = result.scenario
    T = sc.t_final
    if zoom == "off":
        return None
    rows = result.runs if runs is None else runs
    n, m = len(result.states), len(result.inputs)
    if not isinstance(zoom, str):
        return [min(float(zoom), T)] * (n + m) if 0 < zoom < T else None
    switches = sc.signals.switch_times(T)
    until = switches[0] if switches else T
    ends = []
    for r in range(n + m):
        signal = [run.x[:, r] if r < n else run.u[:, r - n] for run in rows]
        end = max(transient_end(run.t, y, until=until) for run, y in zip(rows, signal, strict=True))
        ends.append(_nice_ceil(max(1.5 * end, 1e-6 * T)))
    short = [w for w in ends if w <= ZOOM_FRACTION * T]
    if not short:
        return None
    common = max(short)  # one time axis for the rows of similar speed
    return [common if common / 4 <= w <= common else min(w, T) for w in ends]


def _series(result: SimulationResult) -> list[_Series]:
    out = []
    for run in result.runs:
        colour, style = _MODE_STYLE[run.scheduling]
        out.append(_Series(run, run.label, run.scheduling, colour, style))
    return out


def _signal_panel(
    ax: Axes,
    series: Sequence[_Series],
    row: int,
    result: SimulationResult,
    *,
    tags: bool,
) -> None:
    """One state (row < n) or input row: curves, reference, limits, shading, stops."""
    sc = result.scenario
    n = len(result.states)
    _shade(ax, _longest([s.run for s in series]).box_intervals)
    ax.grid(True, color="#dddddd", lw=0.6)
    ax.margins(x=0)
    for s in series:
        if s.run.stopped is not None:
            ax.axvline(s.run.t_end, color="#222222", lw=1.2, ls=(0, (4, 2)), zorder=1)
    if row < n:
        for s in series:
            ax.plot(s.run.t, s.run.x[:, row], color=s.colour, ls=s.style, lw=1.5)
        if sc.x_d is not None:
            ax.axhline(sc.x_d[row], color=_REFERENCE, lw=1.0, ls=(0, (6, 3)), zorder=1)
        name = result.states[row]
    else:
        k = row - n
        for s in series:
            # a discrete or sampled-data run holds u between samples: stairs (steps-post)
            style = "steps-post" if result.hold is not None else "default"
            ax.plot(s.run.t, s.run.u[:, k], color=s.colour, ls=s.style, lw=1.5, drawstyle=style)
            if s.run.u_d is not None:
                ax.plot(s.run.t, s.run.u_d[:, k], color=s.colour, ls=":", lw=1.0, alpha=0.8)
        if sc.saturation is not None:
            for bound in (sc.saturation[0][k], sc.saturation[1][k]):
                if math.isfinite(bound):
                    ax.axhline(bound, color="#777777", lw=0.9, ls=":", zorder=1)
        if sc.input_bounds is not None:
            for bound in (sc.input_bounds[0][k], sc.input_bounds[1][k]):
                if math.isfinite(bound):
                    ax.axhline(bound, color=_LIMIT, lw=1.0, ls=(0, (3, 2)), zorder=1)
        name = result.inputs[k]
    ax.set_ylabel(_label(name, dict(sc.units)))
    if tags:
        _tag(ax, _panel_tags(series, row, result))


def _panel_tags(series: Sequence[_Series], row: int, result: SimulationResult) -> list[str]:
    """Short marks of what went wrong in this row (the full text is above the panels)."""
    n = len(result.states)
    out = []
    for s in series:
        goal, rng = s.run.goal, s.run.input_range
        if row < n and goal is not None and result.states[row] in goal.failed:
            target = "its reference" if goal.goal == "track" else "0"
            out.append(f"⚠ {s.short}: does not reach {target}")
        if row >= n and rng is not None and rng.left[row - n]:
            k = row - n
            lo, hi = rng.lower[k], rng.upper[k]
            out.append(
                f"⚠ {s.short}: leaves [{lo:g}, {hi:g}] "
                f"({rng.minimum[k]:.3g} to {rng.maximum[k]:.3g})"
            )
    return out


def _tag(ax: Axes, lines: Sequence[str]) -> None:
    """Tags inside the axes, where they cover the least data (a legend placed 'best')."""
    if not lines:
        return
    old = ax.get_legend()
    handles = [Patch(visible=False) for _ in lines]
    legend = ax.legend(
        handles,
        list(lines),
        loc="best",
        fontsize=7.5,
        handlelength=0,
        handletextpad=0,
        labelcolor=_WARN,
        framealpha=0.85,
        borderpad=0.4,
    )
    if old is not None:
        ax.add_artist(old)
    legend.set_zorder(5)


def _zoom_column(
    fig: Figure,
    cells: Sequence[Any],
    full: Sequence[Axes],
    windows: Sequence[float],
    series: Sequence[_Series],
    result: SimulationResult,
) -> list[Axes]:
    """The states and inputs again, each over [0, its window], y shared with the full row."""
    t_unit = dict(result.scenario.units).get("t", "s")
    axes = []
    for row, (cell, ax_full, w) in enumerate(zip(cells, full, windows, strict=True)):
        ax = fig.add_subplot(cell, sharey=ax_full)
        _signal_panel(ax, series, row, result, tags=False)
        ax.set_ylabel("")
        ax.set_xlim(0.0, w)
        if t_unit == "s":  # 20 µs, 2 ms: engineering prefixes on the short axis
            ax.xaxis.set_major_formatter(EngFormatter(unit="s"))
            window = EngFormatter(unit="s")(w)
        else:
            window = f"{w:g} {t_unit}"
        ax.set_title(f"zoom: t ≤ {window}", fontsize=8.5, loc="left", pad=2)
        axes.append(ax)
    for ax, w, below in zip(axes[:-1], windows[:-1], windows[1:], strict=True):
        if w == below:  # the row below shows the same time axis
            ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel("$t$" if t_unit == "s" else f"$t$ [{t_unit}]")
    return axes


_WARN_SIZE = 7.5  # points


def _wrapped(warnings: Sequence[str], width_in: float) -> str:
    """The warnings numbered and wrapped to the figure width (0.62 em per character)."""
    chars = max(40, int(width_in * 72 / (_WARN_SIZE * 0.62)))
    return "\n".join(
        textwrap.fill(w, width=chars, initial_indent=f"⚠ {i + 1}. ", subsequent_indent="     ")
        for i, w in enumerate(warnings)
    )


def _warnings_panel(fig: Figure, cell: Any, warnings: Sequence[str], width_in: float) -> None:
    """The warnings in an axes of their own above the panels."""
    ax = fig.add_subplot(cell)
    ax.set_axis_off()
    text = _wrapped(warnings, width_in)
    ax.text(
        0.0,
        1.0,
        text,
        transform=ax.transAxes,
        va="top",
        ha="left",
        fontsize=_WARN_SIZE,
        color=_WARN,
        linespacing=1.2,
    )


def _warnings_height(warnings: Sequence[str], width_in: float) -> float:
    """Inches the warnings need: their lines at 1.2 × the font size, and a margin."""
    lines = _wrapped(warnings, width_in).count("\n") + 1
    return 0.1 + lines * _WARN_SIZE * 1.2 / 72


def _time_axis(axes: Sequence[Axes], result: SimulationResult, time: TimeScale) -> None:
    """Linear [0, t_final], or logarithmic from the first positive sample."""
    T = result.scenario.t_final
    if time == "linear":
        axes[0].set_xlim(0.0, T)  # shared: a run that stopped early leaves a gap
        return
    first = min(float(r.t[r.t > 0].min()) if np.any(r.t > 0) else T for r in result.runs)
    for ax in axes:
        ax.set_xscale("log")
    axes[0].set_xlim(max(first, 1e-6 * T), T)


def _stop_notes(ax: Axes, runs: Sequence[Trajectory]) -> None:
    """'stopped at t = …' at each early stop, inside the axes (right-aligned near the end)."""
    stops = sorted({run.t_end for run in runs if run.stopped is not None})
    lo, hi = ax.get_xlim()
    for t_stop in stops:
        which = ", ".join(r.scheduling for r in runs if r.stopped is not None and r.t_end == t_stop)
        reason = next(r.stopped for r in runs if r.t_end == t_stop and r.stopped is not None)
        why = "singular plant" if "singular" in reason else "stopped"
        right = hi > lo and (t_stop - lo) / (hi - lo) > 0.5
        ax.annotate(
            f"{why} at t = {t_stop:.4g} ({which})",
            xy=(t_stop, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(-4 if right else 4, -4),
            textcoords="offset points",
            ha="right" if right else "left",
            va="top",
            fontsize=8,
            color="#333333",
        )


def _layout(
    rows: int,
    windows: list[float] | None,
    warnings: Sequence[str],
    *,
    right: bool,
) -> tuple[Figure, Any, Any, int]:
    """The figure, its panel grid (full, zoom, right column) and the warnings cell on top."""
    ratios = [1.5] + ([1.0] if windows is not None else []) + ([1.5] if right else [])
    cols = len(ratios)
    width = max(9.0, 1.0 + 5.2 * sum(ratios) / 1.5)
    foot = _warnings_height(warnings, width) if warnings else 0.0
    fig = Figure(figsize=(width, 2.25 * rows + 1.5 + foot), layout="constrained")
    FigureCanvasAgg(fig)
    if not warnings:
        return fig, fig.add_gridspec(rows, cols, width_ratios=ratios), None, cols
    outer = fig.add_gridspec(2, 1, height_ratios=[foot, 2.25 * rows])
    grid = outer[1].subgridspec(rows, cols, width_ratios=ratios)
    return fig, grid, outer[0], cols


def _parameter_panels(right: Sequence[Axes], result: SimulationResult) -> None:
    """θ_j(t) with the box, then α_i(t) (colour per vertex, style per mode)."""
    sc, runs = result.scenario, result.runs
    units, q = dict(sc.units), len(result.parameters)
    ref = _longest(runs)
    # parameters with their box
    lower, upper = result.bounds
    t_dense = np.linspace(0.0, ref.t_end, 2001)  # θ(t) is known: draw it smoothly
    theta_dense = sc.signals.on(t_dense)
    for j, name in enumerate(result.parameters):
        ax = right[j]
        ax.axhspan(lower[j], upper[j], color="#3a9d5d", alpha=0.08, lw=0, zorder=0)
        for bound in (lower[j], upper[j]):
            ax.axhline(bound, color="#3a9d5d", lw=0.9, ls="--", zorder=1)
        ax.plot(t_dense, theta_dense[:, j], color="#222222", lw=1.4)
        ax.set_ylabel(_label(name, units))

    # α_i(t): colour per vertex, style per mode
    ax_alpha = right[q]
    for run in runs:
        _, style = _MODE_STYLE[run.scheduling]
        for i in range(run.alpha.shape[1]):
            ax_alpha.plot(
                run.t,
                run.alpha[:, i],
                color=_VERTEX_COLOURS[i % len(_VERTEX_COLOURS)],
                ls=style,
                lw=1.3,
                drawstyle="steps-post"
                if run.scheduling == "nearest" or result.hold is not None
                else "default",
            )
    ax_alpha.axhline(0.0, color="#999999", lw=0.7)
    ax_alpha.axhline(1.0, color="#999999", lw=0.7)
    ax_alpha.set_ylabel(r"$\alpha_i$")
    vertex_handles = [
        Line2D(
            [],
            [],
            color=_VERTEX_COLOURS[i % len(_VERTEX_COLOURS)],
            lw=1.6,
            label=f"$\\alpha_{{{i + 1}}}$ " + label.split(" ", 2)[-1],
        )
        for i, label in enumerate(result.vertex_labels)
    ]
    ax_alpha.legend(handles=vertex_handles, fontsize=7.5, ncol=2, loc="best", framealpha=0.85)


def simulation_figure(
    result: SimulationResult, *, zoom: Zoom = "auto", time: TimeScale = "linear"
) -> Figure:
    """Build the figure of one scenario.

    Parameters
    ----------
    result
        A simulated scenario (one or several scheduling modes).
    zoom
        ``auto``, ``off`` or a window end (see :func:`zoom_windows`); ignored with
        ``time="log"``.
    time
        ``linear`` or ``log`` time axis.

    Returns
    -------
    matplotlib.figure.Figure
        States and inputs on the left (and over the transient), parameters (with the
        box) and α on the right, the run's warnings underneath.
    """
    sc = result.scenario
    runs = result.runs
    ref = _longest(runs)
    n, m, q = len(result.states), len(result.inputs), len(result.parameters)
    rows = max(n + m, q + 1)
    windows = zoom_windows(result, zoom) if time == "linear" else None
    warnings = result.all_warnings
    fig, grid, top, cols = _layout(rows, windows, warnings, right=True)
    left = [fig.add_subplot(grid[i, 0]) for i in range(n + m)]
    right = [fig.add_subplot(grid[i, cols - 1]) for i in range(q + 1)]
    for ax in left[1:]:
        ax.sharex(left[0])
    for ax in right:
        ax.sharex(left[0])
    intervals = ref.box_intervals
    series = _series(result)

    # states and inputs, one colour/style per mode
    reference_label = (
        "reference x̄_d (input of eq. 33)" if sc.controller == "tracking1" else "reference x_d"
    )
    for row, ax in enumerate(left):
        _signal_panel(ax, series, row, result, tags=True)
    if windows is not None:
        cells = [grid[i, 1] for i in range(n + m)]
        _zoom_column(fig, cells, left, windows, series, result)
    for ax in right:
        _shade(ax, intervals)
        ax.grid(True, color="#dddddd", lw=0.6)
        ax.margins(x=0)
        for run in runs:
            if run.stopped is not None:
                ax.axvline(run.t_end, color="#222222", lw=1.2, ls=(0, (4, 2)), zorder=1)

    _parameter_panels(right, result)

    _finish_axes(fig, top, (left, right), result, runs, time=time, warnings=warnings)
    # one legend for the modes and the markings, under the panels
    handles = _legend_handles(series, result, runs, reference_label)
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=min(len(handles), 4),
        fontsize=9,
        frameon=False,
    )
    plant = "symbolic plant A(θ), B(θ)" if sc.plant == "true" else "polytopic plant Σα_i A_i"
    if result.hold is not None:  # a discrete plant, or sampled data: u held over Ts
        held = "discrete" if not result.domain.is_continuous else "sampled data"
        plant += f"; {held}, Ts = {result.hold:g} s"
    fig.suptitle(
        f"{result.model_name} — {sc.name}: {_CONTROLLER_TITLE[sc.controller]}; {plant}",
        fontsize=12,
    )
    return fig


def _finish_axes(
    fig: Figure,
    top: Any,
    columns: Sequence[Sequence[Axes]],
    result: SimulationResult,
    runs: Sequence[Trajectory],
    *,
    time: TimeScale,
    warnings: Sequence[str],
) -> None:
    """The shared time axis, the early stops, t under each column only, and the warnings."""
    _time_axis([ax for column in columns for ax in column], result, time)
    _stop_notes(columns[0][0], runs)
    t_unit = dict(result.scenario.units).get("t", "s")
    for column in columns:
        column[-1].set_xlabel(f"$t$ [{t_unit}]")
    for column in columns:
        for ax in column[:-1]:
            ax.tick_params(labelbottom=False)
    if top is not None:
        _warnings_panel(fig, top, warnings, fig.get_figwidth())


def _legend_handles(
    series: Sequence[_Series],
    result: SimulationResult,
    runs: Sequence[Trajectory],
    reference_label: str,
) -> list[Line2D | Patch]:
    """Legend entries: one line per series, the reference x_d, then the markings."""
    handles: list[Line2D | Patch] = [
        Line2D([], [], color=s.colour, ls=s.style, lw=1.8, label=s.label) for s in series
    ]
    if result.scenario.x_d is not None:
        handles.append(
            Line2D([], [], color=_REFERENCE, ls=(0, (6, 3)), lw=1.0, label=reference_label)
        )
    return handles + _marking_handles(result, runs)


def _marking_handles(result: SimulationResult, runs: Sequence[Trajectory]) -> list[Line2D | Patch]:
    """Legend entries of the limits, the uncovered intervals and the early stops."""
    sc = result.scenario
    handles: list[Line2D | Patch] = []
    if any(r.u_d is not None for r in runs):
        handles.append(Line2D([], [], color="#444444", ls=":", lw=1.0, label="u_d of eq. (34)"))
    if sc.input_bounds is not None:
        handles.append(
            Line2D([], [], color=_LIMIT, ls=(0, (3, 2)), lw=1.0, label="declared input range")
        )
    if sc.saturation is not None:
        handles.append(Line2D([], [], color="#777777", ls=":", lw=0.9, label="saturation"))
    if any(r.box_intervals for r in runs):
        handles.append(
            Patch(
                color=_UNCOVERED,
                alpha=0.25,
                label="θ outside the box: not covered by the certificate",
            )
        )
    if any(run.stopped is not None for run in runs):
        handles.append(
            Line2D([], [], color="#444444", ls=(0, (4, 2)), lw=1.0, label="run stopped early")
        )
    return handles


_OVERLAY_COLOURS = ("#1f5fa8", "#2a8f3a", "#d9590b", "#8e44ad", "#7f6a00", "#c0392b")
_OVERLAY_STYLES: tuple[str | tuple[int, tuple[int, int]], ...] = ("-", "--", (0, (5, 1)), "-.")


def overlay_figure(
    results: Sequence[SimulationResult],
    overlay: Overlay,
    *,
    zoom: Zoom = "auto",
    time: TimeScale = "linear",
) -> Figure:
    """The runs of several scenarios in one figure, as Figs. 9–11 compare the controllers.

    Parameters
    ----------
    results
        The simulated scenarios.
    overlay
        Which runs to draw (:func:`lpvtool.simulate.compare.overlays`).
    zoom, time
        As for :func:`simulation_figure`.

    Returns
    -------
    matplotlib.figure.Figure
        One row per state and input (and a zoom column), the warnings underneath.
    """
    base = results[overlay.members[0][0]]
    series = [
        _Series(
            results[i].runs[k],
            label,
            label.split(" (")[0],
            _OVERLAY_COLOURS[c % len(_OVERLAY_COLOURS)],
            _OVERLAY_STYLES[c % len(_OVERLAY_STYLES)],
        )
        for c, ((i, k), label) in enumerate(zip(overlay.members, overlay.labels, strict=True))
    ]
    runs = [s.run for s in series]
    n, m = len(base.states), len(base.inputs)
    windows = zoom_windows(base, zoom, runs=runs) if time == "linear" else None
    warnings = []
    for s in series:
        warnings += [f"[{s.short}] {w}" for w in s.run.warnings]
    for i in sorted({i for i, _ in overlay.members}):
        warnings += [f"[{results[i].scenario.name}] {w}" for w in results[i].warnings]
    fig, grid, top, _ = _layout(n + m, windows, warnings, right=False)
    left = [fig.add_subplot(grid[i, 0]) for i in range(n + m)]
    for ax in left[1:]:
        ax.sharex(left[0])
    for row, ax in enumerate(left):
        _signal_panel(ax, series, row, base, tags=True)
    if windows is not None:
        cells = [grid[i, 1] for i in range(n + m)]
        _zoom_column(fig, cells, left, windows, series, base)
    _finish_axes(fig, top, (left,), base, runs, time=time, warnings=warnings)
    handles = _legend_handles(series, base, runs, "reference (x̄_d of eq. 33 for LPV control 1)")
    fig.legend(handles=handles, loc="outside lower center", ncol=2, fontsize=9, frameon=False)
    fig.suptitle(
        f"{base.model_name} — {', '.join(overlay.scenarios)} overlaid (as Figs. 9–11)",
        fontsize=12,
    )
    return fig


def _encode(fig: Figure, fmt: str, dpi: int) -> bytes:
    if fmt not in PLOT_FORMATS:
        raise ValueError(f"render_plot: expected a format in {PLOT_FORMATS}, found {fmt!r}")
    buffer = io.BytesIO()
    metadata = {"Date": None} if fmt == "svg" else {"Software": None}
    fig.savefig(buffer, format=fmt, dpi=dpi, metadata=metadata)
    return buffer.getvalue()


def render_overlay(
    results: Sequence[SimulationResult],
    overlay: Overlay,
    fmt: Literal["png", "svg"] = "png",
    *,
    dpi: int = 130,
    zoom: Zoom = "auto",
    time: TimeScale = "linear",
) -> bytes:
    """Render :func:`overlay_figure` as PNG or SVG bytes."""
    return _encode(overlay_figure(results, overlay, zoom=zoom, time=time), fmt, dpi)


def render_plot(
    result: SimulationResult,
    fmt: Literal["png", "svg"] = "png",
    *,
    dpi: int = 130,
    zoom: Zoom = "auto",
    time: TimeScale = "linear",
) -> bytes:
    """Render :func:`simulation_figure` as PNG or SVG bytes.

    Parameters
    ----------
    result
        A simulated scenario.
    fmt
        ``png`` or ``svg``.
    dpi
        Resolution of a PNG.
    zoom, time
        As for :func:`simulation_figure`.

    Returns
    -------
    bytes
        The encoded image.
    """
    return _encode(simulation_figure(result, zoom=zoom, time=time), fmt, dpi)
