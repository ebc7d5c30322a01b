"""The ``design:`` block of ``method: synthesis`` (objective, gamma, max_gain, region, R, x0).

Read with the loader's own located errors: ``reader`` is the loader's node reader
(:mod:`lpvtool.spec.load`), passed in so that every message carries file, key path,
line and column.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any, Literal, cast

from yaml.nodes import MappingNode, Node, ScalarNode

from lpvtool.spec.expr import did_you_mean
from lpvtool.spec.schema import SPEC_SCHEMA, SYNTHESIS_OBJECTIVES
from lpvtool.spec.types import DesignSpec, RegionSpec, SynthesisSpec

__all__ = ["SYNTHESIS_KEYS", "read_actuator_region", "read_synthesis_design"]

#: The design keys ``method: synthesis`` accepts.
SYNTHESIS_KEYS: tuple[str, ...] = (
    "method",
    "objective",
    "gamma",
    "max_gain",
    "region",
    "R",
    "x0",
    "initial_states",
)
_REGION_KEYS: tuple[str, ...] = tuple(
    SPEC_SCHEMA["properties"]["design"]["properties"]["region"]["properties"]
)
#: Who uses the keys that synthesis does not.
_OTHER_USERS = {"Q": "lqr", "poles": "place", "gains": "gains"}


def _shown(node: Node) -> str:
    return repr(str(node.value)) if isinstance(node, ScalarNode) else f"a {type(node).__name__}"


def _positive(
    reader: Any, node: Node, path: str, what: str, *, zero: bool = False, below: float = math.inf
) -> float:
    """A real number > 0 (≥ 0 with ``zero``) and < ``below``."""
    value = float(reader.real(node, path, what))
    if not ((value >= 0 if zero else value > 0) and value < below):
        bound = ("≥ 0" if zero else "> 0") + (f" and < {below:g}" if below < math.inf else "")
        raise reader.error(f"expected {what} {bound}, found {_shown(node)}", path, node)
    return value


def _initial_state(reader: Any, node: Node, n: int) -> tuple[float, ...]:
    items = reader.sequence(node, "design.x0", what=f"a list of {n} numbers (the initial state)")
    if len(items) != n:
        raise reader.error(
            f"expected {n} numbers (one per state), found {len(items)}", "design.x0", node
        )
    x0 = tuple(
        float(reader.real(item, f"design.x0[{i}]", "a number")) for i, item in enumerate(items)
    )
    if not all(math.isfinite(v) for v in x0) or not any(x0):
        raise reader.error("expected a finite, nonzero initial state", "design.x0", node)
    return x0


def read_synthesis_design(
    reader: Any, entries: Mapping[str, Node], m: int, n: int | None = None
) -> DesignSpec:
    """``design:`` with ``method: synthesis`` → :class:`DesignSpec` with its ``synthesis``."""
    for key, node in entries.items():
        if key not in SYNTHESIS_KEYS:
            raise reader.error(
                f"design.{key} is used only by method '{_OTHER_USERS.get(key, '?')}', but this "
                "spec has method 'synthesis'; remove it or change the method",
                f"design.{key}",
                node,
            )
    objective = "l2_gain"
    if "objective" in entries:
        node = entries["objective"]
        text = str(node.value) if isinstance(node, ScalarNode) else ""
        if text not in SYNTHESIS_OBJECTIVES:
            raise reader.error(
                f"unknown synthesis objective {_shown(node)}"
                f"{did_you_mean(text, SYNTHESIS_OBJECTIVES)} "
                f"(expected one of {', '.join(SYNTHESIS_OBJECTIVES)})",
                "design.objective",
                node,
            )
        objective = text
    gamma = max_gain = None
    if "gamma" in entries:
        gamma = _positive(reader, entries["gamma"], "design.gamma", "γ")
    if "max_gain" in entries:
        max_gain = _positive(reader, entries["max_gain"], "design.max_gain", "the gain bound κ")
    region = RegionSpec()
    if "region" in entries:
        r = reader.mapping(entries["region"], "design.region", _REGION_KEYS, what="a mapping")
        bounds = {
            "decay": ("the decay rate", True, math.inf),
            "damping": ("the damping ratio", False, 1.0),
            "max_speed": ("the pole speed", False, math.inf),
        }
        values = {
            key: _positive(reader, r[key], f"design.region.{key}", what, zero=zero, below=below)
            for key, (what, zero, below) in bounds.items()
            if key in r
        }
        if "center" in r:
            if "max_speed" not in r:
                raise reader.error(
                    "design.region.center needs design.region.max_speed (the disk's radius)",
                    "design.region.center",
                    r["center"],
                )
            values["center"] = float(reader.real(r["center"], "design.region.center", "a number"))
        region = RegionSpec(**values)
    R = None
    if "R" in entries:
        R = reader.weight(entries["R"], "design.R", m, definite=True, label="R", unit="input")
    x0 = None
    if "x0" in entries:
        if objective != "lq_cost":
            raise reader.error(
                f"design.x0 is used only by objective 'lq_cost', but this spec has objective "
                f"'{objective}'; remove it or set objective: lq_cost",
                "design.x0",
                entries["x0"],
            )
        if n is None:
            raise reader.error("design.x0 needs the states to be declared", "design.x0")
        x0 = _initial_state(reader, entries["x0"], n)
    if "initial_states" in entries:
        node = entries["initial_states"]
        if objective != "actuator_region":
            raise reader.error(
                f"design.initial_states is used only by objective 'actuator_region', but this "
                f"spec has objective '{objective}'; remove it or set objective: actuator_region",
                "design.initial_states",
                node,
            )
        if not (isinstance(node, MappingNode) or str(node.value) == "scenarios"):
            raise reader.error(
                f"expected 'scenarios' or a box of states {{state: [lo, hi], ...}}, found "
                f"{_shown(node)}",
                "design.initial_states",
                node,
            )
    literal = cast(Literal["l2_gain", "lq_cost", "decay", "feasible", "actuator_region"], objective)
    synthesis = SynthesisSpec(
        objective=literal, gamma=gamma, max_gain=max_gain, region=region, x0=x0
    )
    return DesignSpec(method="synthesis", R=R, synthesis=synthesis)


def read_actuator_region(
    reader: Any,
    top: Mapping[str, Node],
    design: DesignSpec,
    states: tuple[str, ...],
    has_scenarios: bool,
) -> DesignSpec:
    """``objective: actuator_region``: its ``input_bounds`` and ``initial_states``, located.

    Read after ``input_bounds`` and ``simulations:`` (``reader.input_bounds``); any other
    design is returned as it is.
    """
    syn = design.synthesis
    if syn is None or syn.objective != "actuator_region":
        return design
    entries = {k: v for k, (_, v) in reader.any_mapping(top["design"], "design").items()}
    where = entries.get("objective")
    if reader.input_bounds is None:
        raise reader.error(
            "objective 'actuator_region' asks for gains whose region under the actuator "
            "limits contains the initial states, but the spec declares no input_bounds; "
            "add input_bounds: {input: [lo, hi]} (docs/spec.md)",
            "design.objective",
            where,
        )
    lo, hi = reader.input_bounds
    if all(not (math.isfinite(a) or math.isfinite(b)) for a, b in zip(lo, hi, strict=True)):
        raise reader.error(
            "objective 'actuator_region': every input_bounds side is open (null), so no "
            "input is limited and there is no region to synthesise for",
            "input_bounds",
            top.get("input_bounds"),
        )
    node = entries.get("initial_states")
    if node is None or not isinstance(node, MappingNode):
        if not has_scenarios:
            raise reader.error(
                "objective 'actuator_region' with initial_states: scenarios (the default) "
                "needs scenarios under simulations: whose x0 the region must contain; add "
                "them, or give a box: initial_states: {state: [lo, hi], ...}",
                "design.initial_states" if node is not None else "design.objective",
                node if node is not None else where,
            )
        return design
    box = reader.mapping(node, "design.initial_states", states, states, what="a box of states")
    lower, upper = [], []
    for name in states:
        path = f"design.initial_states.{name}"
        pair = reader.sequence(box[name], path, what="[lo, hi]")
        if len(pair) != 2:
            raise reader.error(f"expected [lo, hi], found {len(pair)} numbers", path, box[name])
        a, b = (float(reader.real(v, f"{path}[{i}]", "a number")) for i, v in enumerate(pair))
        if not (math.isfinite(a) and math.isfinite(b) and a <= b):
            raise reader.error(f"expected finite lo ≤ hi, found [{a:g}, {b:g}]", path, box[name])
        lower.append(a)
        upper.append(b)
    if not any(lower) and not any(upper):
        raise reader.error(
            "the box of initial states is the origin alone: nothing to contain",
            "design.initial_states",
            node,
        )
    starts = (tuple(lower), tuple(upper))
    return replace(design, synthesis=replace(syn, initial_states=starts))
