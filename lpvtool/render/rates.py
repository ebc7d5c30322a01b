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
from rich.console import Console  # noqa: E402
from rich.table import Table  # noqa: E402
from rich.text import Text  # noqa: E402

from lpvtool.numerics.rounding import bound_text  # noqa: E402
from lpvtool.render.style import STATUS_STYLE, number_text  # noqa: E402

__all__ = ["frozen_peak_text", "rate_sweep_figure", "render_rates"]


def render_rates(report: dict[str, Any], console: Console) -> None:
    """The rate-bounded tests and, when run, the sweep γ against the rate scaling."""
    from lpvtool.lmi.families import FORM_KEY

    rb = report.get("rate_bounded")
    if rb:
        t = Table(
            title=f"Rate-bounded tests (assume {rb['rates_text']}; not for arbitrary θ(t))",
            title_justify="left",
        )
        for c in ("test", "P(θ)", "status", "γ / β", "cells", "LMIs", "grid θ×θ̇"):
            t.add_column(c, no_wrap=c == "test")
        for x in rb["tests"]:
            grid = x.get("grid")
            cell = "–" if not grid else ("passes" if grid["passed"] else "FAILS")
            value = x.get("gamma") if x.get("gamma") is not None else x.get("cost_bound")
            t.add_row(
                x["name"],
                x[FORM_KEY],
                Text(x["status"], style=STATUS_STYLE.get(x["status"], "")),
                number_text(value),
                str(len(x.get("cells") or [])),
                str(x.get("n_lmis", 0)),
                cell,
            )
        console.print(t)
        for x in rb["tests"]:
            console.print(
                f"[bold]{x['name']}[/bold] [dim]({x['theorem']})[/dim]: {x['message']}",
                highlight=False,
            )
        peak = rb.get("frozen_peak")
        if peak:
            console.print(frozen_peak_text(peak), highlight=False)
    sw = report.get("rate_sweep")
    if sw:
        t = Table(title="γ against the rate scaling (L2 gain, PDLF)", title_justify="left")
        for c in ("scaling", "rates assumed", "status", "γ", "cells"):
            t.add_column(c)
        for p in sw["points"]:
            t.add_row(
                str(p["scale"]),
                p["rates_text"],
                Text(p["status"], style=STATUS_STYLE.get(p["status"], "")),
                number_text(p.get("gamma")),
                str(p.get("cells", 0)),
            )
        console.print(t)
        for note in sw.get("notes", []):
            console.print(f"[bold red]{note}[/bold red]", highlight=False)


def _point_text(at: Any) -> str:
    if not isinstance(at, dict):
        return ""
    return ", ".join(
        f"{k}={v:.4g}" if isinstance(v, (int, float)) else f"{k}={v}" for k, v in at.items()
    )


def frozen_peak_text(peak: dict[str, Any]) -> str:
    """The frozen H∞ peak line of the rate-bounded tests; no number when it has none.

    ``lower_bound`` is None (JSON's form of inf) when a frozen closed loop met is not
    Hurwitz (``stable: False``): the frozen H∞ norm is then infinite, and no γ exists.
    """
    where = _point_text(peak.get("at"))
    at = f" at ({where})" if where else ""
    lower = peak.get("lower_bound")
    if isinstance(lower, (int, float)) and math.isfinite(lower):
        return (
            "frozen H∞ peak (grid + local search) ≈ "
            f"{bound_text(float(lower), 6, 'down')}{at} in float64, an estimate: every γ is "
            "at least the true peak"
        )
    if peak.get("stable") is False:
        return (
            f"frozen H∞ peak (grid + local search, float64): none{at}: a frozen closed loop "
            "met is not Hurwitz, so its H∞ norm is infinite and no γ can hold"
        )
    return f"frozen H∞ peak (grid + local search, float64): no finite lower bound{at}"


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
    ax.set_xlabel("rate scaling s (rates s·ρ of the declared ρ)")
    ax.set_ylabel("γ")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, bbox_inches="tight")
    return buf.getvalue()
