"""Rate bounds of parameters: ``{range: [min, max], rate: r | [lo, hi]}`` (issue 12).

A parameter given as ``[min, max]`` may vary arbitrarily fast.  With ``rate: r`` (r ≥ 0)
|dθ/dt| ≤ r; with ``rate: [lo, hi]`` lo ≤ dθ/dt ≤ hi, in the parameter's own units per
second; the range must contain 0 (lo ≤ 0 ≤ hi), or no θ(t) stays in the bounded range
for all time.

On a discrete-time plant (``time: {domain: discrete, sample_time: Ts}``) the bound is per
step: ``rate_per_step: r | [lo, hi]`` bounds θ[k+1] − θ[k] in the parameter's units per
sample, and a per-second ``rate`` is refused with the per-step bound it implies
(|dθ/dt| ≤ r gives |θ[k+1] − θ[k]| ≤ r·Ts). A continuous plant refuses ``rate_per_step``.

The bounds are rounded outward to floats, so the float rate box that lpvtool's
rate-bounded certificates assume contains the declared one.  Errors are located like
every other spec error (the reader's ``error``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from yaml.nodes import MappingNode, Node, SequenceNode

if TYPE_CHECKING:
    import sympy

__all__ = ["parameter_entry"]


def parameter_entry(
    reader: Any,
    node: Node,
    path: str,
    *,
    outward: Callable[[sympy.Expr, int], float],
    sample_time: float | None = None,
) -> tuple[Node, list[Node], tuple[float, float] | None]:
    """A parameter's ``[min, max]`` node, its two items, and its rate bound (None: any).

    ``reader`` is the spec loader's reader (``mapping``, ``sequence``, ``constant_number``,
    ``error``); ``outward`` rounds an exact number to a float in the given direction.
    ``sample_time``: the plant's Ts (None: continuous); on a discrete plant the bound is
    ``rate_per_step`` (per sample) and ``rate`` (per second) is refused.
    """
    if not isinstance(node, MappingNode):
        return node, _range(reader, node, path), None
    entries = reader.mapping(
        node,
        path,
        ("range", "rate", "rate_per_step"),
        ("range",),
        what="[min, max] or {range, rate}"
        if sample_time is None
        else "[min, max] or {range, rate_per_step}",
    )
    bounds = _range(reader, entries["range"], path)
    _check_rate_kind(reader, entries, path, sample_time)
    key = "rate" if sample_time is None else "rate_per_step"
    if key not in entries:
        return entries["range"], bounds, None
    rnode = entries[key]
    rpath = f"{path}.{key}"
    if isinstance(rnode, SequenceNode):
        expected = "a rate bound r or [lo, hi] (2 numbers)"
        lo, hi = reader.number_pair(
            rnode, rpath, what="[lo, hi]", expected=expected, context="rate bounds"
        )
        if not lo <= hi:
            written = [item.value for item in rnode.value]
            raise reader.error(
                f"expected lo ≤ hi, found lo = {written[0]} and hi = {written[1]}",
                rpath,
                rnode,
            )
        if not (lo <= 0 and hi >= 0):
            written = [item.value for item in rnode.value]
            raise reader.error(
                f"expected lo ≤ 0 ≤ hi, found lo = {written[0]} and hi = {written[1]}: a rate "
                "range without 0 drives every θ(t) out of the bounded range [min, max] in "
                "finite time, and excludes θ frozen (dθ/dt = 0), so the rate-bounded results "
                "would hold for no trajectory",
                rpath,
                rnode,
            )
    else:
        r = reader.constant_number(rnode, rpath, "a rate bound")
        if not r >= 0:
            name = path.split(".")[-1]
            bound = f"|d{name}/dt| ≤ r" if sample_time is None else f"|{name}[k+1] − {name}[k]| ≤ r"
            raise reader.error(
                f"expected a rate bound r ≥ 0 ({bound}), found {rnode.value}; "
                "give [lo, hi] for a one-sided bound",
                rpath,
                rnode,
            )
        lo, hi = -r, r
    return entries["range"], bounds, (outward(lo, -1), outward(hi, +1))


def _check_rate_kind(
    reader: Any, entries: dict[str, Node], path: str, sample_time: float | None
) -> None:
    """Refuse a per-step bound on a continuous plant, and a per-second one on a discrete one."""
    name = path.split(".")[-1]
    if sample_time is None and "rate_per_step" in entries:
        raise reader.error(
            "rate_per_step bounds θ[k+1] − θ[k] of a discrete-time plant (time: {domain: "
            "discrete, sample_time: Ts}); this plant is continuous-time: give rate: r in "
            f"units of {name} per second",
            f"{path}.rate_per_step",
            entries["rate_per_step"],
        )
    if sample_time is None or "rate" not in entries:
        return
    rnode = entries["rate"]
    rpath = f"{path}.rate"
    if isinstance(rnode, SequenceNode) and len(rnode.value) == 2:
        lo, hi = (
            float(reader.constant_number(x, f"{rpath}[{i}]", "rate bounds"))
            for i, x in enumerate(rnode.value)
        )
        per_step = f"rate_per_step: [{lo * sample_time:.6g}, {hi * sample_time:.6g}]"
        given = f"[{lo:g}, {hi:g}] per second"
    elif isinstance(rnode, SequenceNode):
        per_step, given = "rate_per_step: [lo·Ts, hi·Ts]", "a per-second range"
    else:
        r = float(reader.constant_number(rnode, rpath, "a rate bound"))
        per_step = f"rate_per_step: {r * sample_time:.6g}"
        given = f"{r:g} per second"
    raise reader.error(
        f"a rate per second on a discrete-time plant (Ts = {sample_time:g} s): its bounds "
        f"are per step, |{name}[k+1] − {name}[k]| ≤ r in units of {name} per sample. "
        f"The rate {given} gives r·Ts per step: {per_step}",
        rpath,
        rnode,
    )


def _range(reader: Any, node: Node, path: str) -> list[Node]:
    return list(reader.pair(node, path, what="[min, max]", expected="[min, max] (2 numbers)"))
