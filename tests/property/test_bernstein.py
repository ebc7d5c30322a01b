"""Tensor Bernstein forms (lpvtool.lmi.relaxations.bernstein).

Their identities, closed loops, and the relaxation:

- the expansion evaluates back to the polynomial (Σ_c B_c(λ) F_c = F(θ)), for forms built from
  power coefficients, vertex values, products, and for the closed loops of random plants;
- partition of unity and nonnegativity of the basis;
- degree elevation keeps the polynomial and shrinks the coefficients' hull;
- the Tanaka coefficients are means of G_ii or of G_ij + G_ji (rational: convex combinations of
  the G_ij), so any Q that certifies the pairwise (all-pairs) conditions certifies Bernstein;
- interval coefficients enclose the exact ones; elevation never makes γ worse.
"""

from fractions import Fraction
from itertools import product

import numpy as np
import peers_cvxpy as peer
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st
from plants import ALL_PAIRS, PAIRWISE, RATIONAL_SAME_K, VERTEX, conditions_plant

from lpvtool.analysis.refine import RefineBudget
from lpvtool.design import design_at_vertices
from lpvtool.lmi import SolverOptions, solve_lmi, terms_for, verify_certificate
from lpvtool.lmi.families import bounded_real, lyapunov_lmi
from lpvtool.lmi.relaxations.bernstein import (
    bernstein_basis,
    closed_loop_bernstein,
    constant_form,
    from_power_coefficients,
    from_sympy,
    from_vertex_values,
    n_coefficients,
    normalised_coordinates,
)
from lpvtool.plant.model import build_model, common_coordinates
from lpvtool.spec import parse_spec

OPTS = SolverOptions()
ALL = ("A", "B", "C", "D", "Bw", "Dw")
SETTINGS = settings(max_examples=25, deadline=None, derandomize=True)


def _contains(x, y):
    """Whether the ball x contains the rational y, decided exactly (x's bounds are binary)."""

    def exact(b):
        m, e = b.man_exp()
        return sympy.Integer(int(m)) * sympy.Integer(2) ** int(e)

    mid, rad = exact(x.mid()), exact(x.rad())
    return mid - rad <= sympy.Rational(y) <= mid + rad


# --- random plants as specs ----------------------------------------------------------------


def _multi_affine(rng, names, scale=1.0, const=0.0):
    """A random multi-affine expression Σ_S c_S Π_{k∈S} p_k with small rational coefficients."""
    terms = []
    for bits in product((0, 1), repeat=len(names)):
        c = Fraction(int(rng.integers(-4, 5)), 4) * Fraction(scale).limit_denominator(1000)
        if not any(bits):
            c += Fraction(const).limit_denominator(1000)
        if c == 0:
            continue
        factors = [f"({c.numerator}/{c.denominator})"] + [
            n for n, b in zip(names, bits, strict=True) if b
        ]
        terms.append("*".join(factors))
    return " + ".join(terms) if terms else "0"


def random_plant_text(seed, q, n, m, *, rational=False, negative=False):
    """A random plant, multi-affine (or over one common denominator), with B depending on θ."""
    rng = np.random.default_rng(seed)
    names = [f"p{k}" for k in range(q)]
    lows = [int(rng.integers(-2, 2)) for _ in range(q)]
    params = ", ".join(
        f"{p}: [{lo}, {lo + int(rng.integers(1, 3))}]" for p, lo in zip(names, lows, strict=True)
    )
    margin = float(rng.choice([0.5, 1.0, n + 2]))  # a mix of easy and marginal loops
    den = None
    if rational:
        # d = 4 + p0 - lo0 > 0 on the box (or its negative)
        den = f"(4 + {names[0]} - ({lows[0]}))"
        if negative:
            den = f"((-1)*{den})"

    def entry(i, j, *, diag_shift):
        e = _multi_affine(rng, names, scale=0.5, const=diag_shift if i == j else 0.0)
        return f'"({e})/{den}"' if den else f'"{e}"'

    A = [
        [entry(i, j, diag_shift=-margin * (-1 if negative else 1)) for j in range(n)]
        for i in range(n)
    ]
    B = [[entry(i, j, diag_shift=0.0) for j in range(m)] for i in range(n)]
    gains = [
        [[float(Fraction(int(rng.integers(-4, 5)), 8)) for _ in range(n)] for _ in range(m)]
        for _ in range(2**q)
    ]
    rows = lambda M: "[" + ", ".join("[" + ", ".join(r) + "]" for r in M) + "]"  # noqa: E731
    states = ", ".join(f"x{i}" for i in range(n))
    inputs = ", ".join(f"u{i}" for i in range(m))
    return f"""
name: random
parameters: {{{params}}}
states: [{states}]
inputs: [{inputs}]
model:
  A: {rows(A)}
  B: {rows(B)}
  Bw: {rows(B)}
design: {{method: gains, gains: {gains}}}
"""


# --- forms ---------------------------------------------------------------------------------


@given(
    degree=st.lists(st.integers(0, 5), min_size=1, max_size=3),
    lam=st.lists(st.floats(0, 1), min_size=3, max_size=3),
)
def test_partition_of_unity(degree, lam):
    basis = bernstein_basis(degree, lam[: len(degree)])
    assert basis.shape == tuple(d + 1 for d in degree)
    assert np.all(basis >= 0)
    assert basis.sum() == pytest.approx(1.0, abs=1e-12)
    assert n_coefficients(degree) == basis.size


def _power_eval(a, lam):
    """Σ_j a_j λ^j for power coefficients of shape (d_1+1, …, r, c)."""
    out = np.asarray(a, dtype=float)
    for x in lam:
        out = np.tensordot(x ** np.arange(out.shape[0]), out, axes=(0, 0))
    return out


@SETTINGS
@given(
    seed=st.integers(0, 2**31),
    degree=st.lists(st.integers(0, 3), min_size=1, max_size=3),
    k=st.integers(0, 3),
)
def test_expansion_and_elevation_evaluate_back(seed, degree, k):
    rng = np.random.default_rng(seed)
    a = rng.integers(-5, 6, size=(*[d + 1 for d in degree], 2, 2))
    exact = from_power_coefficients(a, arithmetic="exact")
    up = exact.elevate(k)
    assert up.degree == tuple(d + k for d in degree)
    for _ in range(3):
        lam = rng.random(len(degree))
        np.testing.assert_allclose(exact.evaluate(lam), _power_eval(a, lam), atol=1e-9)
        np.testing.assert_allclose(up.evaluate(lam), _power_eval(a, lam), atol=1e-9)
    # the hull of the elevated coefficients lies inside the hull of the original ones (exactly)
    lo = np.min(exact.coefficients.reshape(-1, 2, 2), axis=0)
    hi = np.max(exact.coefficients.reshape(-1, 2, 2), axis=0)
    flat = up.coefficients.reshape(-1, 2, 2)
    assert all(lo[i, j] <= x <= hi[i, j] for c in flat for (i, j), x in np.ndenumerate(c))
    # float and interval arithmetic agree with the exact coefficients
    fl = from_power_coefficients(a.astype(float)).elevate(k)
    np.testing.assert_allclose(fl.coefficients, up.to_float().coefficients, atol=1e-9)
    iv = from_power_coefficients(a.astype(float), arithmetic="interval").elevate(k)
    for x, y in zip(iv.coefficients.ravel(), up.coefficients.ravel(), strict=True):
        assert _contains(x, y)


@SETTINGS
@given(seed=st.integers(0, 2**31), q=st.integers(1, 3))
def test_vertex_values_products_and_sums(seed, q):
    rng = np.random.default_rng(seed)
    lower, upper = np.array([-1.0, 0.5, 2.0])[:q], np.array([1.0, 3.0, 2.5])[:q]
    from lpvtool.plant.polytope import Polytope

    box = Polytope(tuple(f"p{k}" for k in range(q)), lower, upper)
    A, B, K = (
        rng.normal(size=(2**q, 2, 2)),
        rng.normal(size=(2**q, 2, 1)),
        rng.normal(size=(2**q, 1, 2)),
    )
    fA, fB, fK = (from_vertex_values(x) for x in (A, B, K))
    assert fA.degree == (1,) * q
    closed = fA - fB @ fK
    assert closed.degree == (2,) * q
    shift = fA + constant_form(np.eye(2), q)
    for _ in range(4):
        theta = lower + rng.random(q) * (upper - lower)
        lam = normalised_coordinates(lower, upper, theta)
        a, b, k = (box.interpolate(x, theta) for x in (A, B, K))
        np.testing.assert_allclose(fA.evaluate(lam), a, atol=1e-12)
        np.testing.assert_allclose(closed.evaluate(lam), a - b @ k, atol=1e-10)
        np.testing.assert_allclose(shift.evaluate(lam), a + np.eye(2), atol=1e-12)


def test_from_sympy_is_exact():
    x, y = sympy.symbols("x y")
    M = sympy.Matrix([[1 - 2 * x, x * y], [y**2, 3]])
    form = from_sympy(M, (x, y), (0.0, -1.0), (1.0, 1.0))
    assert form.degree == (1, 2)
    assert form.coefficients[0, 0, 0, 0] == 1 and form.coefficients[1, 0, 0, 0] == -1
    lam = np.array([0.3, 0.8])
    theta = np.array([0.3, -1 + 2 * 0.8])
    expected = np.array(M.subs({x: theta[0], y: theta[1]}).tolist(), dtype=float)
    np.testing.assert_allclose(form.evaluate(lam), expected, atol=1e-12)


# --- closed loops --------------------------------------------------------------------------


def _setup(text):
    spec = parse_spec(text, file="r.yaml")
    model = build_model(spec)
    return model, design_at_vertices(model, spec.design).K


def _buck():
    """The shipped buck converter and its vertex gains."""
    from lpvtool.spec import load_spec

    spec = load_spec("specs/buck.yaml")
    model = build_model(spec)
    return model, design_at_vertices(model, spec.design).K


def _gamma_min(loop):
    """γ_min on ``loop``'s Bernstein coefficients: solved on floats, verified on the intervals."""
    return solve_lmi(
        "brl",
        loop.terms(),
        loop.to_float().as_mapping(),
        minimise_gamma=True,
        options=OPTS,
        enclosure=loop.as_mapping(),
    )


def _d(model, theta):
    d = common_coordinates(model, ALL).dependence.denominator
    if isinstance(d, sympy.Basic):
        return float(d.subs(dict(zip(model.symbols, theta, strict=True))))
    return float(d.value_at(theta))  # the exact (python-flint) reading of the spec


@SETTINGS
@given(
    seed=st.integers(0, 2**31),
    q=st.integers(1, 2),
    n=st.integers(1, 2),
    rational=st.booleans(),
    elevate=st.integers(0, 2),
)
def test_closed_loop_bernstein_evaluates_to_the_true_closed_loop(seed, q, n, rational, elevate):
    model, K = _setup(random_plant_text(seed, q, n, 1, rational=rational))
    loop = closed_loop_bernstein(model, K, matrices=ALL, elevate=elevate, arithmetic="float")
    assert loop.degree == (2 + elevate,) * q
    assert loop.n_lmis == (3 + elevate) ** q
    box = model.polytope
    rng = np.random.default_rng(seed)
    for _ in range(3):
        theta = box.lower + rng.random(q) * (box.upper - box.lower)
        lam = normalised_coordinates(box.lower, box.upper, theta)
        basis = bernstein_basis(loop.degree, lam).ravel()
        weights = basis * loop.denominator_float()
        # Σ_c B_c d_c X_c = d(θ) X(θ): the data at c are (d X)_c / d_c
        Kt = box.interpolate(K, theta)
        Acl = model.evaluate("A", theta) - model.evaluate("B", theta) @ Kt
        dt = _d(model, theta) if loop.denominator is not None else 1.0
        got = sum(w * x.A for w, x in zip(weights, loop.data, strict=True))
        np.testing.assert_allclose(got, dt * Acl, rtol=1e-9, atol=1e-9)
        got_bw = sum(w * x.Bw for w, x in zip(weights, loop.data, strict=True))
        np.testing.assert_allclose(got_bw, dt * model.evaluate("Bw", theta), rtol=1e-9, atol=1e-9)


@SETTINGS
@given(seed=st.integers(0, 2**31), q=st.integers(1, 3), n=st.integers(1, 2))
def test_tanaka_coefficients_are_means_of_the_pairs(seed, q, n):
    """At c ∈ {0,1,2}^q the coefficient is the mean of G_ij over the 2^m pairs with i + j = c."""
    model, K = _setup(random_plant_text(seed, q, n, 1))
    loop = closed_loop_bernstein(model, K, matrices=("A", "B"), arithmetic="exact")
    A = sympy.Matrix(model.matrices["A"])
    verts = model.polytope.vertices
    G = {}
    for i, j in product(range(2**q), repeat=2):
        sub = {s: sympy.Rational(float(v)) for s, v in zip(model.symbols, verts[i], strict=True)}
        Ai = A.xreplace(sub)
        Bi = sympy.Matrix(model.matrices["B"]).xreplace(sub)
        Kj = sympy.Matrix([[sympy.Rational(float(x)) for x in row] for row in K[j]])
        G[(i, j)] = Ai - Bi * Kj
    bits = lambda i: tuple((i >> k) & 1 for k in range(q))  # noqa: E731
    for c, data in zip(loop.indices, loop.data, strict=True):
        pairs = [
            (i, j)
            for i, j in product(range(2**q), repeat=2)
            if tuple(a + b for a, b in zip(bits(i), bits(j), strict=True)) == c
        ]
        ones = sum(1 for x in c if x == 1)
        assert len(pairs) == 2**ones
        assert set(pairs) == {(j, i) for i, j in pairs}  # symmetric: sums G_ij + G_ji
        assert ones == 0 or all(i != j for i, j in pairs)  # G_ii only alone, at c = 2i
        mean = sum((G[p] for p in pairs), sympy.zeros(n, n)) / len(pairs)
        assert sympy.Matrix(data.A.tolist()) == mean


@settings(max_examples=12, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31), q=st.integers(1, 2), rational=st.booleans())
def test_any_pairwise_certificate_certifies_bernstein(seed, q, rational):
    """Never more conservative: the Q (and γ) of pairwise / all-pairs verifies every coefficient."""
    model, K = _setup(random_plant_text(seed, q, 2, 1, rational=rational))
    N = model.polytope.n_vertices
    from lpvtool.analysis import closed_loop_enclosures

    enc = closed_loop_enclosures(model, K)
    from lpvtool.lmi import LoopData
    from lpvtool.numerics.intervals import mid_rad

    data = {p: LoopData(*(mid_rad(x)[0] for x in (d.A, d.Bw, d.C, d.Dw))) for p, d in enc.items()}
    terms = terms_for("all_pairs" if rational else "pairwise", N)
    loop = closed_loop_bernstein(model, K, matrices=ALL, arithmetic="interval")
    qs = solve_lmi("lyapunov", terms, data, options=OPTS, enclosure=enc)
    if qs.status == "certified":
        check = verify_certificate(lyapunov_lmi, qs.Q, loop.terms(), loop.as_mapping())
        assert check.verified, check.message
    gm = solve_lmi("brl", terms, data, minimise_gamma=True, options=OPTS, enclosure=enc)
    if gm.status == "certified":
        check = verify_certificate(
            bounded_real, gm.Q, loop.terms(), loop.as_mapping(), g=gm.gamma**2
        )
        assert check.verified, check.message
        ours = _gamma_min(loop)
        assert ours.status == "certified"
        assert ours.gamma <= gm.gamma * (1 + 2e-4)  # the γ bumps of solve_lmi are ≤ 1e-4


@settings(max_examples=10, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31), rational=st.booleans(), negative=st.booleans())
def test_interval_coefficients_enclose_the_exact_ones(seed, rational, negative):
    text = random_plant_text(seed, 2, 2, 1, rational=rational, negative=negative and rational)
    model, K = _setup(text)
    exact = closed_loop_bernstein(model, K, matrices=ALL, elevate=1, arithmetic="exact")
    iv = closed_loop_bernstein(model, K, matrices=ALL, elevate=1, arithmetic="interval")
    for de, di in zip(exact.data, iv.data, strict=True):
        for field in ("A", "Bw", "C", "Dw"):
            for x, y in zip(
                np.ravel(getattr(de, field)), np.ravel(getattr(di, field)), strict=True
            ):
                assert _contains(y, x)


def test_issue_13_example_needs_elevation():
    """A = −1, B = 1 − 2θ, K = (5, −5): A_cl = −1 − 5(1 − 2θ)² ≤ −1, but G_12 + G_21 = 8 > 0.

    The coefficients of (1 − 2λ)² at degree 2 + k reach −1/(1 + k) (k even), so the scalar
    coefficients −1 − 5 b_i are all negative from k = 5 on, and not before.
    """
    text = """
name: issue13
parameters: {theta: [0, 1]}
states: [x]
inputs: [u]
model: {A: [[-1]], B: [["1 - 2*theta"]]}
design: {method: gains, gains: [[[5]], [[-5]]]}
"""
    model, K = _setup(text)
    for k in range(8):
        loop = closed_loop_bernstein(model, K, matrices=("A", "B"), elevate=k, arithmetic="exact")
        worst = max(d.A[0, 0] for d in loop.data)
        assert (worst < 0) == (k >= 5), (k, worst)


def test_elevation_is_monotone_on_buck():
    """A certificate at elevation k verifies at k + 1 (its coefficients are convex combinations)."""
    model, K = _buck()
    previous = None
    for k in range(3):
        loop = closed_loop_bernstein(model, K, matrices=ALL, elevate=(k, 0), arithmetic="interval")
        res = _gamma_min(loop)
        assert res.status == "certified"
        if previous is not None:
            again = verify_certificate(
                bounded_real, previous.Q, loop.terms(), loop.as_mapping(), g=previous.gamma**2
            )
            assert again.verified, again.message
            assert res.gamma <= previous.gamma * (1 + 2e-4)  # the γ bumps of solve_lmi are ≤ 1e-4
        previous = res
    assert previous.gamma < 423.34 / 2  # far below all-pairs already at elevation 2


# --- peer: an independent CVXPY formulation of the same relaxation ---------------------------


def _peer_bernstein_data(model, K, elevate):
    """Bernstein data of the buck closed loop computed from scratch with sympy.

    d(θ)·X(θ) is expanded in λ, its power coefficients a_j become Bernstein coefficients by
    b_c = Σ_{j ≤ c} Π_k C(c_k, j_k)/C(d_k, j_k) a_j, and the data at c are b_c(dX) / b_c(d).
    Nothing of lpvtool.lmi is used.
    """
    from math import comb

    lam = sympy.symbols("l0:2")
    lo, hi = model.polytope.lower, model.polytope.upper
    theta = {
        s: sympy.Rational(float(a)) + (sympy.Rational(float(b)) - sympy.Rational(float(a))) * x
        for s, a, b, x in zip(model.symbols, lo, hi, lam, strict=True)
    }
    alpha = [
        sympy.Mul(*[(x if (i >> k) & 1 else 1 - x) for k, x in enumerate(lam)]) for i in range(4)
    ]
    Kth = sum(
        (
            a * sympy.Matrix([[sympy.Rational(float(v)) for v in row] for row in K[i]])
            for i, a in enumerate(alpha)
        ),
        sympy.zeros(*K[0].shape),
    )
    mats = {n: sympy.Matrix(model.matrices[n]).xreplace(theta) for n in ALL}
    closed = {
        "A": mats["A"] - mats["B"] * Kth,
        "Bw": mats["Bw"],
        "C": mats["C"] - mats["D"] * Kth,
        "Dw": mats["Dw"],
    }
    den = sympy.lcm_list([sympy.fraction(sympy.together(e))[1] for M in closed.values() for e in M])
    deg = [2 + elevate] * 2

    def bern(expr):
        poly = sympy.Poly(sympy.expand(sympy.cancel(expr)), *lam)
        out = {}
        for c in product(*(range(d + 1) for d in deg)):
            out[c] = sum(
                (
                    coef
                    * sympy.Rational(comb(c[0], j[0]), comb(deg[0], j[0]))
                    * sympy.Rational(comb(c[1], j[1]), comb(deg[1], j[1]))
                    for j, coef in poly.terms()
                    if j[0] <= c[0] and j[1] <= c[1]
                ),
                sympy.Integer(0),
            )
        return out

    dc = bern(den)
    coeffs = {k: [bern(e * den) for e in M] for k, M in closed.items()}
    data = {}
    for c in dc:
        fields = []
        for k, M in closed.items():
            vals = np.array([float(coeffs[k][e][c] / dc[c]) for e in range(len(M))])
            fields.append(vals.reshape(M.shape))
        data[(c, c)] = peer.Loop(*fields)
    return data


def test_peer_cvxpy_gives_the_same_bernstein_gamma_on_buck():
    model, K = _buck()
    for k in (0, 2):
        data = _peer_bernstein_data(model, K, k)
        theirs = peer.peer_gamma_min([(p,) for p in data], data)
        loop = closed_loop_bernstein(model, K, matrices=ALL, elevate=k, arithmetic="interval")
        ours = _gamma_min(loop)
        assert ours.status == "certified"
        assert theirs.gamma == pytest.approx(ours.gamma, rel=1e-3), (k, theirs, ours.gamma)


# --- the choice of conditions ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("plant", "request_", "kind", "n_lmis"),
    [
        (VERTEX, "auto", "vertex", 4),
        (PAIRWISE, "auto", "bernstein", 9),
        (ALL_PAIRS, "auto", "bernstein", 9),
        (RATIONAL_SAME_K, "auto", "vertex", 4),
        (PAIRWISE, "pairwise", "pairwise", 10),
        (ALL_PAIRS, "all_pairs", "all_pairs", 16),
        (VERTEX, "bernstein", "bernstein", 9),
        (VERTEX, "pairwise", "pairwise", 10),
        # requests that are not a proof for the plant are not honoured
        (PAIRWISE, "vertex", "bernstein", 9),
        (ALL_PAIRS, "pairwise", "bernstein", 9),
        (RATIONAL_SAME_K, "pairwise", "vertex", 4),  # β ≠ α: Σ α_i α_j G_ij is not A_cl
    ],
)
def test_choice_of_conditions_with_requests(plant, request_, kind, n_lmis):
    from lpvtool.lmi import choose_conditions

    A, B, gains = plant
    model, K = _setup(conditions_plant(A, B, gains))
    choice = choose_conditions(
        model, K, matrices=("A", "B"), gain_matrices=("B",), request=request_
    )
    assert choice.kind == kind
    assert choice.n_lmis == n_lmis
    if kind != request_ and request_ != "auto":
        assert "not a proof here" in choice.reason
    elevated = choose_conditions(
        model, K, matrices=("A", "B"), gain_matrices=("B",), request=request_, elevate=(2, 1)
    )
    if kind == "bernstein":
        assert elevated.degree == (4, 3) and elevated.n_lmis == 20


# --- spec keys and the check ------------------------------------------------------------------

ISSUE13 = "tests/data/bernstein/issue13.yaml"


def _spec_with_analysis(analysis):
    text = open("specs/buck.yaml").read()
    return text.replace("analysis:\n", f"analysis:\n{analysis}\n", 1)


def test_spec_reads_conditions_and_elevation():
    spec = parse_spec(_spec_with_analysis("  conditions: all_pairs\n  elevate: {E: 3}"), file="b")
    assert spec.analysis.conditions == "all_pairs"
    assert dict(spec.analysis.elevate) == {"E": 3}
    spec = parse_spec(_spec_with_analysis("  elevate: 2"), file="b")
    assert spec.analysis.elevate == 2 and spec.analysis.conditions == "auto"


@pytest.mark.parametrize(
    ("analysis", "message"),
    [
        ("  conditions: pairwse", "did you mean 'pairwise'"),
        ("  elevate: -1", "from 0 to"),
        ("  elevate: 1.5", "an integer ≥ 0"),
        ("  elevate: {Q: 1}", "unknown key 'Q'"),
    ],
)
def test_spec_rejects_bad_conditions_and_elevation(analysis, message):
    from lpvtool.errors import SpecError

    with pytest.raises(SpecError, match=message):
        parse_spec(_spec_with_analysis(analysis), file="b")


def _check(path, **options):
    from lpvtool.analysis import CheckOptions, run_check
    from lpvtool.spec import load_spec

    spec = load_spec(path)
    model = build_model(spec)
    gains = design_at_vertices(model, spec.design)
    res = run_check(model, gains, CheckOptions(**options))
    return res, {t.name: t for t in res.tests}


def test_issue_13_example_is_certified_by_bernstein_and_not_by_pairwise():
    res, t = _check(ISSUE13, conditions="pairwise", grid=0)
    assert t["closed_loop_qs"].conditions == "pairwise"
    assert t["closed_loop_qs"].status != "certified"
    res, t = _check(ISSUE13, elevate=5)
    assert res.verdict == "certified"
    for name in ("closed_loop_qs", "lq_cost", "l2_gain"):
        assert t[name].conditions == "bernstein" and t[name].status == "certified"
        assert t[name].degree == (7,) and t[name].elevation == (5,)
        # γ_min is refined from there by default (issue 19): more LMIs, never fewer
        assert t[name].n_lmis == 8 if name != "l2_gain" else t[name].n_lmis >= 8
        assert t[name].grid.passed
    gamma = t["l2_gain"].gamma_min.gamma
    # the frozen bound is 1 (at θ = 1/2); today's coefficients give 3.5, refined ≈ 1
    assert 1.0 <= gamma < 10
    # γ_min ≥ the frozen norm, to the accuracy of the H∞ computation (hinf_rtol 1e-6)
    assert gamma >= t["l2_gain"].conservatism.gamma_frozen * (1 - 2e-6)


def test_buck_bernstein_is_the_default_and_beats_all_pairs():
    """Today's relaxation, before refinement (an LMI budget of 9 leaves it as it is)."""
    res, t = _check("specs/buck.yaml", grid=0, refine=RefineBudget(max_lmis=9))
    assert t["closed_loop_qs"].conditions == "bernstein" and t["closed_loop_qs"].n_lmis == 9
    assert t["closed_loop_qs"].status == "certified"
    assert t["l2_gain"].gamma_min.gamma == pytest.approx(212.0, rel=2e-3)
    _, pairs = _check("specs/buck.yaml", grid=0, conditions="all_pairs")
    assert pairs["l2_gain"].conditions == "all_pairs"
    assert t["l2_gain"].gamma_min.gamma < pairs["l2_gain"].gamma_min.gamma


def test_buck_bernstein_target_is_proven_with_elevation():
    """Issue 12's target: γ_min ≤ 25 proven under arbitrarily fast (E, R), from 423.34."""
    res, t = _check("specs/buck.yaml", elevate={"E": 30}, refine=RefineBudget(max_lmis=99))
    l2 = t["l2_gain"]
    assert l2.conditions == "bernstein" and l2.degree == (32, 2) and l2.n_lmis == 99
    assert l2.gamma_min.status == "certified"
    assert l2.gamma_min.gamma <= 25
    assert l2.grid_gamma_min.passed
    assert l2.gamma_min.gamma >= l2.conservatism.gamma_frozen


def test_cli_conditions_and_elevate(tmp_path):
    import json

    from typer.testing import CliRunner

    from lpvtool.cli import app

    runner = CliRunner()
    res = runner.invoke(app, ["check", ISSUE13, "--json"])  # the spec asks for elevate: 5
    assert res.exit_code == 0, res.output
    qs = next(t for t in json.loads(res.stdout)["tests"] if t["name"] == "closed_loop_qs")
    assert qs["conditions"] == "bernstein" and qs["status"] == "certified"
    assert qs["bernstein"] == {"degree": [7], "elevation": [5], "n_coefficients": 8}
    # today's fixed conditions at elevation 0 (auto would refine them, and certifies)
    res = runner.invoke(
        app,
        ["check", ISSUE13, "--json", "--elevate", "0", "--grid", "0", "--conditions", "bernstein"],
    )
    assert res.exit_code != 0
    res = runner.invoke(app, ["check", ISSUE13, "--json", "--conditions", "pairwise"])
    assert res.exit_code != 0
    qs = next(t for t in json.loads(res.stdout)["tests"] if t["name"] == "closed_loop_qs")
    assert qs["conditions"] == "pairwise" and qs["status"] != "certified"
    res = runner.invoke(app, ["check", ISSUE13, "--conditions", "pairwse"])
    assert res.exit_code == 2 and "--conditions must be one of" in res.output


def test_too_many_bernstein_lmis_are_refused_before_any_work():
    from lpvtool.errors import UsageError
    from lpvtool.lmi import choose_conditions

    A, B, gains = PAIRWISE
    model, K = _setup(conditions_plant(A, B, gains))
    with pytest.raises(UsageError, match="LMIs per test, more than the limit"):
        choose_conditions(model, K, matrices=("A", "B"), gain_matrices=("B",), elevate=300)


@settings(max_examples=8, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**31), rational=st.booleans(), k=st.integers(0, 2))
def test_elevation_is_monotone_on_random_plants(seed, rational, k):
    """The γ_min certificate at elevation k verifies at k + 1, and γ_min(k + 1) ≤ γ_min(k)."""
    model, K = _setup(random_plant_text(seed, 2, 2, 1, rational=rational))
    low = closed_loop_bernstein(model, K, matrices=ALL, elevate=k, arithmetic="interval")
    high = closed_loop_bernstein(model, K, matrices=ALL, elevate=k + 1, arithmetic="interval")
    res = _gamma_min(low)
    if res.status != "certified":
        return
    again = verify_certificate(bounded_real, res.Q, high.terms(), high.as_mapping(), g=res.gamma**2)
    assert again.verified, again.message
    finer = _gamma_min(high)
    assert finer.status == "certified"
    assert finer.gamma <= res.gamma * (1 + 2e-4)  # the γ bumps of solve_lmi are ≤ 1e-4


@settings(max_examples=25, derandomize=True)
@given(st.integers(1, 3), st.integers(0, 10_000))
def test_coefficient_pairs_reproduce_the_quadratic_form(q: int, seed: int) -> None:
    """Σ_c B²_c(λ) · mean of X_ij over the group of c = Σ_ij α_i α_j X_ij, at random θ."""
    from lpvtool.lmi.relaxations.bernstein import (
        bernstein_basis,
        coefficient_pairs,
        normalised_coordinates,
    )
    from lpvtool.plant.polytope import Polytope

    rng = np.random.default_rng(seed)
    lower = rng.uniform(-2, 1, q)
    box = Polytope(tuple(f"t{k}" for k in range(q)), lower, lower + rng.uniform(0.5, 3, q))
    N = box.n_vertices
    X = rng.standard_normal((N, N, 2, 2))
    groups = coefficient_pairs(box.vertices, box.lower, box.upper)
    assert len(groups) == 3**q and sum(len(g) for g in groups) == N * N
    for theta in rng.uniform(box.lower, box.upper, (5, q)):
        alpha = box.alpha(theta)
        direct = np.einsum("i,j,ijab->ab", alpha, alpha, X)
        basis = bernstein_basis((2,) * q, normalised_coordinates(box.lower, box.upper, theta))
        coeffs = [np.mean([X[i, j] for i, j in g], axis=0) for g in groups]
        via = sum(b * c for b, c in zip(basis.ravel(), coeffs, strict=True))
        np.testing.assert_allclose(via, direct, rtol=1e-10, atol=1e-12)
