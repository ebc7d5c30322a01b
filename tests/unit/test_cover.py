"""Fictitious parameters: rigorous bounds, automatic covering, the buck converter three ways."""

from dataclasses import replace

import numpy as np
import pytest
import sympy
from typer.testing import CliRunner

from lpvtool.analysis import CheckOptions, TruePlant, run_check
from lpvtool.analysis.refine import RefineBudget
from lpvtool.cli import app
from lpvtool.design import design_at_vertices
from lpvtool.errors import ModelError
from lpvtool.plant.cover import (
    affine_image,
    auto_cover,
    interval_bounds,
    nonmultiaffine_factors,
    schedule_model,
)
from lpvtool.plant.model import build_model
from lpvtool.plant.polytope import Polytope
from lpvtool.spec import load_spec, parse_spec

E, R, TH = sympy.symbols("E R theta", real=True)
BOX = Polytope(("E", "R", "theta"), np.array([0.0, 0.1, -2.0]), np.array([40.0, 3.0, 2.5]))
SYMS = (E, R, TH)


@pytest.mark.parametrize(
    "expr",
    [
        1 / R,
        E / R,
        TH**2,
        sympy.sin(TH),
        sympy.cos(3 * TH) * E,
        1 / (E + R),
        sympy.exp(TH) / R,
        sympy.sqrt(R) + TH**3,
        sympy.Abs(TH - 1),
        E * R / (1 + TH**2),
    ],
)
def test_interval_bounds_contain_dense_samples(expr):
    lo, hi = interval_bounds(expr, BOX, SYMS)
    f = sympy.lambdify(SYMS, expr, modules="numpy")
    rng = np.random.default_rng(0)
    pts = BOX.lower + rng.random((20000, 3)) * (BOX.upper - BOX.lower)
    pts = np.vstack([pts, BOX.vertices])
    vals = np.broadcast_to(np.asarray(f(*pts.T), dtype=float), (len(pts),))
    assert vals.min() >= lo and vals.max() <= hi


def test_unbounded_expression_names_parameter_and_expression():
    box = Polytope(("R",), np.array([0.0]), np.array([3.0]))
    with pytest.raises(ModelError, match=r"1/R is unbounded on the box \(R ∈ \[0, 3\]\)"):
        interval_bounds(1 / R, box, (R,))


def test_unbounded_cover_is_exit_2(tmp_path):
    text = open("specs/buck.yaml").read().replace("R: [0.1, 3]", "R: [0, 3]")
    (tmp_path / "b.yaml").write_text(text)
    res = CliRunner().invoke(app, ["cover", str(tmp_path / "b.yaml")])
    assert res.exit_code == 2
    assert "1/R is unbounded" in res.output and "R ∈ [0, 3]" in res.output


def test_auto_cover_finds_the_offending_factors():
    text = """
name: p
parameters: {phi: [-1, 1], m: [1, 2]}
states: [x1, x2]
inputs: [u]
model:
  A: [[0, 1], ["-sin(phi)/m", "-phi**2"]]
  B: [[0], ["1/m"]]
design: {method: lqr}
"""
    # the sympy reading and its covering (the exact one is compared with it in
    # tests/peers/test_exact_cover_peer.py)
    model = build_model(parse_spec(text, file="p.yaml", exact=False))
    factors = nonmultiaffine_factors(model)
    phi, m = model.symbols
    assert set(factors) == {sympy.sin(phi), 1 / m, phi**2}
    new, cov = auto_cover(model)
    assert all(d.kind in ("constant", "affine", "multi_affine") for d in new.dependence.values())
    assert cov.n_vertices == 2 ** len(cov.coordinates)
    assert set(cov.dropped) == {"phi", "m"}  # only appear through the covered factors
    # the rewrite is exact: substituting back gives the original matrices
    back = {sympy.Symbol(f.name, real=True): f.expression for f in cov.fictitious}
    for name in ("A", "B"):
        diff = (new.matrices[name].xreplace(back) - model.matrices[name]).applyfunc(sympy.simplify)
        assert diff == sympy.zeros(*diff.shape)


def _run(path, *, cover=False, gamma=None, conditions="auto", elevate=0, refine=None):
    spec = load_spec(path)
    plant = build_model(spec)
    truth = None
    model = plant
    if spec.scheduling or cover:
        model, cov = (
            schedule_model(plant, spec.scheduling, declared=True)
            if spec.scheduling
            else auto_cover(plant)
        )
        truth = TruePlant(plant, cov.schedule(plant.parameter_names), cov)
    gains = design_at_vertices(model, spec.design)
    options = CheckOptions(gamma=gamma, conditions=conditions, elevate=elevate)
    if refine is not None:
        options = replace(options, refine=refine)
    res = run_check(model, gains, options, truth=truth)
    return {t.name: t for t in res.tests}, res


def test_buck_three_ways():
    """docs/examples.md's table: (E, R) all pairs; (E, 1/R) pairwise; the paper's vertex test."""
    on_r, _ = _run("specs/buck.yaml", conditions="all_pairs")
    on_rho, res_rho = _run("specs/buck_inv_r.yaml", conditions="pairwise")
    assert on_r["closed_loop_qs"].conditions == "all_pairs"
    assert on_rho["closed_loop_qs"].conditions == "pairwise"
    for t in (on_r, on_rho):
        assert t["closed_loop_qs"].status == "certified"
        assert t["closed_loop_qs"].grid.passed
        assert t["l2_gain"].grid_gamma_min.passed
    g_r = on_r["l2_gain"].gamma_min.gamma
    g_rho = on_rho["l2_gain"].gamma_min.gamma
    g_vertex = on_r["l2_gain.paper_vertex"].gamma_min.gamma
    assert g_r == pytest.approx(423.34, rel=2e-3)
    assert g_rho == pytest.approx(212.0, rel=2e-3)
    assert g_vertex == pytest.approx(21.96, rel=2e-3)
    gamma_frozen = on_r["l2_gain"].conservatism.gamma_frozen
    assert gamma_frozen < g_vertex < g_rho < g_r  # the frozen bound is a lower bound
    assert res_rho.covering is not None and res_rho.covering.coordinates == ("E", "rho")


@pytest.mark.parametrize(
    ("elevate", "lmis", "expected"), [(0, 9, 212.0), ({"E": 30}, 99, 24.38), (0, 100, 22.11)]
)
def test_buck_three_ways_bernstein_rows(elevate, lmis, expected):
    """The Bernstein rows of docs/examples.md: degree 2, elevation 30 in E (refinement held
    to their own LMIs), and the default, refined (issue 19) within 100 LMIs."""
    for path in ("specs/buck.yaml", "specs/buck_inv_r.yaml"):
        t, _ = _run(path, elevate=elevate, refine=RefineBudget(max_lmis=lmis, cpu_seconds=1e9))
        qs, l2 = t["closed_loop_qs"], t["l2_gain"]
        assert qs.conditions == l2.conditions == "bernstein"
        assert qs.status == "certified" and qs.grid.passed
        assert l2.grid_gamma_min.passed
        assert l2.gamma_min.gamma == pytest.approx(expected, rel=2e-3)
        assert l2.gamma_min.gamma > l2.conservatism.gamma_frozen


def test_scheduling_changes_the_interpolation_not_the_vertices():
    """rho = 1/R maps the R-vertices onto rho-vertices: same LQR gains, different K(θ)."""
    t_r, _ = _run("specs/buck.yaml")
    t_rho, _ = _run("specs/buck_inv_r.yaml")
    assert t_r["closed_loop_qs"].status == t_rho["closed_loop_qs"].status == "certified"


def test_given_gains_count_is_checked_against_the_scheduling_box(tmp_path):
    text = open("specs/remark_3_1_2.yaml").read()
    text = text.replace(
        "parameters:\n  theta: [0, 1]",
        "parameters:\n  theta: [0, 1]\n  phi: [1, 2]\nscheduling:\n  s: 'phi**2'",
    )
    text = text.replace("A: [[0, 0], [0, 0]]", "A: [[0, 'phi**2'], ['theta/100', 0]]")
    (tmp_path / "g.yaml").write_text(text)
    res = CliRunner().invoke(app, ["design", str(tmp_path / "g.yaml")])
    assert res.exit_code == 2
    assert "design.gains" in res.output and "expected 4" in res.output


def test_check_cover_on_the_shipped_buck_spec_runs_the_main_job():
    """The augmented (tracking3) design is another controller: its failure is reported only."""
    res = CliRunner().invoke(app, ["check", "specs/buck.yaml", "--cover", "--json"])
    assert res.exit_code == 1, res.output
    import json

    report = json.loads(res.stdout)
    assert report["covering"]["coordinates"] == ["E", "rho_1"]
    assert report["augmented"]["counts_toward_verdict"] is False


# -- issue 13 (8): affine images share one fictitious parameter; the count is bounded --

MULTIPLES = """
name: multiples
parameters: {E: [1, 2], R: [1, 3]}
states: [x1, x2, x3]
inputs: [u]
model:
  A: [["-1/(E+R)", "2/(2*E+2*R)", "3/(3*E+3*R)"],
      ["E/(4*E+4*R)", "-5/(5*E+5*R)", "1/(6*E+6*R) - 1"],
      ["7/(-7*E-7*R)", "-1", "R/(8*E+8*R)"]]
  B: [["1/(9*E+9*R)"], ["1/(10*E+10*R)"], ["1 + 1/(11*E+11*R) + 1/(12*E+12*R)"]]
design: {method: lqr}
"""


@pytest.mark.parametrize("path", ["sympy", "exact"])
def test_affine_images_share_one_fictitious_parameter(path):
    model = build_model(parse_spec(MULTIPLES, file="m.yaml"))
    if path == "sympy":  # the model as the loader's sympy fallback gives it
        model = replace(model, exact=None)
    assert len(nonmultiaffine_factors(model)) == 12  # before issue 13: 2^14 vertices
    new, cov = auto_cover(model)
    assert [f.name for f in cov.fictitious] == ["rho_1"]
    # sympy's factors are 1/(k*E + k*R), eleven affine images of the first; the exact
    # entries are reduced with a monic denominator, so they are one factor, 1/(E + R)
    assert cov.n_vertices == 8 and len(cov.merged) == (11 if path == "sympy" else 0)
    assert all(d.kind in ("constant", "affine", "multi_affine") for d in new.dependence.values())
    if path == "sympy":
        back = {sympy.Symbol(f.name, real=True): f.expression for f in cov.fictitious}
        for name in ("A", "B"):
            diff = (new.matrices[name].xreplace(back) - model.matrices[name]).applyfunc(
                sympy.cancel
            )
            assert diff == sympy.zeros(*diff.shape)
    else:  # ρ_1 = 1/(E + R) substituted back, in exact arithmetic, gives the plant
        for name in ("A", "B"):
            for mine, theirs in zip(new.exact[name], model.exact[name], strict=True):
                assert _substituted(mine, cov, model.parameter_names) == theirs
    # the schedule maps true θ into the extended box
    theta = np.array([[1.0, 1.0], [2.0, 3.0], [1.5, 2.0]])
    xi = cov.schedule(model.parameter_names)(theta)
    assert np.all(xi >= new.polytope.lower) and np.all(xi <= new.polytope.upper)
    assert ("merged_factors" in cov.as_dict()) == (path == "sympy")


def _substituted(entry, cov, names):
    """An exact entry over ξ with each ρ_k replaced by its exact definition in θ."""
    from fractions import Fraction

    from lpvtool.numerics.exact import exact_number, exact_symbol

    values = {k: exact_symbol(k, names) for k in cov.kept}
    values |= {f.name: f.expression for f in cov.fictitious}
    total = exact_number(Fraction(0), names)
    assert entry.den.is_one()  # multi-affine in ξ: a polynomial
    for monom, coeff in zip(entry.num.monoms(), entry.num.coeffs(), strict=True):
        term = exact_number(Fraction(int(coeff.p), int(coeff.q)), names)
        for gen, e in zip(entry.names, monom, strict=True):
            if e:
                term = term * values[gen] ** int(e)
        total = total + term
    return total


def test_affine_image_is_exact_or_none():
    assert affine_image(3 / (2 * E + 2 * R) + 1, 1 / (E + R), (E, R)) == (sympy.Rational(3, 2), 1)
    assert affine_image(2 * sympy.sin(TH) - 5, sympy.sin(TH), (TH,)) == (2, -5)
    assert affine_image(1 / (E + R) ** 2, 1 / (E + R), (E, R)) is None
    assert affine_image(sympy.sin(TH), sympy.cos(TH), (TH,)) is None


def test_images_in_one_product_keep_their_own_parameters():
    text = """
name: prod
parameters: {E: [1, 2], R: [1, 3]}
states: [x1]
inputs: [u]
model: {A: [["-sqrt(E+R)*sqrt(2*E+2*R) - sqrt(2*E+2*R) - 1"]], B: [[1]]}
design: {method: lqr}
"""
    model = build_model(parse_spec(text, file="p.yaml"))
    assert affine_image(sympy.sqrt(2 * E + 2 * R), sympy.sqrt(E + R), (E, R)) is not None
    new, cov = auto_cover(model)
    assert len(cov.fictitious) == 2 and not cov.merged  # merged, they would give ρ²
    assert all(d.kind in ("constant", "affine", "multi_affine") for d in new.dependence.values())


def test_too_many_covering_parameters_are_refused_before_work(tmp_path):
    factors = " + ".join(f"sin({k}*E)" for k in range(1, 12))  # 11 independent factors
    text = f"""
name: many
parameters: {{E: [0, 1]}}
states: [x1]
inputs: [u]
model: {{A: [["-1 - ({factors})"]], B: [[1]]}}
design: {{method: lqr}}
"""
    path = tmp_path / "many.yaml"
    path.write_text(text)
    res = CliRunner().invoke(app, ["vertices", "--cover", str(path)])
    assert res.exit_code == 2
    assert "covering" in res.output and "2^11" in res.output and "--max-lmis" in res.output


def test_unbounded_factor_names_the_entry_that_uses_it(tmp_path):
    text = """
name: u
parameters: {R: [1, 3]}
states: [x1]
inputs: [u]
model: {A: [["-1/(R-1)"]], B: [[1]]}
design: {method: lqr}
"""
    path = tmp_path / "u.yaml"
    path.write_text(text)
    res = CliRunner().invoke(app, ["vertices", "--cover", str(path)])
    assert res.exit_code == 2
    assert f"{path}:6:" in res.output and "model.A[0][0]" in res.output
    assert "'-1/(R-1)'" in res.output
