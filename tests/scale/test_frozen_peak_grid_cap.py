"""The frozen peak never builds a tensor grid above the grid's cap (11^10 points: 193 GiB)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lpvtool.analysis.frozen_peak import frozen_peak
from lpvtool.plant.model import build_model
from lpvtool.plant.polytope import GRID_POINT_CAP, box_points
from lpvtool.spec import load_spec

TEN = Path(__file__).parents[1] / "data" / "scale" / "ten_parameters.yaml"


def _ten():
    """The q = 10 plant, and one gain K_i = [1 1] at each of its 1,024 vertices.

    What is at stake is the size of the grid, not the gains: 1,024 LQR designs took 15 s
    of CPU, and K = [1 1] keeps A − BK = [[0, 1], [−2 − Σp, −2]] stable on the box.
    """
    model = build_model(load_spec(TEN))
    return model, np.tile(np.array([[1.0, 1.0]]), (model.polytope.n_vertices, 1, 1))


def test_frozen_peak_from_given_points_with_ten_parameters():
    model, K = _ten()
    peak = frozen_peak(model, K, per_axis=11, starts=1, points=np.full((1, 10), 0.5))
    assert peak.stable and peak.lower > 0


def test_box_points_sample_above_the_cap_and_keep_the_tensor_grid_below():
    polytope = build_model(load_spec(TEN)).polytope
    th, sample = box_points(polytope, 11)
    assert sample is not None and th.shape[0] == sum(sample) <= GRID_POINT_CAP + 1024 + 10 * 512
    th2, sample2 = box_points(polytope, 2)
    assert sample2 is None and th2.shape == (1024, 10)
