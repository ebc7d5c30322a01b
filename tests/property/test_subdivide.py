"""Exact subdivision of Bernstein forms (lpvtool.lmi.relaxations.subdivide).

- the cell coefficients of (S1)/(S2) equal, in exact arithmetic, those of the polynomial
  restricted to the cell (built directly by from_sympy on the cell), and evaluate to it;
- the cells of a bisection evaluate back to the whole form at the same θ;
- for closed loops (rational plants too), interval cell coefficients enclose the exact
  ones, and a cell's denominator coefficients keep their sign.
"""

from fractions import Fraction

import numpy as np
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st
from test_bernstein import ALL, _contains, _setup, random_plant_text

from lpvtool.lmi.relaxations.bernstein import closed_loop_forms, from_sympy, loop_from_forms
from lpvtool.lmi.relaxations.subdivide import Cell, bisect, cell_loop, restrict, whole_box

SETTINGS = settings(max_examples=12, deadline=None, derandomize=True)


def _random_matrix(rng, symbols, degree):
    """A 2×2 matrix of random integer polynomials of the given degree per symbol."""
    x, y = symbols
    out = []
    for _ in range(4):
        e = sympy.Integer(0)
        for i in range(degree[0] + 1):
            for j in range(degree[1] + 1):
                e += int(rng.integers(-5, 6)) * x**i * y**j
        out.append(e)
    return sympy.Matrix(2, 2, out)


@SETTINGS
@given(
    seed=st.integers(0, 2**31),
    dx=st.integers(1, 3),
    dy=st.integers(0, 2),
    cell=st.sampled_from(
        [
            (0, 1),
            (0, Fraction(1, 2)),
            (Fraction(1, 4), Fraction(3, 4)),
            (Fraction(3, 8), Fraction(1, 2)),
            (Fraction(1, 2), 1),
        ]
    ),
)
def test_cell_coefficients_are_those_of_the_restricted_polynomial(seed, dx, dy, cell):
    rng = np.random.default_rng(seed)
    x, y = sympy.symbols("x y")
    M = _random_matrix(rng, (x, y), (dx, dy))
    lower, upper = (-1.0, 2.0), (3.0, 6.0)
    form = from_sympy(M, (x, y), lower, upper, degree=(dx, dy))
    bounds = ((Fraction(cell[0]), Fraction(cell[1])), (Fraction(1, 4), Fraction(1, 2)))
    got = restrict(form, bounds)
    lo = [lw + (up - lw) * float(c[0]) for c, lw, up in zip(bounds, lower, upper, strict=True)]
    hi = [lw + (up - lw) * float(c[1]) for c, lw, up in zip(bounds, lower, upper, strict=True)]
    direct = from_sympy(M, (x, y), lo, hi, degree=(dx, dy))
    assert got.degree == direct.degree
    assert all(
        sympy.simplify(u - v) == 0
        for u, v in zip(got.coefficients.ravel(), direct.coefficients.ravel(), strict=True)
    )
    for lam in ([0.0, 0.0], [0.3, 0.9], [1.0, 1.0]):
        theta = [lw + (hw - lw) * t for lw, hw, t in zip(lo, hi, lam, strict=True)]
        want = np.array(M.subs({x: theta[0], y: theta[1]}).tolist(), dtype=float)
        np.testing.assert_allclose(got.evaluate(lam), want, rtol=1e-9, atol=1e-9)


def test_bisection_halves_evaluate_back_to_the_whole():
    x, y = sympy.symbols("x y")
    M = sympy.Matrix([[1 - 2 * x + x**2 * y, x * y], [y**2, 3 - x]])
    form = from_sympy(M, (x, y), (0.0, 0.0), (1.0, 1.0))
    left, right = bisect(form, 0)
    for t in (0.0, 0.2, 0.5, 0.7, 1.0):
        lam = [t, 0.4]
        half = left.evaluate([2 * t, 0.4]) if t <= 0.5 else right.evaluate([2 * t - 1, 0.4])
        np.testing.assert_allclose(half, form.evaluate(lam), atol=1e-12)


def test_cell_bisection_and_counts():
    c = whole_box(2, (0, 1))
    lo, hi = c.bisected(1)
    assert lo.bounds[1] == (0, Fraction(1, 2)) and hi.bounds[1] == (Fraction(1, 2), 1)
    assert lo.n_lmis((2, 2)) == 3 * 4
    assert c.elevated(0, 2).elevation == (2, 1)
    assert lo.as_dict([0, 0], [40, 3])["box"] == [[0.0, 40.0], [0.0, 1.5]]


@SETTINGS
@given(seed=st.integers(0, 2**31), rational=st.booleans(), negative=st.booleans())
def test_interval_cells_enclose_exact_cells_and_keep_the_denominator_sign(seed, rational, negative):
    model, K = _setup(
        random_plant_text(seed, 2, 2, 1, rational=rational, negative=negative and rational)
    )
    cell = Cell(((Fraction(1, 2), Fraction(3, 4)), (Fraction(0), Fraction(1, 2))), (1, 0))
    exact = cell_loop(closed_loop_forms(model, K, matrices=ALL, arithmetic="exact"), cell)
    iv = cell_loop(closed_loop_forms(model, K, matrices=ALL, arithmetic="interval"), cell)
    assert exact.n_lmis == iv.n_lmis == 4 * 3
    for de, di in zip(exact.data, iv.data, strict=True):
        for field in ("A", "Bw", "C", "Dw"):
            for u, v in zip(
                np.ravel(getattr(de, field)), np.ravel(getattr(di, field)), strict=True
            ):
                assert _contains(v, u)
    if exact.denominator is not None:
        signs = {bool(d > 0) for d in exact.denominator}
        assert len(signs) == 1
    whole = loop_from_forms(closed_loop_forms(model, K, matrices=ALL, arithmetic="exact"), (0, 0))
    assert whole.n_lmis == 9
