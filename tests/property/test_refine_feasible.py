"""Refinement of the feasibility tests (11), (22) and their floor (analysis.refine_feasible).

- issue 13's loop at today's degree: (11), (22) and γ_min of (23) are infeasible on the
  whole box; refinement bisects and certifies all three, and each certificate verifies on
  the interval enclosures of all its coefficient LMIs and on the true plant's grid;
- a closed loop with every frozen θ stable but no common Q (a convex pair without a common
  quadratic Lyapunov function): the grid proves no common Q exists, refinement stops at
  once, the status stays ``conditions_infeasible`` (never refuted), and the message and the
  verdict line say that it is the common-Q class that fails, not the closed loop;
- random plants: a refined certificate verifies, and the floor (no common Q on the grid)
  never contradicts a proof.
Budgets here are LMI budgets (max_lmis), never CPU time, so the tests are reproducible.
"""

import json

import numpy as np
import pytest
from test_bernstein import _setup, random_plant_text

from lpvtool.analysis import CheckOptions, run_check
from lpvtool.analysis.grid import grid_data
from lpvtool.analysis.refine import RefineBudget, _assemble
from lpvtool.analysis.refine_feasible import grid_common_q, refine_feasible
from lpvtool.design import design_at_vertices
from lpvtool.lmi import SolverOptions, verify_certificate
from lpvtool.lmi.conic.solve import solve_lmi
from lpvtool.lmi.families import LQ, LYAPUNOV, lq_criterion, lyapunov_lmi
from lpvtool.lmi.relaxations.bernstein import closed_loop_forms
from lpvtool.lmi.relaxations.subdivide import whole_box
from lpvtool.plant.model import build_model
from lpvtool.render.tables import verdict_line
from lpvtool.report.build import check_report
from lpvtool.spec import load_spec

OPTS = SolverOptions()
BUDGET = RefineBudget(max_lmis=60, cpu_seconds=1e9)  # reproducible: only LMIs stop it
LOOP = ("A", "B")


def _check(path, **options):
    """The check result, its tests by name, and its JSON report."""
    model = build_model(load_spec(path))
    gains = design_at_vertices(model, load_spec(path).design)
    res = run_check(model, gains, CheckOptions(**options))
    return res, {t.name: t for t in res.tests}, check_report(model, gains, res, path)


def _issue13_at_todays_degree(tmp_path):
    text = open("tests/data/bernstein/issue13.yaml").read()
    text = text.replace("  elevate: 5", "  elevate: 0")
    path = tmp_path / "issue13_degree2.yaml"
    path.write_text(text)
    return str(path)


def test_issue13_at_todays_degree_is_certified_by_refinement(tmp_path):
    res, t, report = _check(_issue13_at_todays_degree(tmp_path), refine=BUDGET)
    assert res.verdict == "certified"
    for name, builder in (("closed_loop_qs", lyapunov_lmi), ("lq_cost", lq_criterion)):
        x = t[name]
        ref = x.refinement
        assert x.status == "certified" and ref is not None and ref.stopped == "certified"
        assert ref.path[0].status != "certified" and ref.path[-1].status == "certified"
        assert ref.grid_q is not None and ref.grid_q.exists is True
        assert len(ref.cells) >= 2 and x.n_lmis == ref.n_lmis
        again = verify_certificate(builder, x.lmi.Q, ref.terms, ref.enclosure, Pi=np.eye(1))
        assert again.verified, again.message
        assert x.grid is not None and x.grid.passed
    l2 = t["l2_gain"]
    # no γ at degree 2 on the whole box: refined first for a Q, then γ_min from there
    assert l2.gamma_min.status == "certified" and 1.0 <= l2.gamma_min.gamma < 1.1
    assert l2.refinement.floor <= l2.gamma_min.gamma * (1 + 1e-6)
    assert l2.grid_gamma_min is not None and l2.grid_gamma_min.passed
    qs = next(x for x in report["tests"] if x["name"] == "closed_loop_qs")
    assert qs["bernstein"]["cells"] == len(t["closed_loop_qs"].refinement.cells)
    assert len(qs["bernstein"]["cell_degrees"]) == qs["bernstein"]["cells"]
    assert qs["refinement"]["path"][0]["status"] != "certified"
    json.dumps(report, default=str)


def test_no_common_q_on_the_grid_refutes_the_class_not_the_loop():
    res, t, report = _check("tests/data/refine/no_common_q.yaml", refine=BUDGET)
    assert res.frozen is not None and res.frozen.stable  # every frozen loop is stable
    for name in ("closed_loop_qs", "lq_cost"):
        x = t[name]
        assert x.status == "conditions_infeasible"  # never refuted, never certified
        assert x.refinement.stopped == "no_common_q" and x.refinement.grid_q.exists is False
        assert "not the stability of the closed loop" in x.message
        assert len(x.refinement.path) == 1  # refinement cannot help: not tried
    assert t["l2_gain"].status != "certified"
    assert res.verdict == "conditions_infeasible"
    line = str(verdict_line(report))
    assert "no common Q on the grid" in line and len(line) <= 80


def bump_plant_text(seed):
    """Issue 13's loop, randomised: A(θ)−B(θ)K(θ) = A − k(1−2θ)² b bᵀ, QS, but the
    degree-2 coefficients at θ = 1/2 give A + k b bᵀ, unstable for k large."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 3))
    m = 1.0
    A = [
        [(-m if i == j else round(float(rng.uniform(-0.3, 0.3)), 2)) for j in range(n)]
        for i in range(n)
    ]
    b = [round(float(rng.uniform(0.5, 1.5)), 2) for _ in range(n)]
    k = round(float(rng.uniform(2, 9)), 2)
    kv = [round(k * bi, 2) for bi in b]
    Bs = "\n".join(f'    - ["{bi}*(1 - 2*theta)"]' for bi in b)
    As = "\n".join("    - [" + ", ".join(str(a) for a in row) + "]" for row in A)
    return f"""name: r
parameters:
  theta: [0, 1]
states: [{", ".join(f"x{i}" for i in range(n))}]
inputs: [u]
outputs: [z]
disturbances: [w]
model:
  A:
{As}
  B:
{Bs}
  C: [[{", ".join("1" if i == 0 else "0" for i in range(n))}]]
  D: [[0]]
  Bw: [{", ".join("[1]" if i == 0 else "[0]" for i in range(n))}]
  Dw: [[0]]
design:
  method: gains
  gains:
    - [[{", ".join(str(x) for x in kv)}]]
    - [[{", ".join(str(-x) for x in kv)}]]
"""


@pytest.mark.parametrize("seed", range(8))
def test_refinement_certifies_the_randomised_issue13_loops(seed):
    model, K = _setup(bump_plant_text(seed))
    ref = _refined(model, K, 1, LYAPUNOV)
    assert ref is not None and ref.stopped == "certified" and ref.result.status == "certified"
    assert ref.path[0].status != "certified" and len(ref.path) >= 2


@pytest.mark.parametrize("seed", range(16))
def test_refined_feasibility_verifies_and_never_contradicts_its_floor(seed):
    if seed % 2:
        model, K = _setup(bump_plant_text(50 + seed))
        q = 1
    else:
        rng = np.random.default_rng(100 + seed)
        q = int(rng.integers(1, 3))
        model, K = _setup(random_plant_text(100 + seed, q, 2, 1, rational=bool(seed % 4)))
    for family in (LYAPUNOV, LQ):
        _refined(model, K, q, family)


def _refined(model, K, q, family):
    """Refine (11) or (22) from the whole box; check the invariants; the refinement."""
    forms = closed_loop_forms(model, K, matrices=LOOP)
    asm = _assemble(forms, [whole_box(q)])
    grid_q = grid_common_q(grid_data(model, K, 7), OPTS)
    Pi = np.eye(len(model.states))
    start = solve_lmi(
        family,
        asm.terms,
        asm.data,
        Pi=Pi if family.uses_Pi else None,
        options=OPTS,
        enclosure=asm.enclosure,
    )
    if start.status == "certified":
        # the floor is a necessary condition: a proof on the box implies a Q on the grid
        assert grid_q.exists is not False, "a floor above a proven value: a bug"
        return None
    ref = refine_feasible(
        model,
        K,
        family,
        LOOP,
        (0,) * q,
        start,
        options=OPTS,
        Pi=Pi,
        grid_q=grid_q,
        max_lmis=BUDGET.max_lmis,
        cpu_seconds=BUDGET.cpu_seconds,
    )
    statuses = [s.status for s in ref.path]
    assert "certified" not in statuses[:-1]  # it stops at the first certified step
    assert ref.n_lmis <= BUDGET.max_lmis
    if ref.result.status == "certified":
        assert grid_q.exists is not False, "a floor above a proven value: a bug"
        builder = family.lmi
        check = verify_certificate(builder, ref.result.Q, ref.terms, ref.enclosure, Pi=Pi)
        assert check.verified, check.message
    if grid_q.exists is False:
        assert ref.stopped == "no_common_q"
    return ref
