"""Parameter-dependent Lyapunov functions with rate bounds, and the frozen H∞ peak.

- rate bounds and P(θ): interpolation, Ṗ against finite differences, affine coefficients;
- the midpoint-radius enclosures used by the verification enclose exact arithmetic;
- the buck converter (the spec's LQR design): the frozen peak is found (≥ 10.0 at E ≈ 2,
  R = 0.1); rate 0 proves γ ≤ 11, |Ė| ≤ 2e5, |Ṙ| ≤ 1.45e4 proves γ ≤ 12, large rates are
  back at the common-P value (≤ 25);
- on random plants: rate 0 never worse than a common P (same cells), and no γ below the
  frozen lower bound (that would be a bug);
- a certified P(θ) held against a dense grid of θ × θ̇ of the true plant;
- a peer: an independent CVXPY formulation of the same relaxation (sympy expansion of the
  conditions, Bernstein coefficients from scratch) gives the same γ, at rate 0 and at a rate.
"""

from __future__ import annotations

import json
from fractions import Fraction
from itertools import product
from math import comb

import cvxpy as cp
import numpy as np
import peers_cvxpy as peer
import pytest
import sympy

from lpvtool.analysis.frozen_peak import frozen_peak
from lpvtool.analysis.grid import grid_data
from lpvtool.design import design_at_vertices
from lpvtool.lmi.pdlf.coefficients import Ball
from lpvtool.lmi.pdlf.solve import (
    ParameterDependentP,
    RateBox,
    check_pdlf_on_grid,
    solve_pdlf,
    verify_pdlf,
)
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec, parse_spec

ALL = ("A", "B", "C", "D", "Bw", "Dw")
RATES = ((-2e5, 2e5), (-1.45e4, 1.45e4))  # |Ė| ≤ 2e5 V/s, |Ṙ| ≤ 1.45e4 Ω/s


@pytest.fixture(scope="module")
def buck():
    spec = load_spec("specs/buck.yaml")
    model = build_model(spec)
    return model, design_at_vertices(model, spec.design).K


# --- types ----------------------------------------------------------------------------------


def test_rate_box_vertices_scaling_and_text():
    r = RateBox(("E", "R"), ((-2.0, 2.0), None))
    assert r.bounded == (0,)
    assert r.vertices((0,)).tolist() == [[-2.0, 0.0], [2.0, 0.0]]
    assert r.vertices(()).tolist() == [[0.0, 0.0]]
    assert r.scaled(0.5).bounds == ((-1.0, 1.0), None)
    assert "R arbitrarily fast" in r.describe() and "|dE/dt| ≤ 2/s" in r.describe()
    assert RateBox.frozen(("E",)).describe() == "E constant"
    assert RateBox.arbitrary(("E", "R")).arbitrary_rates
    assert r.as_dict() == {"E": [-2.0, 2.0], "R": None}
    with pytest.raises(ValueError, match="lo ≤ hi"):
        RateBox(("E",), ((1.0, -1.0),))
    with pytest.raises(ValueError):
        RateBox(("E",), ())
    with pytest.raises(ValueError):
        r.scaled(-1.0)


def _random_P(rng, q, depends, n=3):
    V = []
    for _ in range(2 ** len(depends)):
        M = rng.normal(size=(n, n))
        V.append(M @ M.T + n * np.eye(n))
    lo = rng.uniform(-2, 0, size=q)
    hi = lo + rng.uniform(0.5, 3, size=q)
    return ParameterDependentP(
        tuple(f"p{k}" for k in range(q)), lo, hi, depends, np.array(V), "multiaffine"
    )


@pytest.mark.parametrize("seed", range(4))
def test_P_interpolates_and_its_rate_term_is_the_time_derivative(seed):
    rng = np.random.default_rng(seed)
    q = 3
    P = _random_P(rng, q, (0, 2))
    # vertex values at the sub-box vertices (bit j ↔ depends[j]), for any value of p1
    for b in range(4):
        th = P.lower.copy()
        th[1] = rng.uniform(P.lower[1], P.upper[1])
        if b & 1:
            th[0] = P.upper[0]
        if b & 2:
            th[2] = P.upper[2]
        assert np.allclose(P.at(th), P.vertex_values[b])
    th = P.lower + rng.uniform(0.1, 0.9, size=q) * (P.upper - P.lower)
    rate = rng.normal(size=q)
    h = 1e-6
    fd = (P.at(th + h * rate) - P.at(th - h * rate)) / (2 * h)
    assert np.allclose(P.rate_term(th, rate), fd, rtol=1e-6, atol=1e-6)
    many = np.stack([th, th])
    assert P.rate_term(many, rate).shape == (2, 3, 3)


def test_a_common_P_is_affine_with_no_slopes():
    """A P that depends on no parameter (--lyapunov common) reports as constant, not a crash."""
    P0 = np.array([[2.0, 0.5], [0.5, 1.0]])
    P = ParameterDependentP(
        ("E", "R"), np.array([0.0, 0.1]), np.array([40.0, 3.0]), (), P0[None], "common"
    )
    P0_got, slopes = P.affine_coefficients()
    assert np.array_equal(P0_got, P0) and slopes == {}
    assert P.as_dict()["depends_on"] == []


def test_affine_coefficients_round_trip():
    rng = np.random.default_rng(7)
    lo, hi = np.array([0.0, 0.1]), np.array([40.0, 3.0])
    P0, P1, P2 = (rng.normal(size=(2, 2)) for _ in range(3))
    P0, P1, P2 = P0 @ P0.T + 5 * np.eye(2), 0.01 * (P1 + P1.T), 0.1 * (P2 + P2.T)
    verts = [
        P0 + (hi[0] if b & 1 else lo[0]) * P1 + (hi[1] if b & 2 else lo[1]) * P2 for b in range(4)
    ]
    P = ParameterDependentP(("E", "R"), lo, hi, (0, 1), np.array(verts), "affine")
    got = P.affine_coefficients()
    assert got is not None
    assert np.allclose(got[0], P0) and np.allclose(got[1]["E"], P1) and np.allclose(got[1]["R"], P2)
    th = np.array([13.0, 1.7])
    assert np.allclose(P.at(th), P0 + 13.0 * P1 + 1.7 * P2)
    assert np.allclose(P.rate_term(th, np.array([3.0, -2.0])), 3.0 * P1 - 2.0 * P2)


@pytest.mark.parametrize("seed", range(5))
def test_ball_arithmetic_encloses_exact_results(seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(3, 3)) * 10.0 ** rng.integers(-8, 8, size=(3, 3))
    B = rng.normal(size=(3, 2))
    s = float(rng.normal())
    ball = (Ball(A).matmul(Ball(B)) * Ball(s) + Ball(B)) * (-1.0)
    exact = [
        [
            -(
                sum(Fraction(A[i, k]) * Fraction(B[k, j]) for k in range(3)) * Fraction(s)
                + Fraction(B[i, j])
            )
            for j in range(2)
        ]
        for i in range(3)
    ]
    for i, j in product(range(3), range(2)):
        assert abs(Fraction(ball.mid[i, j]) - exact[i][j]) <= Fraction(ball.rad[i, j])


# --- the buck converter ---------------------------------------------------------------------


def test_frozen_peak_finds_the_buck_peak(buck):
    model, K = buck
    peak = frozen_peak(model, K)
    assert peak.stable
    assert peak.lower >= 10.0  # the grid alone gives 8.02 at (E = 4, R = 0.1)
    assert peak.grid_lower == pytest.approx(8.0239, rel=1e-3)
    assert peak.lower >= peak.grid_lower
    assert 1.5 <= peak.at["E"] <= 2.5
    assert peak.at["R"] == pytest.approx(0.1)


def test_buck_rate_zero_proves_gamma_below_11(buck):
    model, K = buck
    names = model.parameter_names
    res = solve_pdlf(model, K, RateBox.frozen(names), family="brl", form="affine", cells=(16, 1))
    assert res.status == "certified", res.message
    peak = frozen_peak(model, K).lower
    assert res.gamma is not None and res.gamma <= 11.0
    assert res.gamma >= peak  # below the frozen peak would be a bug
    assert "E constant, R constant" in res.message
    again = verify_pdlf(model, K, res.rates, res.P, family="brl", gamma=res.gamma, cells=res.cells)
    assert again.verified
    # soundness: below the frozen peak no P(θ) can verify, this one included
    low = verify_pdlf(model, K, res.rates, res.P, family="brl", gamma=0.95 * peak, cells=res.cells)
    assert not low.verified


def test_buck_bounded_rates_prove_gamma_below_12_and_large_rates_fall_back(buck):
    model, K = buck
    names = model.parameter_names
    rates = RateBox(names, RATES)
    res = solve_pdlf(model, K, rates, family="brl", form="affine", cells=(16, 1))
    assert res.status == "certified", res.message
    assert res.gamma is not None and res.gamma <= 12.0
    assert "|dE/dt| ≤ 200000/s" in res.message
    common = solve_pdlf(model, K, RateBox.arbitrary(names), family="brl", cells=(16, 1))
    assert common.status == "certified" and common.form == "common"
    assert common.gamma is not None and common.gamma <= 25.0
    assert res.gamma <= common.gamma
    assert "arbitrarily fast" in common.message


def test_certified_pdlf_holds_on_a_dense_grid_of_theta_and_rates(buck):
    model, K = buck
    names = model.parameter_names
    rates = RateBox(names, RATES)
    res = solve_pdlf(model, K, rates, family="brl", form="affine", cells=(4, 1))
    assert res.status == "certified", res.message
    g = grid_data(model, K, 41)
    loop = (g.A, g.Bw, g.C, g.Dw)
    assert check_pdlf_on_grid(model, g.theta, loop, res).passed
    # independent of the product's check: every vertex, the centre and random interior rates
    rng = np.random.default_rng(0)
    samples = [np.array([e, r]) for e, r in product(*RATES)] + [np.zeros(2)]
    samples += [rng.uniform([lo for lo, _ in RATES], [hi for _, hi in RATES]) for _ in range(4)]
    P = res.P.at(g.theta)
    for rate in samples:
        Pdot = res.P.rate_term(g.theta, np.broadcast_to(rate, g.theta.shape))
        for k in range(len(g.theta)):
            A, Bw, C, Dw = g.A[k], g.Bw[k], g.C[k], g.Dw[k]
            F = np.block(
                [
                    [A.T @ P[k] + P[k] @ A + Pdot[k], P[k] @ Bw, C.T],
                    [Bw.T @ P[k], -(res.gamma**2) * np.eye(1), Dw.T],
                    [C, Dw, -np.eye(2)],
                ]
            )
            d = 1 / np.sqrt(np.abs(np.diag(F)))
            assert np.linalg.eigvalsh(d[:, None] * F * d[None, :])[-1] < 1e-9, (g.theta[k], rate)


def test_lyapunov_and_lq_forms_on_buck(buck):
    model, K = buck
    names = model.parameter_names
    rates = RateBox(names, RATES)
    qs = solve_pdlf(model, K, rates, family="lyapunov", form="affine")
    assert qs.status == "certified", qs.message
    lq0 = solve_pdlf(model, K, RateBox.frozen(names), family="lq", form="affine", cells=(2, 1))
    lqc = solve_pdlf(model, K, RateBox.arbitrary(names), family="lq", cells=(2, 1))
    assert lq0.status == "certified" and lqc.status == "certified", (lq0.message, lqc.message)
    assert lq0.cost_bound <= lqc.cost_bound * (1 + 1e-4)
    assert all(np.linalg.eigvalsh(Pb)[-1] <= lq0.cost_bound for Pb in lq0.P.vertex_values)


def test_multiaffine_is_never_worse_than_affine(buck):
    model, K = buck
    names = model.parameter_names
    aff = solve_pdlf(model, K, RateBox.frozen(names), family="brl", form="affine", cells=(2, 1))
    mul = solve_pdlf(
        model, K, RateBox.frozen(names), family="brl", form="multiaffine", cells=(2, 1)
    )
    assert aff.status == mul.status == "certified"
    assert mul.gamma <= aff.gamma * (1 + 1e-4)


def test_adaptive_refinement_improves_monotonically(buck):
    model, K = buck
    names = model.parameter_names
    once = solve_pdlf(model, K, RateBox.frozen(names), family="brl", form="affine")
    refined = solve_pdlf(model, K, RateBox.frozen(names), family="brl", form="affine", refine=3)
    assert refined.status == "certified"
    assert refined.gamma <= once.gamma
    assert len(refined.cells) > 1


# --- random plants --------------------------------------------------------------------------


def _plant_text(seed):
    """A random multi-affine plant with θ-dependent B and a C, D output; LQR at the vertices."""
    rng = np.random.default_rng(seed)
    q = int(rng.choice([1, 2]))
    names = [f"p{k}" for k in range(q)]

    def aff(scale, const=0.0):
        c = [round(float(x), 3) for x in rng.normal(scale=scale, size=q + 1)]
        c[0] += const
        return (
            '"'
            + " + ".join([f"({c[0]})"] + [f"({c[k + 1]})*{n}" for k, n in enumerate(names)])
            + '"'
        )

    A = [[aff(0.4, -1.0), aff(0.4, 1.0)], [aff(0.4, -1.0), aff(0.4, -0.5)]]
    B = [[aff(0.2, 0.3)], [aff(0.2, 1.0)]]
    rows = lambda M: "[" + ", ".join("[" + ", ".join(r) + "]" for r in M) + "]"  # noqa: E731
    params = ", ".join(f"{n}: [0, 1]" for n in names)
    return f"""
name: random
parameters: {{{params}}}
states: [x0, x1]
inputs: [u]
outputs: [z0, z1]
disturbances: [w]
model:
  A: {rows(A)}
  B: {rows(B)}
  C: [[1, 0], [0, 1]]
  D: [[0], [0]]
  Bw: [[0], [1]]
  Dw: [[0], [0]]
design: {{method: lqr, Q: identity, R: 1}}
"""


@pytest.mark.parametrize("seed", range(5))
def test_rate_zero_is_never_worse_than_common_nor_below_the_frozen_bound(seed):
    spec = parse_spec(_plant_text(seed))
    model = build_model(spec)
    K = design_at_vertices(model, spec.design).K
    names = model.parameter_names
    common = solve_pdlf(model, K, RateBox.arbitrary(names), family="brl", cells=2)
    frozen = solve_pdlf(model, K, RateBox.frozen(names), family="brl", form="affine", cells=2)
    peak = frozen_peak(model, K, per_axis=6)
    assert peak.stable
    if common.status == "certified":
        assert frozen.status == "certified", frozen.message
        assert frozen.gamma <= common.gamma * (1 + 1e-4)
    for res in (common, frozen):
        if res.status == "certified":
            assert res.gamma >= peak.lower * (1 - 1e-9), (res.gamma, peak.lower)


# --- peer: an independent CVXPY formulation of the same relaxation ----------------------------


def _peer_gamma(model, K, cuts_E, rates):
    """min γ of the same relaxation, formulated from scratch with sympy and CVXPY.

    P(θ) = P0 + E P1 + R P2; on each cell [E_a, E_b] × [R_lo, R_hi] the conditions
    R·[[A_clᵀP + P A_cl + Ṗ, P B_w, C_clᵀ], [·, −γ I, D_wᵀ], [·, ·, −γ I]] (P = γ-scaled, the
    form linear in (P, γ)) are expanded in λ, and their Bernstein coefficients of degree
    (3, 3) are b_c = Σ_{j ≤ c} Π_k C(c_k, j_k)/C(3, j_k) a_j.  Data are conditioned by
    x = T x̃, τ = c t (peers_cvxpy.conditioning); nothing of lpvtool.lmi is used.
    """
    E, R = model.symbols
    lo, hi = model.polytope.lower, model.polytope.upper
    # conditioning from the closed loop at the four vertices
    loops = []
    for v in model.polytope.vertices:
        i = [int(x) for x in (v == hi)]
        Kv = K[i[0] + 2 * i[1]]
        A = model.evaluate("A", v) - model.evaluate("B", v) @ Kv
        loops.append(
            peer.Loop(A, model.evaluate("Bw", v), model.evaluate("C", v), model.evaluate("Dw", v))
        )
    T, c = peer.conditioning(loops)
    Ti = sympy.Matrix(np.diag(1 / np.diag(T)).tolist()).applyfunc(sympy.nsimplify)
    Ts = sympy.Matrix(T.tolist()).applyfunc(sympy.nsimplify)
    cs = sympy.nsimplify(c)
    ps = sympy.symbols("p0:9")
    g = sympy.Symbol("g")
    Pm = [
        sympy.Matrix([[ps[3 * k], ps[3 * k + 1]], [ps[3 * k + 1], ps[3 * k + 2]]]) for k in range(3)
    ]
    lam = sympy.symbols("l0:2")
    constraints = []
    variables = {s: cp.Variable() for s in (*ps, g)}

    def lin(expr):
        expr = sympy.expand(expr)
        out = float(expr.subs({s: 0 for s in variables}))
        for s, v in variables.items():
            k = expr.coeff(s)
            if k != 0:
                out = out + float(k) * v
        return out

    rate_vertices = list(product(*[sorted({a, b}) for a, b in rates]))
    for a_E, b_E in zip(cuts_E[:-1], cuts_E[1:], strict=True):
        th = {
            E: sympy.Rational(a_E) + (sympy.Rational(b_E) - sympy.Rational(a_E)) * lam[0],
            R: sympy.Rational(float(lo[1]))
            + (sympy.Rational(float(hi[1])) - sympy.Rational(float(lo[1]))) * lam[1],
        }
        # α of eq. (8) over the full box
        x = [
            (th[E] - sympy.Rational(float(lo[0]))) / sympy.Rational(float(hi[0] - lo[0])),
            (th[R] - sympy.Rational(float(lo[1])))
            / (sympy.Rational(float(hi[1])) - sympy.Rational(float(lo[1]))),
        ]
        alpha = [(x[0] if i & 1 else 1 - x[0]) * (x[1] if i & 2 else 1 - x[1]) for i in range(4)]
        Kth = sum(
            (
                a * sympy.Matrix(K[i].tolist()).applyfunc(sympy.Rational)
                for i, a in enumerate(alpha)
            ),
            sympy.zeros(1, 2),
        )
        M = {n: sympy.Matrix(model.matrices[n]).xreplace(th) for n in ALL}
        Acl = Ti * (M["A"] - M["B"] * Kth) * Ts / cs
        Bw = Ti * M["Bw"] / cs
        Ccl = (M["C"] - M["D"] * Kth) * Ts
        Dw = M["Dw"]
        P = Pm[0] + th[E] * Pm[1] + th[R] * Pm[2]
        for rv in rate_vertices:
            Pdot = (sympy.Rational(rv[0]) * Pm[1] + sympy.Rational(rv[1]) * Pm[2]) / cs
            d = th[R]
            blocks = sympy.BlockMatrix(
                [
                    [Acl.T * P + P * Acl + Pdot, P * Bw, Ccl.T],
                    [Bw.T * P, -g * sympy.eye(1), Dw.T],
                    [Ccl, Dw, -g * sympy.eye(2)],
                ]
            ).as_explicit()
            F = (d * blocks).applyfunc(lambda e: sympy.expand(sympy.cancel(e)))
            size = F.shape[0]
            coeffs = {cc: [[0] * size for _ in range(size)] for cc in product(range(4), range(4))}
            for i, j in product(range(size), range(size)):
                if j < i:
                    continue
                poly = sympy.Poly(F[i, j], *lam)
                for cc in coeffs:
                    b = sum(
                        (
                            coef
                            * sympy.Rational(comb(cc[0], jj[0]), comb(3, jj[0]))
                            * sympy.Rational(comb(cc[1], jj[1]), comb(3, jj[1]))
                            for jj, coef in poly.terms()
                            if jj[0] <= cc[0] and jj[1] <= cc[1]
                        ),
                        sympy.Integer(0),
                    )
                    coeffs[cc][i][j] = coeffs[cc][j][i] = lin(b)
            for rows in coeffs.values():
                constraints.append(cp.bmat(rows) << -1e-7 * np.eye(size))
    for vE, vR in product((lo[0], hi[0]), (lo[1], hi[1])):
        Pv = Pm[0] + sympy.Rational(float(vE)) * Pm[1] + sympy.Rational(float(vR)) * Pm[2]
        constraints.append(
            cp.bmat([[lin(Pv[i, j]) for j in range(2)] for i in range(2)]) >> 1e-7 * np.eye(2)
        )
    problem = cp.Problem(cp.Minimize(variables[g]), constraints)
    peer._solve(problem)
    return float(variables[g].value)


@pytest.mark.parametrize("rates", [((0, 0), (0, 0)), RATES], ids=["rate0", "rates"])
def test_peer_cvxpy_gives_the_same_pdlf_gamma_on_buck(buck, rates):
    model, K = buck
    ours = solve_pdlf(
        model, K, RateBox(model.parameter_names, rates), family="brl", form="affine", cells=(2, 1)
    )
    assert ours.status == "certified", ours.message
    theirs = _peer_gamma(model, K, [0, 20, 40], rates)
    # the same optimum, up to the solvers' accuracy; ours is the verified (never lower) one
    assert theirs == pytest.approx(ours.gamma, rel=5e-3), (theirs, ours.gamma)
    assert ours.gamma >= theirs * (1 - 1e-3)


# --- spec: rate bounds, and simulate's warning ---------------------------------------------


BUCK_RATES = "tests/data/pdlf/buck_rates.yaml"


def _buck_with(entry_E):
    text = open("specs/buck.yaml", encoding="utf-8").read()
    return text.replace("  E: [0, 40]", f"  E: {entry_E}")


def test_spec_reads_rate_bounds():
    spec = load_spec(BUCK_RATES)
    assert [p.rate for p in spec.parameters] == [(-2e5, 2e5), (-1.45e4, 1.45e4)]
    assert parse_spec(_buck_with("{range: [0, 40], rate: [-1, 3]}")).parameters[0].rate == (-1, 3)
    plain = parse_spec(_buck_with("[0, 40]")).parameters[0]
    assert plain.rate is None and (plain.lower, plain.upper) == (0.0, 40.0)
    assert parse_spec(_buck_with("{range: [0, 40]}")).parameters[0].rate is None


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ("{range: [0, 40], rate: -1}", "parameters.E.rate: expected a rate bound r ≥ 0"),
        ("{range: [0, 40], rate: [2, 1]}", "parameters.E.rate: expected lo ≤ hi"),
        ("{range: [0, 40], rate: [1, 2, 3]}", "found a list of 3"),
        ("{range: [0, 40], rat: 1}", "did you mean 'rate'"),
        ("{rate: 1}", "missing required key 'range'"),
        ("{range: [40, 0], rate: 1}", "expected min < max"),
    ],
)
def test_spec_rate_errors_are_located(entry, message):
    from lpvtool.errors import SpecError

    with pytest.raises(SpecError, match=message.replace("[", r"\[").replace("]", r"\]")) as err:
        parse_spec(_buck_with(entry))
    assert ":14:" in str(err.value)  # the line of E in specs/buck.yaml


def test_simulate_warns_when_theta_breaks_the_declared_rates():
    from lpvtool.pipeline.run import prepare
    from lpvtool.pipeline.simulate import simulate_spec

    spec = load_spec(BUCK_RATES)
    prepared = prepare(spec, BUCK_RATES)
    # tracking1 steps E and R: an infinite rate; regulation's sines stay within the bounds
    (steps,) = simulate_spec(prepared, names=["tracking1"])
    assert any("jumps (a step)" in w and "rate-bounded" in w for w in steps.all_warnings)
    (sines,) = simulate_spec(prepared, names=["regulation"])
    assert not any("rate" in w for w in sines.all_warnings)
    # the same run with the plain spec (no rate bounds) says nothing about rates
    plain = prepare(load_spec("specs/buck.yaml"), "specs/buck.yaml")
    (free,) = simulate_spec(plain, names=["tracking1"])
    assert not any("rate-bounded" in w for w in free.all_warnings)


# --- check: the rate-bounded rows, the sweep, the options -----------------------------------


SMALL = "tests/data/pdlf/small_rates.yaml"


def _cli(*args):
    from typer.testing import CliRunner

    from lpvtool.cli import app

    return CliRunner().invoke(app, list(args))


def test_check_reports_rate_bounded_rows_that_assume_the_rates(tmp_path):
    res = _cli("check", SMALL, "--json", "--rates", "0,1", "--plot", str(tmp_path / "s.png"))
    assert res.exit_code in (0, 1, 3), res.output
    report = json.loads(res.stdout)
    rb = report["rate_bounded"]
    assert rb["counted_in_verdict"] is False
    assert rb["rates_assumed"] == {"p": [-0.5, 0.5]}
    names = [t["name"] for t in rb["tests"]]
    assert names == ["closed_loop_qs.rate_bounded", "lq_cost.rate_bounded", "l2_gain.rate_bounded"]
    peak = rb["frozen_peak"]["lower_bound"]
    for t in rb["tests"]:
        assert t["status"] == "certified", t["message"]
        assert t["rates_assumed"] == {"p": [-0.5, 0.5]}
        assert "|dp/dt| ≤ 0.5/s" in t["message"]
        assert t["grid"]["passed"]
    l2 = rb["tests"][2]
    assert l2["gamma"] >= peak
    # the sweep: frozen θ, the declared rates, and arbitrarily fast θ (a common P)
    points = report["rate_sweep"]["points"]
    assert [p["scale"] for p in points] == [0.0, 1.0, "inf"]
    assert points[-1]["rates_assumed"] == {"p": None}
    assert points[0]["gamma"] <= points[-1]["gamma"] * (1 + 1e-3)
    assert all(p["gamma"] >= peak for p in points)
    # never worse than the quadratic (common Q) certificate of the main l2_gain test
    (main_l2,) = [t for t in report["tests"] if t["name"] == "l2_gain"]
    if main_l2.get("gamma_min") is not None:
        assert points[0]["gamma"] <= main_l2["gamma_min"] * (1 + 1e-4)
        assert l2["gamma"] <= main_l2["gamma_min"] * (1 + 1e-4)
    assert (tmp_path / "s.png").read_bytes()[:4] == b"\x89PNG"
    # the verdict of the arbitrary-rate tests is what it is without rate bounds
    plain = tmp_path / "plain.yaml"
    plain.write_text(
        open(SMALL, encoding="utf-8").read().replace("{range: [0, 1], rate: 0.5}", "[0, 1]"),
        encoding="utf-8",
    )
    base = json.loads(_cli("check", str(plain), "--json").stdout)
    assert "rate_bounded" not in base
    assert base["verdict"] == report["verdict"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("specs/buck.yaml", "--rates", "0,1"), "declares none"),
        ((SMALL, "--rates", "0,x"), "expected comma-separated numbers"),
        ((SMALL, "--rates", "-1"), "must be ≥ 0"),
        ((SMALL, "--plot", "a.png"), "give --rates too"),
        ((SMALL, "--rates", "1", "--plot", "a.pdf"), "expected a .png or .svg"),
        ((SMALL, "--lyapunov", "quadratic"), "expected common, affine or multiaffine"),
    ],
)
def test_check_rate_options_are_usage_errors(args, message):
    res = _cli("check", *args)
    assert res.exit_code == 2, res.output
    assert message in res.output


def test_fast_ball_data_enclose_the_interval_coefficients(buck):
    """The verification's float enclosures contain the 170-bit interval coefficients."""
    from lpvtool.lmi.pdlf import coefficients as pc

    model, K = buck
    rv = np.array([[a, b] for a in RATES[0] for b in RATES[1]])
    for lo, hi in pc.tensor_cells(model, [3, 1])[:2]:
        piece = pc.piece(model, K, (0, 1), matrices=ALL, lower=lo, upper=hi)
        fast = pc.ball_coefficient_data(piece.loop, (0, 1), rv, piece.widths, elevate=0)
        slow = pc.to_balls(pc.coefficient_data(piece.loop, (0, 1), rv, piece.widths, elevate=0))

        def inside(x, y):
            assert np.all(np.abs(x.mid - y.mid) + x.rad <= y.rad * (1 + 1e-12) + 1e-300)

        for k in range(len(slow.indices)):
            inside(slow.C[k], fast.C[k])
            inside(slow.d[k], fast.d[k])
            for b in range(4):
                inside(slow.NA[k][b], fast.NA[k][b])
                inside(slow.NB[k][b], fast.NB[k][b])
                for r in range(len(rv)):
                    inside(slow.rate[r][k][b], fast.rate[r][k][b])


def test_P_depends_only_on_the_rate_bounded_parameters(buck):
    model, K = buck
    names = model.parameter_names
    res = solve_pdlf(model, K, RateBox(names, (RATES[0], None)), family="lyapunov", cells=(2, 1))
    assert res.status == "certified", res.message
    assert res.P.depends == (0,) and len(res.P.vertex_values) == 2
    assert "R arbitrarily fast" in res.message
    assert res.rates.bounds[1] is None


def test_rate_tests_run_on_a_covering_with_the_rates_of_its_coordinates():
    """--cover: P and K are functions of ξ = f(θ); ξ̇ is bounded by the chain rule (R1)."""
    from lpvtool.pipeline.run import RateRequest, check_options, check_spec, prepare

    prepared = prepare(load_spec(BUCK_RATES), BUCK_RATES, cover=True)
    assert prepared.truth is not None
    coords = list(prepared.truth.covering.coordinates)
    run = check_spec(prepared, check_options(prepared, grid=0), rates=RateRequest(refine=0))
    rb = run.report["rate_bounded"]
    assert rb["tests"] and "chain rule" in rb["note"]
    assert list(rb["rates_assumed"]) == coords  # the rates of ξ, not of θ
    for t in rb["tests"]:  # whatever they prove, none claims more than its verification
        assert t["status"] != "certified" or t["verification"]["verified"]


def test_rates_through_the_chain_rule_contain_every_rate():
    """(R1): ξ = (E, 1/R) with |Ė| ≤ 3, |Ṙ| ≤ 2 on R ∈ [0.1, 3]: |d(1/R)/dt| ≤ 2/0.1² = 200."""
    import sympy

    from lpvtool.lmi.pdlf.rate_map import rates_through

    E, R = sympy.symbols("E R", real=True)
    box = rates_through(
        ("E", "rho"),
        (E, 1 / R),
        (E, R),
        (0.0, 0.1),
        (40.0, 3.0),
        RateBox(("E", "R"), ((-3.0, 3.0), (-2.0, 2.0))),
    )
    assert box.names == ("E", "rho")
    (elo, ehi), (rlo, rhi) = box.bounds  # type: ignore[misc]
    assert elo <= -3.0 and ehi >= 3.0 and abs(elo + 3.0) < 1e-12
    assert rlo <= -200.0 and rhi >= 200.0 and abs(rhi - 200.0) < 1e-9
    rng = np.random.default_rng(0)
    for _ in range(200):  # every rate an admissible trajectory has lies in the box
        r, r_dot = rng.uniform(0.1, 3.0), rng.uniform(-2.0, 2.0)
        assert rlo <= -r_dot / r**2 <= rhi
    # a coordinate that depends on an arbitrarily fast parameter is arbitrarily fast
    free = rates_through(
        ("rho",),
        (1 / R,),
        (E, R),
        (0.0, 0.1),
        (40.0, 3.0),
        RateBox(("E", "R"), ((-3.0, 3.0), None)),
    )
    assert free.bounds == (None,)
