"""Frozen refutations on a model with a remainder are proven for the true plant.

The frozen closed-loop enclosures at one θ (``frozen_closed_loop_enclosure``) of a
zoh-discretised model hold its polynomial's values widened by the remainder, so that a
proven instability or ℓ2 lower bound holds for every plant the remainder allows.
"""

import dataclasses

import numpy as np

from lpvtool.analysis.grid import frozen_closed_loop_enclosure
from lpvtool.numerics.intervals import mid_rad
from lpvtool.plant.discretize import discretize_zoh
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec


def test_the_frozen_enclosure_is_widened_by_the_remainder() -> None:
    plant = build_model(load_spec("specs/mass_spring.yaml"))
    model = discretize_zoh(plant, 0.5, degree=1).model  # degree 1: a visible remainder
    assert model.remainder is not None
    bound = model.remainder.bound("A", (2, 2))
    assert np.max(bound) > 1e-6
    bare = dataclasses.replace(model, remainder=None, _compiled={}, _enclosures={})
    K = np.zeros((model.polytope.n_vertices, 1, 2))
    theta = np.array([2.0])
    _, wide = mid_rad(frozen_closed_loop_enclosure(model, theta, K, controller=model.polytope)["A"])
    _, tight = mid_rad(frozen_closed_loop_enclosure(bare, theta, K, controller=model.polytope)["A"])
    assert np.all(wide >= tight + bound * (1 - 1e-12))
