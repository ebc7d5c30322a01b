"""The grid's common Q of (11) (lpvtool.analysis.refine_feasible) is solved once per grid.

A check asks for it once per refined test with the same grid and options; the answer is
the one a fresh solve gives, and other options, or another grid, are solved afresh.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

import lpvtool.analysis.refine_feasible as rf
from lpvtool.analysis.grid import grid_data
from lpvtool.design import design_at_vertices
from lpvtool.lmi import SolverOptions
from lpvtool.lmi.conic.direct import solve_direct
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec


@pytest.fixture(scope="module")
def buck_grid():  # type: ignore[no-untyped-def]
    spec = load_spec("specs/buck.yaml")
    model = build_model(spec)
    K = design_at_vertices(model, spec.design).K
    return model, K


def test_the_same_grid_and_options_are_solved_once(buck_grid, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    model, K = buck_grid
    solved = []
    real = rf._grid_common_q

    def counted(g, options):  # type: ignore[no-untyped-def]
        solved.append(g)
        return real(g, options)

    monkeypatch.setattr(rf, "_grid_common_q", counted)
    monkeypatch.setattr(rf, "_GRID_Q", [])
    g = grid_data(model, K, 5)
    opts = SolverOptions()
    first = rf.grid_common_q(g, opts)
    assert rf.grid_common_q(g, SolverOptions()) is first and len(solved) == 1
    fresh = real(g, opts)
    assert (first.exists, first.message) == (fresh.exists, fresh.message)
    # a direct path that compares equal but is another function is solved afresh
    rf.grid_common_q(g, replace(opts, direct=lambda *a, **k: solve_direct(*a, **k)))
    rf.grid_common_q(g, replace(opts, gamma_margin=2e-7))
    rf.grid_common_q(grid_data(model, K, 5), opts)  # another grid object
    assert len(solved) == 4
