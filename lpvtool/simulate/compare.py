"""Which runs one figure overlays, and what the paper calls each controller.

The paper compares controllers on one scenario: Figs. 5–7 the LPV control with α of
eq. (8) against the proposed LPV control (α of Proposition 3.3); Figs. 9–11 LPV
control 1 (eq. 33), LPV control 2 (Fig. 8, eq. 34) and the proposed LPV control
(LPV control 1 with the estimated α). Scenarios that share the initial state, θ(t),
the reference, t_final and the plant are such a comparison: :func:`overlays` groups
their runs, and the plots draw each group as one figure.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from lpvtool.simulate.results import SimulationResult, Trajectory

__all__ = ["Overlay", "overlays", "paper_label"]

_PAPER_NAMES = {
    ("regulation", "measured"): "LPV control",
    ("regulation", "estimated"): "proposed LPV control",
    ("tracking1", "measured"): "LPV control 1",
    ("tracking1", "estimated"): "proposed LPV control",
    ("tracking2", "measured"): "LPV control 2",
    ("tracking3", "measured"): "LPV control 3",
}
_ALPHA = {"measured": "α of eq. (8)", "estimated": "α of eq. (28)", "nearest": "eq. (29)"}


def paper_label(controller: str, run: Trajectory) -> str:
    """``LPV control 1 (tracking1, α of eq. (8))``: the paper's name, then lpvtool's."""
    detail = f"{controller}, {_ALPHA[run.scheduling]}"
    name = _PAPER_NAMES.get((controller, run.scheduling))
    return f"{name} ({detail})" if name else detail


@dataclass(frozen=True)
class Overlay:
    """Runs of several scenarios that share x0, θ(t), the reference, t_final and plant.

    Attributes
    ----------
    scenarios
        The scenario names, in run order.
    members
        (index into the results, index into that result's runs), one per curve.
    labels
        The legend label of each member (:func:`paper_label`).
    """

    scenarios: tuple[str, ...]
    members: tuple[tuple[int, int], ...]
    labels: tuple[str, ...]

    @property
    def name(self) -> str:
        """``overlay_tracking1_tracking2``: the file-name part of the figure."""
        return "overlay_" + "_".join(self.scenarios)

    def as_dict(self, results: Sequence[SimulationResult]) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "scenarios": list(self.scenarios),
            "shared": "x0, parameter signals, reference, t_final, plant",
            "runs": [
                {
                    "scenario": results[i].scenario.name,
                    "scheduling": results[i].runs[k].scheduling,
                    "label": label,
                }
                for (i, k), label in zip(self.members, self.labels, strict=True)
            ],
        }


def _key(result: SimulationResult) -> tuple[Any, ...]:
    sc = result.scenario
    return (
        tuple(sc.x0.tolist()),
        tuple(zip(sc.signals.names, sc.signals.texts, strict=True)),
        None if sc.x_d is None else tuple(sc.x_d.tolist()),
        sc.t_final,
        sc.plant,
        None if sc.w is None else sc.w.texts,  # another disturbance is another experiment
    )


def overlays(results: Sequence[SimulationResult]) -> tuple[Overlay, ...]:
    """Groups of two or more scenarios that the paper would draw in one figure."""
    groups: dict[tuple[Any, ...], list[int]] = {}
    for i, result in enumerate(results):
        groups.setdefault(_key(result), []).append(i)
    out = []
    for indices in groups.values():
        if len(indices) < 2:
            continue
        members = [(i, k) for i in indices for k in range(len(results[i].runs))]
        labels = [
            paper_label(results[i].scenario.controller, results[i].runs[k]) for i, k in members
        ]
        out.append(
            Overlay(
                scenarios=tuple(results[i].scenario.name for i in indices),
                members=tuple(members),
                labels=tuple(labels),
            )
        )
    return tuple(out)
