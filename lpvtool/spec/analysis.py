"""``analysis:`` of a spec: γ, Π, the LMI conditions, the Bernstein elevation, the tolerance.

Read by the spec loader (:mod:`lpvtool.spec.load`) through its reader, so every error
is a located :class:`~lpvtool.errors.SpecError` like the rest of the spec.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from lpvtool.spec.expr import did_you_mean
from lpvtool.spec.schema import SPEC_SCHEMA
from lpvtool.spec.types import CONDITION_REQUESTS, AnalysisSpec, ConditionRequest

__all__ = ["ANALYSIS_KEYS", "MAX_ELEVATION", "read_analysis"]

ANALYSIS_KEYS: tuple[str, ...] = tuple(SPEC_SCHEMA["properties"]["analysis"]["properties"])
#: Largest degree elevation a spec may ask for (Π (3 + k) LMIs per test).
MAX_ELEVATION = 200
_TAG = "tag:yaml.org,2002:"


def _found(node: Node) -> str:
    if isinstance(node, MappingNode):
        return "a mapping"
    if isinstance(node, SequenceNode):
        return "a list"
    return repr(str(node.value))


def read_analysis(reader: Any, node: Node, n: int, coordinates: Sequence[str]) -> AnalysisSpec:
    """Read ``analysis:`` with the loader's ``reader`` (n states; the LMIs' parameters).

    ``coordinates`` are the names ``elevate: {name: k}`` may use: the parameters and the
    scheduling variables.
    """
    entries = reader.mapping(node, "analysis", ANALYSIS_KEYS, what="a mapping")
    gamma = None
    if "gamma" in entries:
        gamma = reader.real(entries["gamma"], "analysis.gamma", "gamma")
        if gamma <= 0:
            raise reader.error(
                f"expected γ > 0, found {entries['gamma'].value}",
                "analysis.gamma",
                entries["gamma"],
            )
    Pi = None
    if "Pi" in entries:
        Pi = reader.weight(entries["Pi"], "analysis.Pi", n, definite=True, label="Pi", unit="state")
    conditions: ConditionRequest = "auto"
    if "conditions" in entries:
        cnode = entries["conditions"]
        text = str(cnode.value) if isinstance(cnode, ScalarNode) else ""
        if cnode.tag != _TAG + "str" or text not in CONDITION_REQUESTS:
            hint = did_you_mean(text, CONDITION_REQUESTS) if cnode.tag == _TAG + "str" else ""
            raise reader.error(
                f"expected one of {', '.join(CONDITION_REQUESTS)}, found {_found(cnode)}{hint}",
                "analysis.conditions",
                cnode,
            )
        conditions = cast(ConditionRequest, text)
    elevate: int | dict[str, int] = 0
    if "elevate" in entries:
        enode = entries["elevate"]
        if isinstance(enode, MappingNode):
            elevate = {
                key: _elevation(reader, value, f"analysis.elevate.{key}")
                for key, value in reader.mapping(enode, "analysis.elevate", coordinates).items()
            }
        else:
            elevate = _elevation(reader, enode, "analysis.elevate")
    tolerance = None
    if "tolerance" in entries:
        tnode = entries["tolerance"]
        tolerance = reader.real(tnode, "analysis.tolerance", "tolerance")
        if not tolerance >= 0:
            raise reader.error(
                f"expected a tolerance ≥ 0 (proven / floor ≤ 1 + tolerance), found {tnode.value}",
                "analysis.tolerance",
                tnode,
            )
    return AnalysisSpec(
        gamma=gamma, Pi=Pi, conditions=conditions, elevate=elevate, tolerance=tolerance
    )


def _elevation(reader: Any, node: Node, path: str) -> int:
    """A degree elevation: an integer from 0 to MAX_ELEVATION."""
    if not (isinstance(node, ScalarNode) and node.tag == _TAG + "int"):
        raise reader.error(
            f"expected an integer ≥ 0 (a degree elevation), found {_found(node)}", path, node
        )
    value = int(reader.constructor.construct_object(node))
    if not 0 <= value <= MAX_ELEVATION:
        raise reader.error(
            f"expected an elevation from 0 to {MAX_ELEVATION}, found {value}", path, node
        )
    return value
