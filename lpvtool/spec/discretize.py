"""``discretize:`` of a spec: turn a continuous plant into a discrete one (zero-order hold).

``discretize: {sample_time: Ts, method: zoh, degree: d, cells: k, max_remainder: r}``
asks for the zoh discretisation of :mod:`lpvtool.plant.discretize` (issue 20). Read by
the spec loader through its reader, so every error is a located
:class:`~lpvtool.errors.SpecError`. A spec whose plant is already discrete (``time:
{domain: discrete}``) cannot be discretised again: :func:`check_discretize_domain` is the
one place that says so.
"""

from __future__ import annotations

import math
from typing import Any

from yaml.nodes import MappingNode, Node, ScalarNode

from lpvtool.spec.expr import did_you_mean
from lpvtool.spec.schema import DISCRETIZE_METHODS, SPEC_SCHEMA
from lpvtool.spec.types import (
    DEFAULT_CELLS,
    DEFAULT_MAX_REMAINDER,
    DISCRETIZE_MAX_CELLS,
    DISCRETIZE_MAX_DEGREE,
    DiscretizeSpec,
)

__all__ = ["DISCRETIZE_KEYS", "check_discretize_domain", "read_discretize"]

DISCRETIZE_KEYS: tuple[str, ...] = tuple(SPEC_SCHEMA["properties"]["discretize"]["properties"])
_TAG = "tag:yaml.org,2002:"


def read_discretize(reader: Any, node: Node, time_node: Node | None = None) -> DiscretizeSpec:
    """Read ``discretize:`` with the loader's ``reader``; ``time_node`` is ``time:``, if any."""
    entries = reader.mapping(
        node, "discretize", DISCRETIZE_KEYS, ("sample_time",), what="a mapping with sample_time"
    )
    check_discretize_domain(reader, node, time_node)
    reader.at(node, "discretize")  # a too-large remainder is reported here, after the load
    ts_node = entries["sample_time"]
    reader.at(ts_node, "discretize.sample_time")
    Ts = reader.real(ts_node, "discretize.sample_time", "sample time")
    if not (math.isfinite(Ts) and Ts > 0):
        raise reader.error(
            f"expected a sample time Ts > 0 in seconds, found {ts_node.value}",
            "discretize.sample_time",
            ts_node,
        )
    if "method" in entries:
        mnode = entries["method"]
        text = str(mnode.value) if isinstance(mnode, ScalarNode) else ""
        if mnode.tag != _TAG + "str" or text not in DISCRETIZE_METHODS:
            hint = did_you_mean(text, DISCRETIZE_METHODS) if text else ""
            raise reader.error(
                f"expected the method {', '.join(DISCRETIZE_METHODS)} (zero-order hold), "
                f"found {mnode.value if isinstance(mnode, ScalarNode) else 'a collection'}{hint}",
                "discretize.method",
                mnode,
            )
    degree = _integer(
        reader, entries.get("degree"), "discretize.degree", 1, DISCRETIZE_MAX_DEGREE, 2
    )
    cells = _integer(
        reader, entries.get("cells"), "discretize.cells", 1, DISCRETIZE_MAX_CELLS, DEFAULT_CELLS
    )
    limit = DEFAULT_MAX_REMAINDER
    if "max_remainder" in entries:
        rnode = entries["max_remainder"]
        limit = reader.real(rnode, "discretize.max_remainder", "remainder limit")
        if not (math.isfinite(limit) and limit > 0):
            raise reader.error(
                f"expected a remainder limit > 0, found {rnode.value}",
                "discretize.max_remainder",
                rnode,
            )
    return DiscretizeSpec(
        sample_time=Ts, method="zoh", degree=degree, cells=cells, max_remainder=limit
    )


def check_discretize_domain(reader: Any, node: Node, time_node: Node | None) -> None:
    """A located error when ``time:`` declares a discrete plant: it is discrete already."""
    if not isinstance(time_node, MappingNode):
        return
    for key, value in time_node.value:
        if isinstance(key, ScalarNode) and key.value == "domain":
            if isinstance(value, ScalarNode) and value.value == "discrete":
                raise reader.error(
                    "discretize turns a continuous plant into a discrete one, but time: "
                    "declares this plant discrete already; drop discretize, or declare "
                    "the plant continuous",
                    "discretize",
                    node,
                )


def _integer(reader: Any, node: Node | None, path: str, lo: int, hi: int, default: int) -> int:
    if node is None:
        return default
    if not (isinstance(node, ScalarNode) and node.tag == _TAG + "int"):
        raise reader.error(
            f"expected an integer from {lo} to {hi}, found {node.value!r}", path, node
        )
    value = int(reader.constructor.construct_object(node))
    if not lo <= value <= hi:
        raise reader.error(f"expected an integer from {lo} to {hi}, found {value}", path, node)
    return value
