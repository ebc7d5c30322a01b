"""``simulate --witness``: the replays as text, and the divergence (or amplification) plot."""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from rich.console import Console  # noqa: E402
from rich.text import Text  # noqa: E402

if TYPE_CHECKING:
    from lpvtool.pipeline.witness import WitnessReplay

__all__ = ["render_replays", "witness_figure", "witness_plot"]


def _flow(value: Any) -> str:
    """A YAML flow form of a scenario value (numbers as repr, texts quoted)."""
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)


def render_replays(report: dict[str, Any], console: Console) -> None:
    """One paragraph per replayed witness: the test, θ(t), the measurement, the conclusion."""
    for r in report["replays"]:
        w = r["witness"]
        word = "proven" if w["proven"] else "measured, not proven"
        head = Text(f"{r['test']}", style="bold")
        head.append(f" · {w['kind'].replace('_', ' ')} witness ({word})")
        console.print(head, soft_wrap=True, highlight=False)
        console.print(Text(f"  {w['claim']}"), soft_wrap=True, highlight=False)
        style = "green" if r["confirms"] else "bold red"
        console.print(Text(f"  {r['text']}", style=style), soft_wrap=True, highlight=False)
        if r.get("scenario"):  # the same run, to paste under simulations: of the spec
            sc = r["scenario"]
            keys = ("t_final", "parameters", "w")
            flow = ", ".join(f"{k}: {_flow(sc[k])}" for k in keys if k in sc)
            console.print(
                Text(f"  as a scenario (x0 = 0, regulation, measured α, plant: true): {{{flow}}}"),
                soft_wrap=True,
                highlight=False,
            )


def witness_figure(replays: Sequence[WitnessReplay]) -> Figure:
    """One panel per distinct replay.

    ‖x(t)‖ on a log axis with the claimed growth, or ‖z(t)‖ against γ‖w(t)‖ for an L2 witness.
    """
    distinct: list[WitnessReplay] = []
    for r in replays:
        if not any(r.run is d.run for d in distinct):
            distinct.append(r)
    fig = Figure(figsize=(8.0, 3.2 * len(distinct)), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(distinct), 1, squeeze=False)[:, 0]
    for ax, r in zip(axes, distinct, strict=True):
        names = " = ".join(x.test for x in replays if x.run is r.run)
        w, run = r.witness, r.run
        if w.kind == "frozen_l2":
            assert run.z_norm is not None and run.w_norm is not None and w.gamma is not None
            ax.plot(run.t, run.z_norm, label="‖z(t)‖", color="#c44e52")
            ax.plot(run.t, w.gamma * run.w_norm, label="γ‖w(t)‖", color="#4c72b0", ls="--")
            ax.set_ylabel("norm")
            ax.set_title(f"{names}: ‖z‖/‖w‖ = {run.measured:.6g} > γ = {w.gamma:.6g}", fontsize=9)
        else:
            ax.semilogy(run.t, run.x_norm, label="‖x(t)‖ (simulated)", color="#c44e52")
            claimed = np.exp(np.minimum(r.claimed * run.t, 700.0))
            ax.semilogy(
                run.t, claimed, label=f"e^({r.claimed:.4g} t) (claimed)", ls="--", color="k"
            )
            for s in run.switches[:40]:
                ax.axvline(s, color="0.8", lw=0.6, zorder=0)
            ax.set_ylabel("‖x(t)‖ / ‖x(0)‖")
            ax.set_title(
                f"{names}: growth {run.measured:.4g} /s (claimed {r.claimed:.4g} /s)", fontsize=9
            )
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=8, loc="best")
    return fig


def witness_plot(replays: Sequence[WitnessReplay], fmt: str, *, dpi: int = 130) -> bytes:
    """:func:`witness_figure` as PNG or SVG bytes."""
    buffer = io.BytesIO()
    metadata = {"Date": None} if fmt == "svg" else {"Software": None}
    witness_figure(replays).savefig(buffer, format=fmt, dpi=dpi, metadata=metadata)
    return buffer.getvalue()
