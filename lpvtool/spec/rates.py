"""Rate bounds of parameters: ``{range: [min, max], rate: r | [lo, hi]}`` (issue 12).

A parameter given as ``[min, max]`` may vary arbitrarily fast.  With ``rate: r`` (r ≥ 0)
|dθ/dt| ≤ r; with ``rate: [lo, hi]`` lo ≤ dθ/dt ≤ hi, in the parameter's own units per
second; the range must contain 0 (lo ≤ 0 ≤ hi), or no θ(t) stays in the bounded range
for all time.  The bounds are rounded outward to floats, so the float rate box that
lpvtool's rate-bounded certificates assume contains the declared one.  Errors are
located like every other spec error (the reader's ``error``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from yaml.nodes import MappingNode, Node, SequenceNode

if TYPE_CHECKING:
    import sympy

__all__ = ["parameter_entry"]


def parameter_entry(
    reader: Any, node: Node, path: str, *, outward: Callable[[sympy.Expr, int], float]
) -> tuple[Node, list[Node], tuple[float, float] | None]:
    """A parameter's ``[min, max]`` node, its two items, and its rate bound (None: any).

    ``reader`` is the spec loader's reader (``mapping``, ``sequence``, ``constant_number``,
    ``error``); ``outward`` rounds an exact number to a float in the given direction.
    """
    if not isinstance(node, MappingNode):
        return node, _range(reader, node, path), None
    entries = reader.mapping(
        node, path, ("range", "rate"), ("range",), what="[min, max] or {range, rate}"
    )
    bounds = _range(reader, entries["range"], path)
    if "rate" not in entries:
        return entries["range"], bounds, None
    rnode = entries["rate"]
    rpath = f"{path}.rate"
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
            raise reader.error(
                f"expected a rate bound r ≥ 0 (|d{name}/dt| ≤ r), found {rnode.value}; "
                "give [lo, hi] for a one-sided bound",
                rpath,
                rnode,
            )
        lo, hi = -r, r
    return entries["range"], bounds, (outward(lo, -1), outward(hi, +1))


def _range(reader: Any, node: Node, path: str) -> list[Node]:
    return list(reader.pair(node, path, what="[min, max]", expected="[min, max] (2 numbers)"))
