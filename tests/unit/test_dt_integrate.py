"""``check`` on discretised plants (issue 20): polynomial entries in the Bernstein conditions,
and the zoh cells proven with one common Q.

- a polynomial model (exact rational coefficients) is classified ``polynomial`` with its
  degrees, and ``auto`` picks Bernstein at degree d_k + 1 (K multi-affine);
- its exact Bernstein coefficients, evaluated, are the closed loop A − B K(θ) at random θ;
- on a cell, the box's K(θ) restricted by de Casteljau is K(θ) there;
- the mass-spring system discretised at Ts = 1e-3 s is certified quadratically stable;
- the buck discretised at Ts = 1e-5 s and 5e-5 s (16 cells, degree 4) is certified
  quadratically stable, and its frozen ℓ2 peak is within 1 % of the continuous 10.037
  (the continuous LQR gains, sampled: the same controller);
- soundness: a discretised loop that is not Schur stable at some θ is never certified.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from lpvtool.analysis import CheckOptions, run_check
from lpvtool.design import design_at_vertices
from lpvtool.lmi.relaxations.bernstein import (
    closed_loop_forms,
    from_vertex_values,
    normalised_coordinates,
)
from lpvtool.lmi.relaxations.cells import cells_loop, normalised_cell
from lpvtool.lmi.relaxations.conditions import cells_cover, choose_conditions
from lpvtool.lmi.relaxations.subdivide import restrict
from lpvtool.plant.discretize import discretize_zoh
from lpvtool.plant.model import LPVModel, build_model, common_coordinates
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
  poles: [0.9990004998, 0.9990004998]
"""


def _discrete_mass_spring(Ts: float = 1e-3, cells: int = 1) -> LPVModel:
    return discretize_zoh(build_model(parse_spec(MASS_SPRING)), Ts, cells=cells).model


def _gains(model: LPVModel, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    N, m, n = model.polytope.n_vertices, len(model.inputs), len(model.states)
    return rng.normal(size=(N, m, n))


def _K_at(model: LPVModel, K: np.ndarray, theta: np.ndarray) -> np.ndarray:
    alpha = model.polytope.alpha(np.atleast_2d(theta))[0]
    return np.einsum("i,ijk->jk", alpha, K)


def test_a_polynomial_model_is_classified_and_gets_bernstein_at_degree_d_plus_1() -> None:
    model = _discrete_mass_spring()
    coords = common_coordinates(model, ("A", "B"))
    assert coords.kind == "polynomial"
    assert coords.dependence.degrees == (2,)
    assert model.dependence["A"].as_dict()["kind"] == "polynomial"
    K = _gains(model)
    choice = choose_conditions(model, K, matrices=("A", "B"), gain_matrices=("B",))
    assert choice.kind == "bernstein" and choice.degree == (3,)
    assert all(h.holds for h in choice.hypotheses)
    # a request for vertex conditions is not a proof here: Bernstein, and the reason says so
    asked = choose_conditions(
        model, K, matrices=("A", "B"), gain_matrices=("B",), request="vertex", elevate=1
    )
    assert asked.kind == "bernstein" and asked.degree == (4,)
    assert "not a proof" in asked.reason
    open_loop = choose_conditions(model, None, matrices=("A",), gain_matrices=())
    assert open_loop.kind == "bernstein" and open_loop.degree == (2,)
    # synthesis writes its LMIs over vertex terms: none is a proof for a polynomial plant
    assert choice.vertex_terms_only().kind == "not_applicable"


@pytest.mark.parametrize("cells", [1, 4])
def test_the_exact_coefficients_are_the_closed_loop(cells: int) -> None:
    """Σ_c B_c(λ) X_c = A(θ) − B(θ) K(θ) at random θ, on the box and on each cell."""
    model = _discrete_mass_spring(cells=cells)
    K = _gains(model, 1)
    rng = np.random.default_rng(2)
    for piece in model.cells or (model,):
        gain = None
        if model.cells:
            gain = restrict(
                from_vertex_values(K, arithmetic="exact"), normalised_cell(model, piece)
            )
        forms = closed_loop_forms(piece, K, arithmetic="exact", gain=gain)
        A_form = forms.parts["A"]
        assert A_form is not None and A_form.degree == (3,)
        lo, hi = piece.polytope.lower, piece.polytope.upper
        for theta in lo + (hi - lo) * rng.random((5, 1)):
            lam = normalised_coordinates(lo, hi, theta)
            want = piece.evaluate("A", theta) - piece.evaluate("B", theta) @ _K_at(model, K, theta)
            assert np.allclose(A_form.evaluate(lam), want, rtol=1e-12, atol=1e-12)


def test_the_cells_cover_the_box_and_share_one_q() -> None:
    model = _discrete_mass_spring(cells=4)
    assert len(model.cells) == 4 and cells_cover(model)
    K = _gains(model)
    choice = choose_conditions(model, K, matrices=("A", "B"), gain_matrices=("B",))
    assert choice.cells == 4 and choice.n_lmis == 4 * 4
    loop = cells_loop(model, K, ("A", "B"), (0,))
    assert loop.n_lmis == choice.n_lmis
    # a cell missing: the cells no longer cover the box, and nothing is claimed
    from dataclasses import replace

    holed = replace(model, cells=model.cells[1:])
    assert not cells_cover(holed)
    assert choose_conditions(holed, K, matrices=("A", "B"), gain_matrices=("B",)).kind == (
        "not_applicable"
    )


def _status(result: object, name: str) -> str:
    return next(t.status for t in result.tests if t.name == name)  # type: ignore[attr-defined]


def test_the_discretised_mass_spring_is_certified_quadratically_stable() -> None:
    for cells in (1, 2):
        model = _discrete_mass_spring(cells=cells)
        spec = parse_spec(MASS_SPRING)
        gains = design_at_vertices(model, spec.design)
        result = run_check(model, gains, CheckOptions(grid=5))
        qs = next(t for t in result.tests if t.name == "closed_loop_qs")
        assert qs.status == "certified", qs.message
        assert qs.conditions == "bernstein"


def test_a_loop_that_is_not_schur_at_some_theta_is_never_certified() -> None:
    """Gains with Schur vertex loops and a non-Schur interior θ (the discrete trap, sampled).

    ẋ = (1 − θ(1 − θ)) x + (2θ − 1) u with K = −3, 3 at θ = 0, 1: both vertex loops are
    ẋ = −2x, but at θ = 1/2 the input has no effect and ẋ = 0.75 x. Sampled at 0.1 s,
    A_d − B_d K(1/2) = e^{0.075} > 1. Neither the cells nor the box certify it.
    """
    text = """\
name: trap
parameters:
  theta: [0, 1]
states: [x]
inputs: [u]
model:
  A: [["1 - theta*(1 - theta)"]]
  B: [["2*theta - 1"]]
design:
  method: gains
  gains:
    - [[-3]]
    - [[3]]
"""
    continuous = build_model(parse_spec(text))
    for cells in (1, 4):
        model = discretize_zoh(continuous, 0.1, cells=cells).model
        spec = parse_spec(text)
        gains = design_at_vertices(model, spec.design)
        mid = np.array([0.5])
        A_mid = model.evaluate("A", mid) - model.evaluate("B", mid) @ _K_at(model, gains.K, mid)
        assert np.max(np.abs(np.linalg.eigvals(A_mid))) > 1  # not Schur at θ = 1/2
        result = run_check(model, gains, CheckOptions(grid=5))
        for t in result.tests:
            if t.role == "closed_loop":
                assert t.status != "certified", (t.name, t.message)
        assert result.verdict != "certified"


def _buck_copy(tmp_path: Path, Ts: float, *, gains: bool = False) -> Path:
    """specs/buck.yaml without its scenarios (eq. 35 is continuous-only), discretised."""
    spec = yaml.safe_load((SPECS / "buck.yaml").read_text())
    spec.pop("simulations", None)
    spec["discretize"] = {"sample_time": Ts, "method": "zoh", "cells": 16, "degree": 4}
    if gains:  # the continuous LQR gains, sampled: the same controller as the continuous check
        plant = build_model(load_spec(SPECS / "buck.yaml"))
        K = design_at_vertices(plant, load_spec(SPECS / "buck.yaml").design).K
        spec["design"] = {"method": "gains", "gains": [k.tolist() for k in K]}
    path = tmp_path / f"buck_{Ts:g}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def _check(path: Path) -> object:
    from lpvtool.pipeline.run import prepare

    spec = load_spec(path)
    prepared = prepare(spec, str(path))
    gains = design_at_vertices(prepared.model, spec.design)
    options = CheckOptions(gamma=spec.analysis.gamma, Pi=spec.analysis.Pi)
    return run_check(prepared.model, gains, options)


@pytest.mark.parametrize("Ts", [1e-5, 5e-5])
def test_the_discretised_buck_is_certified_quadratically_stable(tmp_path: Path, Ts: float) -> None:
    result = _check(_buck_copy(tmp_path, Ts))
    for name in ("open_loop_qs", "closed_loop_qs", "lq_cost"):
        assert _status(result, name) == "certified", name


def test_the_discretised_buck_frozen_peak_is_within_1_percent_of_the_continuous(
    tmp_path: Path,
) -> None:
    result = _check(_buck_copy(tmp_path, 1e-5, gains=True))
    assert _status(result, "closed_loop_qs") == "certified"
    hinf = result.frozen_hinf  # type: ignore[attr-defined]
    assert hinf is not None
    assert abs(hinf.max_norm / 10.037 - 1) < 0.01
    # and the rigorous lower bound (on the cell's enclosures, widened by its remainder)
    assert hinf.proven is not None and abs(hinf.proven / 10.037 - 1) < 0.01
