"""Frozen-θ refutations of ``check``: the grid's worst points re-evaluated on interval enclosures.

A refutation disproves the property itself, not only the chosen LMI conditions: a frozen θ
whose closed loop is proven unstable (Re λ > 0 in continuous time, |λ| > 1 in discrete time:
:func:`lpvtool.analysis.grid.refute_frozen_stability`), or a proven lower bound on the frozen
‖G‖ at the H∞ peak (on the imaginary axis, or on the unit circle:
:func:`lpvtool.analysis.grid.frozen_hinf_lower_bound`) above the γ asked for. θ frozen is an
admissible trajectory in both domains, so either rules out every certificate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lpvtool.analysis.grid import (
    FrozenAnalysis,
    FrozenHinf,
    FrozenRefutation,
    frozen_hinf_lower_bound,
    refute_frozen_stability,
)
from lpvtool.analysis.results import CheckOptions, TruePlant
from lpvtool.analysis.witness import Witnesses, schedule_expressions
from lpvtool.plant.model import LPVModel, admissible_point

__all__ = ["Refutations", "find_refutations"]


@dataclass(frozen=True)
class Refutations:
    """Proofs that a property itself fails (not only the chosen conditions).

    ``frozen``: the frozen closed loop at the worst grid point, re-evaluated on
    interval enclosures; ``hinf_lower``: a rigorous lower bound on ‖G(jω)‖ at the
    frozen H∞ peak, by interval arithmetic, when the grid's norm exceeds γ.
    """

    frozen: FrozenRefutation | None = None
    hinf_at: dict[str, float] | None = None
    hinf_lower: float | None = None
    hinf_omega: float | None = None
    #: The plant's Ts for a discrete plant (the bound is ‖G(z)‖ at z = e^{jωTs}); None: jω.
    sample_time: float | None = None
    witnesses: Witnesses | None = None  # the witnesses of refutations (analysis/witness.py)

    def norm_text(self) -> str:
        """``‖G(jω)‖``, or ``‖G(e^{jωTs})‖`` for a discrete plant, in messages."""
        return "‖G(jω)‖" if self.sample_time is None else "‖G(e^{jωTs})‖"

    def hinf_refutes(self, gamma: float) -> bool:
        """Whether the rigorous lower bound on ‖G(jω)‖ exceeds γ."""
        return self.hinf_lower is not None and self.hinf_lower > gamma


def find_refutations(
    model: LPVModel,
    K: np.ndarray,
    options: CheckOptions,
    truth: TruePlant | None,
    frozen: FrozenAnalysis,
    hinf: FrozenHinf | None,
) -> Refutations:
    """Re-evaluate the grid's worst points on interval enclosures, where they may refute.

    Each point is first moved into the declared box (:func:`lpvtool.plant.model.admissible_point`):
    the grid's vertices lie on the outward-rounded bounds, up to an ulp outside it, where
    the plant need not be what any trajectory meets. The frozen H∞ peak is always
    re-evaluated, so that the lower bound every report shows is a proven one.
    """
    plant = truth.model if truth is not None else model
    schedule = schedule_expressions(truth.model, truth.covering) if truth is not None else None
    kw = dict(controller=model.polytope, schedule=schedule)

    def witness(at: dict[str, float]) -> np.ndarray | None:
        return admissible_point(plant, np.array([at[n] for n in plant.parameter_names]))

    frozen_ref = None
    point = witness(frozen.at) if frozen.unstable else None
    if point is not None:
        frozen_ref = refute_frozen_stability(plant, point, K, **kw)  # type: ignore[arg-type]
    point = witness(hinf.at) if hinf is not None and np.isfinite(hinf.lower) else None
    if hinf is None or point is None or not hinf.lower > 0:
        return Refutations(frozen_ref)
    lower = frozen_hinf_lower_bound(plant, point, hinf.peak_frequency, K, **kw)  # type: ignore[arg-type]
    at = {n: float(v) for n, v in zip(plant.parameter_names, point, strict=True)}
    return Refutations(frozen_ref, at, lower, hinf.peak_frequency, plant.domain.sample_time)
