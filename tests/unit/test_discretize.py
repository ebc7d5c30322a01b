"""The zoh discretisation (issue 20): the remainder (Z1) really encloses exp(M(θ)).

A_d = exp(A Ts) and [B_d B_w,d] = ∫₀^Ts exp(A s) ds [B B_w] are compared, at random θ
and at the vertices of the box and of every cell, with scipy's expm of the augmented
matrix Ts [[A, B, B_w], [0, 0, 0]] (Van Loan) and with arb's enclosure of the same
exponential: the difference from the model must lie within ``model.remainder``.
"""

from __future__ import annotations

from dataclasses import replace
from fractions import Fraction
from pathlib import Path

import flint
import numpy as np
import pytest
import scipy.linalg

from lpvtool.errors import ModelError
from lpvtool.plant.discretize import ZohDiscretisation, discretize_zoh
from lpvtool.plant.model import LPVModel, build_model
from lpvtool.spec import load_spec
from lpvtool.spec.load import parse_spec

SPECS = Path(__file__).resolve().parents[2] / "specs"

MASS_SPRING = """\
name: ms
constants: {m: 2, b: 0.5}
parameters:
  theta: [1, 3]
states: [z, z_dot]
inputs: [u]
model:
  A: [[0, 1], ["-theta/m", "-b/m"]]
  B: [[0], ["1/m"]]
design:
  method: place
  poles: [-1, -1]
"""


def _model(text: str) -> LPVModel:
    return build_model(parse_spec(text))


def _true_blocks(plant: LPVModel, theta: np.ndarray, Ts: float) -> dict[str, np.ndarray]:
    """A_d, B_d, B_w,d at θ by scipy's expm of the augmented matrix."""
    A, B, Bw = (plant.evaluate(k, theta) for k in ("A", "B", "Bw"))
    n, m, nw = A.shape[0], B.shape[1], Bw.shape[1]
    M = np.zeros((n + m + nw, n + m + nw))
    M[:n, :n], M[:n, n : n + m], M[:n, n + m :] = A, B, Bw
    E = scipy.linalg.expm(M * Ts)
    return {"A": E[:n, :n], "B": E[:n, n : n + m], "Bw": E[:n, n + m :]}


def _points(model: LPVModel, count: int, seed: int) -> np.ndarray:
    p = model.polytope
    rng = np.random.default_rng(seed)
    inner = p.lower + (p.upper - p.lower) * rng.random((count, len(p.names)))
    return np.vstack([inner, p.vertices])


def _worst_ratio(plant: LPVModel, models: tuple[LPVModel, ...], Ts: float, count: int) -> float:
    """max over points and entries of |true − model| / (bound + float noise), ≤ 1."""
    worst = 0.0
    for k, model in enumerate(models):
        assert model.remainder is not None
        for theta in _points(model, count, seed=k):
            truth = _true_blocks(plant, theta, Ts)
            for name, value in truth.items():
                bound = model.remainder.bound(name, value.shape)
                error = np.abs(model.evaluate(name, theta) - value)
                # float64 expm is itself accurate to a few ulps of the norm: allow that
                slack = 1e-13 * max(1.0, float(np.max(np.abs(value))))
                assert np.all(error <= bound + slack), (name, theta, error, bound)
                worst = max(worst, float(np.max(error / (bound + slack))))
    return worst


@pytest.fixture(scope="module")
def buck_small() -> tuple[LPVModel, ZohDiscretisation]:
    plant = build_model(load_spec(SPECS / "buck.yaml"))
    return plant, discretize_zoh(plant, 1e-5, degree=2, cells=4)


def test_the_buck_remainder_encloses_scipy_on_the_box_and_on_every_cell(
    buck_small: tuple[LPVModel, ZohDiscretisation],
) -> None:
    plant, zoh = buck_small
    assert zoh.model.domain.sample_time == 1e-5 and not zoh.model.domain.is_continuous
    assert len(zoh.cells) == 4 and len(zoh.cell_models()) == 4
    ratio = _worst_ratio(plant, (zoh.model, *zoh.cell_models()), 1e-5, count=25)
    assert 0 < ratio < 1


def test_the_cells_cover_the_box(buck_small: tuple[LPVModel, ZohDiscretisation]) -> None:
    plant, zoh = buck_small
    lo, hi = plant.polytope.lower, plant.polytope.upper
    volume = sum(float(np.prod(c.upper - c.lower)) for c in zoh.cells)
    assert volume == pytest.approx(float(np.prod(hi - lo)), rel=1e-12)
    for c in zoh.cells:
        assert np.all(c.lower >= lo) and np.all(c.upper <= hi)


def test_an_arb_enclosure_at_a_point_lies_within_the_remainder(
    buck_small: tuple[LPVModel, ZohDiscretisation],
) -> None:
    """The same check in ball arithmetic: |P(θ) − exp(M(θ))| ≤ bound, θ exact binary."""
    plant, zoh = buck_small
    model = zoh.cell_models()[0]
    assert plant.exact is not None and model.exact is not None and model.remainder is not None
    Ts = Fraction(1e-5)
    n, N = 2, 4
    for theta in _points(model, 5, seed=7):
        point = dict(zip(plant.parameter_names, (float(t) for t in theta), strict=True))
        with flint.ctx.workprec(200):
            M = flint.arb_mat(N, N)
            for name, offset, width in (("A", 0, 2), ("B", 2, 1), ("Bw", 3, 1)):
                for r in range(n):
                    for c in range(width):
                        entry = plant.exact[name][r * width + c].enclose(point)
                        M[r, offset + c] = entry * flint.arb(Ts.numerator) / Ts.denominator
            E = M.exp()
            for name, offset, width in (("A", 0, 2), ("B", 2, 1), ("Bw", 3, 1)):
                bound = model.remainder.bound(name, (n, width))
                for r in range(n):
                    for c in range(width):
                        gap = model.exact[name][r * width + c].enclose(point) - E[r, offset + c]
                        assert gap.abs_upper() <= flint.arb(float(bound[r, c]))


def test_the_remainder_shrinks_as_ts_falls_and_as_degree_and_cells_grow() -> None:
    plant = _model(MASS_SPRING)

    def largest(Ts: float, degree: int, cells: int) -> float:
        rem = discretize_zoh(plant, Ts, degree=degree, cells=cells).model.remainder
        assert rem is not None
        return max(float(np.max(b)) for b in rem.bounds.values())

    by_ts = [largest(Ts, 1, 1) for Ts in (0.1, 0.01, 0.001)]
    assert by_ts[0] > by_ts[1] > by_ts[2] > 0
    by_degree = [largest(0.1, d, 1) for d in (1, 2, 3)]
    assert by_degree[0] > by_degree[1] > by_degree[2]
    zoh = [discretize_zoh(plant, 0.1, degree=1, cells=k) for k in (1, 2, 4)]
    by_cells = [z.cell_bound_max()["A"] for z in zoh]
    assert by_cells[0] > by_cells[1] > by_cells[2]


def test_the_mass_spring_remainder_encloses_scipy() -> None:
    plant = _model(MASS_SPRING)
    for degree, cells in ((1, 1), (3, 1), (2, 3)):
        zoh = discretize_zoh(plant, 0.05, degree=degree, cells=cells)
        ratio = _worst_ratio(plant, (zoh.model, *zoh.cell_models()), 0.05, count=12)
        assert ratio <= 1


def test_a_constant_a_is_exact_up_to_rounding() -> None:
    """A constant, B affine in θ: B_d = Γ B(θ) is affine, so degree 1 in θ and no θ term
    in (Z1); what is left is the rounding of the node values (a few ulps)."""
    text = MASS_SPRING.replace('"-theta/m"', "-1").replace('["1/m"]', '["theta"]')
    plant = _model(text)
    zoh = discretize_zoh(plant, 0.1, degree=3, cells=4)
    assert zoh.degree == {"theta": 1}
    assert len(zoh.cells) == 1  # θ is not in A: nothing to split
    rem = zoh.model.remainder
    assert rem is not None
    assert max(float(np.max(b)) for b in rem.bounds.values()) < 1e-15
    assert not any(e.free_parameters() for e in zoh.model.exact["A"])  # type: ignore[index]
    assert _worst_ratio(plant, (zoh.model,), 0.1, count=20) <= 1


def test_a_rational_b_with_a_constant_a_is_covered() -> None:
    """θ only in B, not polynomially: the full degree, one cell (A has nothing to split)."""
    text = MASS_SPRING.replace('"-theta/m"', "-1").replace('["1/m"]', '["1/theta"]')
    plant = _model(text)
    zoh = discretize_zoh(plant, 0.1, degree=3, cells=4)
    assert zoh.degree == {"theta": 3} and len(zoh.cells) == 1
    assert _worst_ratio(plant, (zoh.model,), 0.1, count=20) <= 1


def test_a_plant_without_parameters_in_its_matrices_has_degree_zero() -> None:
    text = MASS_SPRING.replace('"-theta/m"', "-1")
    zoh = discretize_zoh(_model(text), 0.1)
    assert zoh.degree == {"theta": 0}
    expected = scipy.linalg.expm(np.array([[0.0, 1.0], [-1.0, -0.25]]) * 0.1)
    assert np.allclose(zoh.model.evaluate("A", np.array([2.0])), expected, rtol=0, atol=1e-15)


def test_c_d_and_dw_are_unchanged(buck_small: tuple[LPVModel, ZohDiscretisation]) -> None:
    plant, zoh = buck_small
    for name in ("C", "D", "Dw"):
        assert zoh.model.exact[name] == plant.exact[name]  # type: ignore[index]
        assert zoh.model.remainder is not None and name not in zoh.model.remainder.bounds


def test_the_entries_are_exact_polynomials(buck_small: tuple[LPVModel, ZohDiscretisation]) -> None:
    _, zoh = buck_small
    for name in ("A", "B", "Bw"):
        for e in zoh.model.exact[name]:  # type: ignore[index]
            assert e.den.is_constant() and not (e.used() - set(e.parameters))
    assert zoh.as_dict()["degree"] == {"E": 1, "R": 2}


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"sample_time": 0.0}, "sample time"),
        ({"sample_time": -1.0}, "sample time"),
        ({"sample_time": float("nan")}, "sample time"),
        ({"sample_time": 0.1, "degree": 0}, "degree"),
        ({"sample_time": 0.1, "cells": 0}, "cells"),
    ],
)
def test_bad_options_are_refused(kwargs: dict[str, float], needle: str) -> None:
    plant = _model(MASS_SPRING)
    Ts = kwargs.pop("sample_time")
    with pytest.raises(ModelError, match=needle):
        discretize_zoh(plant, Ts, **kwargs)  # type: ignore[arg-type]


def test_a_discrete_plant_is_refused(buck_small: tuple[LPVModel, ZohDiscretisation]) -> None:
    _, zoh = buck_small
    with pytest.raises(ModelError, match="continuous-time plant"):
        discretize_zoh(zoh.model, 1e-5)


def test_a_pole_in_the_box_is_refused() -> None:
    text = MASS_SPRING.replace('"-theta/m"', '"-1/(theta - 2)"')
    with pytest.raises(ModelError, match="pole|not finite|overflows"):
        discretize_zoh(_model(text), 0.1)


@pytest.mark.parametrize("Ts", [1e-5, 5e-5])
def test_the_buck_at_its_sample_times_has_a_small_cell_remainder(Ts: float) -> None:
    """Issue 20's sample times: 16 cells of degree 3 give A_d within 1e-4 on every cell
    (the entries of A_d are O(1)), and the enclosure holds there."""
    plant = build_model(load_spec(SPECS / "buck.yaml"))
    zoh = discretize_zoh(plant, Ts, degree=3, cells=16)
    largest = zoh.cell_bound_max()
    assert largest["A"] < 1e-4 and largest["B"] < 1e-5
    assert _worst_ratio(plant, zoh.cell_models()[:4], Ts, count=8) <= 1


def test_the_symbolic_matrices_agree_with_the_exact_entries(
    buck_small: tuple[LPVModel, ZohDiscretisation],
) -> None:
    """``LPVModel.matrices`` (still read by some layers) hold the same polynomials."""
    _, zoh = buck_small
    model = zoh.model
    theta = np.array([17.0, 0.7])
    values = dict(zip(model.symbols, theta, strict=True))
    for name in ("A", "B", "Bw"):
        symbolic = np.array(model.matrices[name].subs(values).evalf(30).tolist(), dtype=float)
        box = replace(model, cells=())  # the box's own polynomial (evaluate takes the cells')
        assert np.allclose(symbolic, box.evaluate(name, theta), rtol=1e-12, atol=1e-14)
