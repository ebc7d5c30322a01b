"""Rate-bounded tests and the rate sweep: a rich table each, and the sweep's figure.

Input is the check report (``report["rate_bounded"]``, ``report["rate_sweep"]``, built by
:func:`lpvtool.report.build.check_report`).  Every row says which rate bounds it assumes: a
rate-bounded certificate is never shown as holding for arbitrary θ(t).
"""

from __future__ import annotations

import io
import math
from typing import Any, Literal

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from rich import box  # noqa: E402
from rich.console import Console  # noqa: E402
from rich.table import Table  # noqa: E402
from rich.text import Text  # noqa: E402

from lpvtool.numerics.rounding import bound_text  # noqa: E402
from lpvtool.render.style import STATUS_STYLE  # noqa: E402

__all__ = ["frozen_peak_text", "rate_sweep_figure", "render_rates"]


def _table(console: Console, title: str, *columns: str) -> Table:
    """The title on its own line, then the layout of the check's own table.

    A header rule, no edges, cells that fold: the rate-bounded tables fit 80 columns as
    the summary does (a boxed table cut its cells to ``certi…``), and the title is not
    wrapped to the table's width.
    """
    console.print(Text(title, style="bold"))
    t = Table(
        box=box.SIMPLE_HEAD,
        show_edge=False,
        pad_edge=False,
        padding=(0, 1, 0, 0),
        header_style="bold",
    )
    for c in columns:
        t.add_column(c, overflow="fold")
    return t


def _stacked(name: str) -> str:
    """``family.variant`` on two lines, as the summary table stacks its names."""
    head, dot, tail = name.partition(".")
    return f"{head}\n  .{tail}" if dot else name


def render_rates(report: dict[str, Any], console: Console, *, verbose: bool = False) -> None:
    """The rate-bounded tests and, when run, the sweep γ against the rate scaling.

    Each test's theorem and message are printed with ``verbose`` only (``check -v``),
    as the summary's are; the frozen peak line always.
    """
    from rich.markup import escape

    from lpvtool.lmi.families import FORM_KEY

    rb = report.get("rate_bounded")
    if rb:
        t = _table(
            console,
            f"Rate-bounded tests (assume {rb['rates_text']}; not for arbitrary θ(t))",
            "test",
            "P(θ)",
            "status",
            "γ / β",
            "cells",
            "LMIs",
            "grid θ×θ̇",
        )
        for x in rb["tests"]:
            grid = x.get("grid")
            cell = "–" if not grid else ("passes" if grid["passed"] else "FAILS")
            value = x.get("gamma") if x.get("gamma") is not None else x.get("cost_bound")
            t.add_row(
                _stacked(x["name"]),
                x[FORM_KEY],
                Text(x["status"].replace("_", " "), style=STATUS_STYLE.get(x["status"], "")),
                _certified_bound(value, x["status"]) + _floor_text(x.get("floor"), x["status"]),
                str(len(x.get("cells") or [])),
                str(x.get("n_lmis", 0)),
                cell,
            )
        console.print(t)
        for x in rb["tests"] if verbose else ():
            console.print(
                f"[bold]{x['name']}[/bold] [dim]({escape(x['theorem'])})[/dim]: "
                + escape(x["message"]),
                highlight=False,
            )
        peak = rb.get("frozen_peak")
        if peak:
            proven = ((report.get("frozen") or {}).get("hinf") or {}).get("lower_bound")
            console.print(frozen_peak_text(peak, proven=proven), highlight=False)
    sw = report.get("rate_sweep")
    if sw:
        t = _table(
            console,
            "γ against the rate scaling (L2 gain, PDLF)",
            "scaling",
            "rates assumed",
            "status",
            "γ",
            "cells",
        )
        for p in sw["points"]:
            t.add_row(
                str(p["scale"]),
                Text(p["rates_text"]),  # per-step rates read θ[k+1]: not markup
                Text(p["status"].replace("_", " "), style=STATUS_STYLE.get(p["status"], "")),
                _certified_bound(p.get("gamma"), p["status"]),
                str(p.get("cells", 0)),
            )
        console.print(t)
        for note in sw.get("notes", []):
            console.print(f"[bold red]{note}[/bold red]", highlight=False)


def _certified_bound(value: Any, status: str) -> str:
    """A certified γ or β, an upper bound: rounded up, as the verdict line rounds γ_min.

    An uncertified test has no bound to print (its solver's γ is not one).
    """
    if value is None or status != "certified":
        return "–"
    return bound_text(float(value), 4, "up")


def _floor_text(floor: Any, status: str) -> str:
    """The PDLF floor after a certified bound: a necessary condition, rounded down."""
    if floor is None or status != "certified":
        return ""
    return f" (floor {bound_text(float(floor), 4, 'down')})"


def _point_text(at: Any) -> str:
    if not isinstance(at, dict):
        return ""
    return ", ".join(
        f"{k}={v:.4g}" if isinstance(v, (int, float)) else f"{k}={v}" for k, v in at.items()
    )


def frozen_peak_text(peak: dict[str, Any], *, proven: float | None = None) -> str:
    """The frozen H∞ peak line of the rate-bounded tests; no number when it has none.

    ``lower_bound`` is None (JSON's form of inf) when a frozen closed loop met is not
    Hurwitz (``stable: False``): the frozen H∞ norm is then infinite, and no γ exists.
    The peak is a float64 estimate; ``proven`` is the check's frozen H∞ lower bound
    proven by interval arithmetic (the verdict line's ``frozen ≥``), said as proven.
    """
    where = _point_text(peak.get("at"))
    at = f" at ({where})" if where else ""
    lower = peak.get("lower_bound")
    if isinstance(lower, (int, float)) and math.isfinite(lower):
        text = (
            "frozen H∞ peak (grid + local search) ≈ "
            f"{bound_text(float(lower), 6, 'down')}{at} in float64, an estimate"
        )
        if isinstance(proven, (int, float)) and math.isfinite(proven) and proven > 0:
            return (
                f"{text}; proven by interval arithmetic: every γ ≥ "
                f"{bound_text(float(proven), 4, 'down')} (the verdict's frozen bound)"
            )
        return f"{text}, not proven: every γ is at least the true peak"
    if peak.get("stable") is False:
        return (
            f"frozen H∞ peak (grid + local search, float64): none{at}: a frozen closed loop "
            "met is not Hurwitz, so its H∞ norm is infinite and no γ can hold"
        )
    return f"frozen H∞ peak (grid + local search, float64): no finite lower bound{at}"


def _readable_gamma_axis(ax: Any) -> None:
    """Plain γ tick labels: no offset (``1e-7+2.000001e-1``) when γ is flat.

    A curve flat to a few parts in 10⁶ gets a window of ±5 % around it, so that the
    ticks are a few round numbers rather than the digits of solver noise.
    """
    low, high = ax.get_ylim()
    middle = 0.5 * (low + high)
    if math.isfinite(middle) and high - low <= 1e-6 * max(abs(middle), 1e-300):
        half = 0.05 * abs(middle) if middle != 0 else 1.0
        ax.set_ylim(middle - half, middle + half)
    ax.ticklabel_format(axis="y", style="plain", useOffset=False)


def rate_sweep_figure(sweep: dict[str, Any], *, fmt: Literal["png", "svg"] = "png") -> bytes:
    """γ against the rate scaling: the curve from frozen θ to arbitrarily fast θ.

    Finite scalings are points on a symmetric-log axis; arbitrarily fast θ (a constant P)
    and the frozen lower bound are horizontal lines.
    """
    fig = Figure(figsize=(6.4, 4.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    pts = [p for p in sweep["points"] if p["scale"] != "inf" and p.get("gamma") is not None]
    if pts:
        xs = np.array([float(p["scale"]) for p in pts])
        ys = np.array([float(p["gamma"]) for p in pts])
        ax.plot(xs, ys, "o-", color="#1f5fa8", label="certified γ, parameter-dependent P(θ)")
    inf = [p for p in sweep["points"] if p["scale"] == "inf" and p.get("gamma") is not None]
    if inf:
        ax.axhline(
            float(inf[0]["gamma"]), color="#b03a2e", ls="--", label="arbitrary θ(t), common P"
        )
    if sweep.get("frozen_lower_bound") is not None:
        ax.axhline(
            float(sweep["frozen_lower_bound"]),
            color="0.4",
            ls=":",
            label="frozen H∞ peak (lower bound)",
        )
    ax.set_xscale("symlog", linthresh=0.1)
    _readable_gamma_axis(ax)
    ax.set_xlabel("rate scaling s (rates s·ρ of the declared ρ)")
    ax.set_ylabel("γ")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, bbox_inches="tight")
    return buf.getvalue()
