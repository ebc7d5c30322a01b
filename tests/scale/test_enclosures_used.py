"""Only the pairs the chosen conditions use are enclosed (170-bit intervals are costly)."""

from __future__ import annotations

import pytest

import lpvtool.analysis.run as run_module
from lpvtool.analysis import CheckOptions, run_check
from lpvtool.design import design_at_vertices
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec


@pytest.mark.parametrize("path", ["specs/buck.yaml", "specs/mass_spring.yaml"])
def test_check_encloses_vertex_pairs_only_for_vertex_and_bernstein_conditions(monkeypatch, path):
    made = []
    real = run_module.closed_loop_enclosures

    def spy(model, K):
        enclosure = real(model, K)
        made.append(enclosure)
        return enclosure

    monkeypatch.setattr(run_module, "closed_loop_enclosures", spy)
    spec = load_spec(path)
    model = build_model(spec)
    result = run_check(model, design_at_vertices(model, spec.design), CheckOptions(grid=0))
    assert {t.conditions for t in result.tests} <= {"vertex", "bernstein"}
    N = model.polytope.n_vertices
    assert made
    for enclosure in made:
        assert enclosure.formed <= {(i, i) for i in range(N)}
