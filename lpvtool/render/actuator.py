"""The test under actuator limits, from the check report's ``actuator_limits`` part."""

from __future__ import annotations

from typing import Any

from rich.console import Console
from rich.text import Text

__all__ = ["actuator_lines", "render_actuator"]


def _status(region: dict[str, Any]) -> str:
    return str(region["status"]).replace("_", " ")


def _axes(size: dict[str, Any]) -> str:
    return ", ".join(f"{a:.4g}" for a in size["semi_axes"])


def _region_lines(r: dict[str, Any], verbose: bool) -> list[Text]:
    head = f"actuator limits, {r['equilibrium']}: {_status(r)}"
    size = r.get("size")
    if r["status"] == "certified" and size is not None:
        head += f" · semi-axes {_axes(size)} · ball {size['ball_radius']:.4g}"
        if size.get("volume_ratio") is not None:
            head += f" · {size['volume_ratio']:.3g} of the state box"
        head += " (not counted)"
    elif r["status"] == "not_applicable":
        head += f": {r['message']}"
    out = [Text(head)]
    if verbose and r["status"] != "not_applicable":
        out.append(Text(f"  {r['message']}", style="dim"))
        if size is not None:
            out.append(Text(f"  size {size['box_note']}", style="dim"))
    for p in r.get("x0", []):
        where = "inside" if p["inside"] else "OUTSIDE"
        out.append(Text(f"  x0 of {p['scenario']}: {where} (√ρ = {p['level']:.4g})"))
    sat, sat_size = r.get("saturated"), r.get("saturated_size")
    if sat and sat["status"] == "certified" and sat_size is not None:
        out.append(
            Text(f"  saturated loop (u may saturate): attracts from semi-axes {_axes(sat_size)}")
        )
    elif sat:
        out.append(Text(f"  saturated loop: {_status(sat)}"))
    if sat and verbose:
        out.append(Text(f"  {sat['message']}", style="dim"))
    syn = r.get("synthesis")
    if syn:
        head = "gains whose region contains every x0"
        if syn["status"] == "certified":
            out.append(Text(f"  {head}: found and certified (gains in the JSON report)"))
        else:
            out.append(Text(f"  {head}: {syn['status']}"))
        if verbose:
            out.append(Text(f"  {syn['message']}", style="dim"))
    return out


def actuator_lines(part: dict[str, Any], *, verbose: bool = False) -> list[Text]:
    """One line per equilibrium (its region's status and size), then what is not covered."""
    out = []
    for r in part["regions"]:
        out.extend(_region_lines(r, verbose))
    if verbose:
        out.extend(Text(f"  not covered: {why}", style="dim") for why in part["not_covered"])
        out.append(Text(f"  {part['theorem']}", style="dim"))
    return out


def render_actuator(report: dict[str, Any], console: Console, *, verbose: bool = False) -> None:
    """Print :func:`actuator_lines` when the report has the test under actuator limits."""
    part = report.get("actuator_limits")
    if part:
        for line in actuator_lines(part, verbose=verbose):
            console.print(line)
