"""How refinement chooses its next step (lpvtool.analysis.refine, issue 19).

- the solver's unverified γ_min, which only compares trials, is the γ that the verified
  solve of the same LMIs finds (same scaling and form), and is None without a γ;
- the corners of a covering's ξ-cells that the plant reaches: all four for 1/R (one
  monotone fictitious parameter per θ), only the two on the curve for (√(2 − p), 1/√(2 − p)),
  whose other two corners are points no p reaches (where bisecting p still helps);
- the buck converter's path: every step bisects towards E = 0, none refines the cell
  whose only binding coefficient is the true vertex (E = 40, R = 3), and each step's γ is
  a verified certificate's (the path never increases).
"""

from fractions import Fraction

import pytest

from lpvtool.analysis import CheckOptions, run_check
from lpvtool.analysis.refine import RefineBudget
from lpvtool.analysis.refine_cover import cover_map
from lpvtool.analysis.results import TruePlant
from lpvtool.design import design_at_vertices
from lpvtool.lmi import SolverOptions
from lpvtool.lmi.conic.problem import LmiProblem
from lpvtool.lmi.conic.solve import solve_lmi, solver_gamma_min
from lpvtool.lmi.families import BRL, LYAPUNOV
from lpvtool.lmi.relaxations.bernstein import closed_loop_bernstein
from lpvtool.lmi.relaxations.subdivide import Cell
from lpvtool.plant.cover import auto_cover, schedule_model
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec

ALL = ("A", "B", "C", "D", "Bw", "Dw")


def _buck_problem(family=BRL):
    spec = load_spec("specs/buck.yaml")
    model = build_model(spec)
    K = design_at_vertices(model, spec.design).K
    loop = closed_loop_bernstein(model, K, matrices=ALL, arithmetic="interval")
    return LmiProblem(family, loop.terms(), loop.to_float().as_mapping(), loop.as_mapping())


def test_the_trial_gamma_is_the_verified_solves_gamma():
    p = _buck_problem()
    claim = solver_gamma_min(p, SolverOptions())
    res = solve_lmi(p.replace(minimise_gamma=True), options=SolverOptions())
    assert res.status == "certified" and claim is not None
    assert claim == pytest.approx(res.gamma, rel=1e-4)
    assert solver_gamma_min(_buck_problem(LYAPUNOV), SolverOptions()) is None  # no γ


def _cover(path, declared):
    spec = load_spec(path)
    plant = build_model(spec)
    model, cov = (
        schedule_model(plant, spec.scheduling, declared=True) if declared else auto_cover(plant)
    )
    return cover_map(model, TruePlant(plant, cov.schedule(plant.parameter_names), cov))


def test_the_corners_a_covering_reaches():
    inv_r = _cover("specs/buck_inv_r.yaml", declared=True)
    half = (Fraction(0), Fraction(1, 2))
    cell = Cell((half, (Fraction(1, 4), Fraction(1))), (0, 0))
    assert inv_r.corner_images(cell) == {(0, 0), (0, 1), (1, 0), (1, 1)}
    sqrt = _cover("tests/data/refine/sqrt_cover.yaml", declared=False)
    images = sqrt.corner_images(Cell(((Fraction(1, 4), Fraction(3, 4)),), (0,) * 2))
    assert len(images) == 2 and all(None not in s for s in images)
    assert {tuple(1 - b for b in s) for s in images} == images  # opposite corners only


def test_the_buck_path_bisects_towards_e_zero_and_is_verified():
    spec = load_spec("specs/buck.yaml")
    model = build_model(spec)
    budget = RefineBudget(max_lmis=100, cpu_seconds=1e9)  # reproducible: only LMIs stop it
    res = run_check(model, design_at_vertices(model, spec.design), CheckOptions(refine=budget))
    ref = next(t for t in res.tests if t.name == "l2_gain").refinement
    steps = ref.path[1:]
    assert steps and all(s.action == "bisect cell 0 along axis 0" for s in steps)
    assert ref.cells[0].bounds[0][0] == 0 and ref.cells[-1].bounds[0][1] == 1
    gammas = [s.gamma for s in ref.path]
    assert all(b < a for a, b in zip(gammas, gammas[1:], strict=False)), gammas
    assert ref.result.status == "certified" and ref.result.gamma == gammas[-1]
