"""Coverings by subdivision (lpvtool.analysis.refine_cover, issue 19 item 3).

- the √(2 − p) example of the issue under ``--cover``: today's covering proves a γ about
  9× the common-Q floor; cells of p, each with its own box of the fictitious parameters,
  bring it within 5 % of the floor; the certificate verifies on the interval enclosures of
  all its coefficient LMIs and on the true plant's grid, and the floor stays below it;
- the cover map is sound: every ξ(θ) of a θ-cell lies in that cell's box of ξ;
- random covered plants: the path is monotone, and the floor is never above a proven γ.
Budgets here are LMI budgets (max_lmis), never CPU time, so the tests are reproducible.
"""

from fractions import Fraction

import numpy as np
import pytest

from lpvtool.analysis import CheckOptions, run_check
from lpvtool.analysis.refine import RefineBudget
from lpvtool.analysis.refine_cover import cover_map
from lpvtool.analysis.results import TruePlant
from lpvtool.design import design_at_vertices
from lpvtool.lmi import verify_certificate
from lpvtool.lmi.families import bounded_real, lyapunov_lmi
from lpvtool.lmi.relaxations.subdivide import Cell
from lpvtool.plant.cover import auto_cover, schedule_model
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec

SQRT = "tests/data/refine/sqrt_cover.yaml"


def _run(path, *, cover, refine):
    """``check --cover`` (or the spec's declared scheduling): the tests by name, the result."""
    model, truth, spec = _covered(path)
    gains = design_at_vertices(model, spec.design)
    res = run_check(model, gains, CheckOptions(refine=refine), truth=truth)
    return {t.name: t for t in res.tests}, res


def test_the_sqrt_covering_is_refined_to_within_5_percent_of_the_floor():
    t, res = _run(SQRT, cover=True, refine=RefineBudget(max_lmis=150, cpu_seconds=1e9))
    l2 = t["l2_gain"]
    ref = l2.refinement
    assert ref is not None and ref.covering and l2.gamma_min.status == "certified"
    gammas = [s.gamma for s in ref.path]
    assert all(b <= a for a, b in zip(gammas, gammas[1:], strict=False)), gammas
    assert gammas[0] >= 5 * ref.floor  # today's covering: the box of (s, 1/s) is loose
    assert ref.floor <= l2.gamma_min.gamma <= 1.05 * ref.floor
    again = verify_certificate(
        bounded_real, l2.gamma_min.Q, ref.terms, ref.enclosure, g=l2.gamma_min.gamma**2
    )
    assert again.verified, again.message
    assert l2.grid_gamma_min is not None and l2.grid_gamma_min.passed  # the true plant
    d = ref.as_dict()
    assert "θ" in d["cells_of"] and d["cells"] == len(ref.cells) >= 2
    for c in d["path"][-1]["cells"]:  # cells of p, inside its declared range
        ((lo, hi),) = c["box"]
        assert 0 <= lo < hi <= 1.9 + 1e-12  # the declared box, rounded outward


def _covered(path):
    spec = load_spec(path)
    plant = build_model(spec)
    if spec.scheduling:
        model, cov = schedule_model(plant, spec.scheduling, declared=True)
    else:
        model, cov = auto_cover(plant)
    truth = TruePlant(plant, cov.schedule(plant.parameter_names), cov)
    return model, truth, spec


@pytest.mark.parametrize("path", [SQRT, "specs/buck_inv_r.yaml"])
def test_every_xi_of_a_theta_cell_lies_in_its_box(path):
    model, truth, _ = _covered(path)
    m = cover_map(model, truth)
    rng = np.random.default_rng(7)
    lo_t, hi_t = truth.model.polytope.lower, truth.model.polytope.upper
    lo_x, hi_x = model.polytope.lower, model.polytope.upper
    for _ in range(20):
        bounds = []
        for _k in range(m.q_theta):
            a, b = sorted(rng.choice(17, size=2, replace=False))
            bounds.append((Fraction(int(a), 16), Fraction(int(b), 16)))
        cell = Cell(tuple(bounds), (0,) * len(model.symbols))
        xi_cell = m.xi_cell(cell)
        assert all(0 <= a < b <= 1 for a, b in xi_cell.bounds)
        u = rng.uniform(size=(50, m.q_theta))
        u[0], u[1] = 0.0, 1.0  # the cell's corners too
        a = np.array([float(x) for x, _ in bounds])
        b = np.array([float(y) for _, y in bounds])
        theta = lo_t + (a + u * (b - a)) * (hi_t - lo_t)
        lam = (truth.schedule(theta) - lo_x) / (hi_x - lo_x)
        for j, (xa, xb) in enumerate(xi_cell.bounds):
            assert np.all(lam[:, j] >= float(xa) - 1e-12), (j, lam[:, j].min(), xa)
            assert np.all(lam[:, j] <= float(xb) + 1e-12), (j, lam[:, j].max(), xb)


def _random_covered_text(seed):
    rng = np.random.default_rng(seed)
    c = [round(float(x), 2) for x in rng.uniform(0.2, 1.0, size=3)]
    shift = round(float(rng.uniform(0.6, 1.2)), 2)
    top = round(float(rng.uniform(1.0, 1.8)), 2)
    return f"""name: r{seed}
parameters:
  p: [0, {top}]
states: [x1, x2]
inputs: [u]
outputs: [z]
disturbances: [w]
model:
  A:
    - ["{shift} - sqrt(2 - p) - {c[0]}/sqrt(2 - p)", 1]
    - ["{c[1]}/(1 + p)", "-1 - {c[2]}*p*sqrt(2 - p)"]
  B: [[0], [1]]
  C: [[1, 0]]
  D: [[0]]
  Bw: [[1], [0]]
  Dw: [[0]]
design:
  method: lqr
  Q: [[1, 0], [0, 1]]
  R: [[1]]
"""


@pytest.mark.parametrize("seed", range(6))
def test_random_covered_paths_are_monotone_and_above_the_floor(seed, tmp_path):
    path = tmp_path / f"r{seed}.yaml"
    path.write_text(_random_covered_text(seed))
    t, res = _run(str(path), cover=True, refine=RefineBudget(max_lmis=60, cpu_seconds=1e9))
    l2 = t["l2_gain"]
    ref = l2.refinement
    if ref is None or l2.gamma_min is None or l2.gamma_min.status != "certified":
        pytest.skip("no γ certified by today's covering for this plant")
    gammas = [s.gamma for s in ref.path if s.gamma is not None]
    assert all(b <= a for a, b in zip(gammas, gammas[1:], strict=False)), gammas
    if ref.floor is not None:  # a necessary condition: never above a proven γ
        assert ref.floor <= min(gammas) * (1 + 1e-4), (ref.floor, gammas)
        assert ref.floor <= l2.gamma_min.gamma * (1 + 1e-4)
    assert l2.grid_gamma_min is None or l2.grid_gamma_min.passed
    check = verify_certificate(
        bounded_real, l2.gamma_min.Q, ref.terms, ref.enclosure, g=l2.gamma_min.gamma**2
    )
    assert check.verified, check.message


def test_cells_of_theta_prove_what_the_covering_box_cannot():
    """Today's covering has no Q at all (its box holds an unstable point); cells of p
    certify (11), (22) and then γ_min, each verified and held on the true plant's grid."""
    t, res = _run(
        "tests/data/refine/sqrt_cover_qs.yaml",
        cover=True,
        refine=RefineBudget(max_lmis=60, cpu_seconds=1e9),
    )
    assert res.verdict == "certified"
    for name in ("closed_loop_qs", "lq_cost", "l2_gain"):
        x = t[name]
        ref = x.refinement
        assert x.status == "certified" and ref is not None and ref.covering, name
        assert ref.path[0].status != "certified"  # the covering box: infeasible
        assert x.grid is not None and x.grid.passed
    qs = t["closed_loop_qs"]
    again = verify_certificate(lyapunov_lmi, qs.lmi.Q, qs.refinement.terms, qs.refinement.enclosure)
    assert again.verified, again.message
    l2 = t["l2_gain"]
    assert l2.refinement.floor <= l2.gamma_min.gamma * (1 + 1e-6)
    assert l2.grid_gamma_min is not None and l2.grid_gamma_min.passed
