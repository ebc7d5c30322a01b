"""γ_min refined inside a model's own cells (a zoh discretisation): analysis/refine_cells.py."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from lpvtool.analysis.refine_cells import cell_forms
from lpvtool.design import design_at_vertices
from lpvtool.errors import ModelError
from lpvtool.lmi.relaxations.cells import cells_loop
from lpvtool.lmi.relaxations.subdivide import Cell
from lpvtool.numerics.intervals import mid_rad
from lpvtool.plant.discretize import discretize_zoh
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec

ALL = ("A", "B", "C", "D", "Bw", "Dw")


@pytest.fixture(scope="module")
def zoh_buck():  # type: ignore[no-untyped-def]
    spec = load_spec("specs/buck.yaml")
    zoh = discretize_zoh(build_model(spec), 1e-5, degree=2, cells=2)
    return zoh.model, design_at_vertices(zoh.model, spec.design).K


def _mid(x: object) -> np.ndarray:
    return np.asarray(mid_rad(np.asarray(x, dtype=object))[0], dtype=float)


def test_the_model_cells_as_refinement_cells_are_todays_lmis(zoh_buck) -> None:  # type: ignore[no-untyped-def]
    model, K = zoh_buck
    forms = cell_forms(model, K, ALL)
    elevation = (0, 0)
    today = cells_loop(model, K, ALL, elevation)
    mine = [d for c in forms.start_cells(elevation) for d in forms.loop(c).data]
    assert len(mine) == len(today.data)
    for a, b in zip(mine, today.data, strict=True):
        for f in ("A", "Bw", "C", "Dw"):
            ma, ra = mid_rad(np.asarray(getattr(a, f), dtype=object))
            mb, rb = mid_rad(np.asarray(getattr(b, f), dtype=object))
            assert np.allclose(ma, mb, rtol=0, atol=1e-12) and np.allclose(ra, rb, atol=1e-15)


def test_a_sub_cell_keeps_its_model_cells_corner_and_remainder(zoh_buck) -> None:  # type: ignore[no-untyped-def]
    """Bisected: the lower half's first coefficient is the corner value, as the model
    cell's (de Casteljau is exact); and it is widened by the same remainder."""
    model, K = zoh_buck
    forms = cell_forms(model, K, ALL)
    cell = forms.start_cells((0, 0))[0]
    lo, _ = cell.bisected(1)
    whole, half = forms.loop(cell), forms.loop(lo)
    assert np.allclose(_mid(half.data[0].A), _mid(whole.data[0].A), rtol=1e-12, atol=1e-12)
    r_whole = mid_rad(np.asarray(whole.data[0].A, dtype=object))[1]
    r_half = mid_rad(np.asarray(half.data[0].A, dtype=object))[1]
    assert np.all(r_half >= 0.99 * r_whole)  # the model cell's remainder, not a smaller one


def test_a_cell_across_two_model_cells_is_refused(zoh_buck) -> None:  # type: ignore[no-untyped-def]
    model, K = zoh_buck
    forms = cell_forms(model, K, ALL)
    whole = Cell(((Fraction(0), Fraction(1)), (Fraction(0), Fraction(1))), (0, 0))
    with pytest.raises(ModelError, match="straddles"):
        forms.loop(whole)
