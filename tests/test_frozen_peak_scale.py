"""The frozen peak never builds a tensor grid above the grid's cap (11^10 points: 193 GiB)."""

from __future__ import annotations

import numpy as np

from lpvtool.design import design_at_vertices
from lpvtool.lmi.frozen_peak import frozen_peak
from lpvtool.model import build_model
from lpvtool.polytope import GRID_POINT_CAP, box_points
from lpvtool.spec import parse_spec

NAMES = [f"p{k}" for k in range(10)]
PARAMS = "\n".join(f"  {n}: [0, 1]" for n in NAMES)
TEN = f"""
name: ten
parameters:
{PARAMS}
states: [x1, x2]
inputs: [u]
model:
  A: [[0, 1], ["-1 - {" - ".join(NAMES)}/10", "-1"]]
  B: [[0], [1]]
  Bw: [[0], [1]]
  C: [[1, 0]]
design: {{method: lqr}}
"""


def _ten():
    spec = parse_spec(TEN)
    model = build_model(spec)
    return model, design_at_vertices(model, spec.design).K


def test_frozen_peak_from_given_points_with_ten_parameters():
    model, K = _ten()
    peak = frozen_peak(model, K, per_axis=11, starts=1, points=np.full((1, 10), 0.5))
    assert peak.stable and peak.lower > 0


def test_box_points_sample_above_the_cap_and_keep_the_tensor_grid_below():
    model, _ = _ten()
    th, sample = box_points(model.polytope, 11)
    assert sample is not None and th.shape[0] == sum(sample) <= GRID_POINT_CAP + 1024 + 10 * 512
    th2, sample2 = box_points(model.polytope, 2)
    assert sample2 is None and th2.shape == (1024, 10)
