"""The arb enclosures of :mod:`lpvtool.numerics.intervals` against the mpmath ones they replace.

mpmath (a dependency of sympy, a test extra) is the peer here: a copy of the old 170-bit
``iv`` evaluator encloses the same random expressions at the same points.  Each arb ball
must contain the exact value (sympy at 80 digits, or exact rationals), and be no wider
than a small factor of mpmath's interval; the float64 enclosures the proofs consume
(:func:`mid_rad`) must contain the exact value (decided in fractions) and have radii no
larger than a small factor of the old ones.
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import sympy
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from mpmath.libmp import to_rational

from lpvtool.numerics.intervals import (
    IV,
    IV_OPS,
    enclose,
    from_fraction,
    interval,
    lower,
    mid_rad,
    upper,
    working_precision,
)

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True)
#: How much wider than mpmath's 170-bit interval an arb ball may be.
FACTOR = 8
OLD = mpmath.iv.__class__()
OLD.prec = 170

x_, y_ = sympy.symbols("x y", real=True)


def _old_enclose(expr, box):
    """The old (mpmath iv) evaluator, rule for rule."""
    if expr in box:
        return box[expr]
    if expr.is_Rational:
        p, q = sympy.fraction(expr)
        return OLD.mpf(int(p)) / OLD.mpf(int(q))
    if expr == sympy.pi:
        return OLD.pi
    if expr.is_Add or expr.is_Mul:
        out = OLD.mpf(0) if expr.is_Add else OLD.mpf(1)
        for a in expr.args:
            v = _old_enclose(a, box)
            out = out + v if expr.is_Add else out * v
        return out
    if expr.is_Pow:
        base, e = expr.args
        if e.is_Integer:
            return _old_enclose(base, box) ** int(e)
        return OLD.sqrt(_old_enclose(base, box))
    f = {sympy.sin: OLD.sin, sympy.cos: OLD.cos, sympy.exp: OLD.exp, sympy.log: OLD.log}
    return f[type(expr)](_old_enclose(expr.args[0], box))


def _ball_bounds(b):
    """The exact binary bounds of an arb ball, as Fractions."""

    def exact(v):
        m, e = v.man_exp()
        return Fraction(int(m)) * Fraction(2) ** int(e)

    mid, rad = exact(b.mid()), exact(b.rad())
    return mid - rad, mid + rad


def _old_bounds(v):
    return tuple(Fraction(*map(int, to_rational(e))) for e in v._mpi_)


leaf = st.sampled_from([x_, y_, sympy.Rational(3, 7), sympy.Integer(-2), sympy.Rational(1, 10)])


def _node(children):
    return st.one_of(
        st.tuples(children, children).map(lambda t: t[0] + t[1]),
        st.tuples(children, children).map(lambda t: t[0] * t[1]),
        st.tuples(children, st.integers(-3, 3)).map(lambda t: t[0] ** t[1]),
        children.map(sympy.sin),
        children.map(sympy.cos),
        children.map(lambda c: sympy.exp(c / 4)),
        children.map(lambda c: sympy.sqrt(c**2 + 1)),
        children.map(lambda c: sympy.log(c**2 + 2)),
    )


exprs = st.recursive(leaf, _node, max_leaves=6)
points = st.floats(-3, 3, allow_nan=False).filter(lambda v: abs(v) > 1e-3)


@SETTINGS
@given(expr=exprs, x=points, y=points)
def test_arb_encloses_the_exact_value_and_is_as_tight_as_mpmath(expr, x, y):
    box = {x_: IV.mpf(x), y_: IV.mpf(y)}
    try:
        old = _old_enclose(expr, {x_: OLD.mpf(x), y_: OLD.mpf(y)})
    except ZeroDivisionError:
        return
    new = enclose(expr, box)
    if not (old.a > -mpmath.inf and old.b < mpmath.inf):
        return  # mpmath could not bound it either
    olo, ohi = _old_bounds(old)
    assert new.is_finite(), (expr, x, y)  # arb bounds whatever mpmath bounded
    lo, hi = _ball_bounds(new)
    exact = sympy.N(expr.subs({x_: sympy.Float(x, 60), y_: sympy.Float(y, 60)}), 80)
    if exact.is_real and exact.is_finite:
        e = Fraction(str(exact))
        tol = Fraction(1, 10**70) * (1 + abs(e))  # the 80-digit reference's own error
        assert lo - tol <= e <= hi + tol, (expr, x, y)
    assert hi - lo <= FACTOR * (ohi - olo) + Fraction(2) ** -160 * (1 + abs(lo)), (expr, x, y)


def _old_mid_rad(v):
    """The old float conversion: [a, b] at 170 bits → (m, r) with |x − m| ≤ r (upper bound)."""
    a, b = _old_bounds(v)
    if a == b == 0:
        return 0.0, 0.0
    m = float((a + b) / 2)
    over = max(b - Fraction(m), Fraction(m) - a)
    return m, math.nextafter(float(over), math.inf) if over > 0 else 0.0


@SETTINGS
@given(
    num=st.lists(st.integers(-(10**30), 10**30), min_size=6, max_size=6),
    den=st.lists(st.integers(1, 10**20), min_size=6, max_size=6),
)
def test_mid_rad_of_balls_contains_the_exact_rational_and_is_as_tight(num, den):
    """A − B·K in balls at 170 bits, to floats: the exact rational lies within (mid, rad)."""
    assume(num[4] != 0)
    fr = [Fraction(n, d) for n, d in zip(num, den, strict=True)]
    with working_precision():
        balls = [from_fraction(f) for f in fr]
        value = balls[0] - balls[1] * balls[2] - balls[3] / balls[4] + balls[5]
    exact = fr[0] - fr[1] * fr[2] - fr[3] / fr[4] + fr[5]
    olds = [OLD.mpf(int(f.numerator)) / OLD.mpf(int(f.denominator)) for f in fr]
    old = olds[0] - olds[1] * olds[2] - olds[3] / olds[4] + olds[5]
    (m,), (r,) = mid_rad(np.array([value], dtype=object))
    assert abs(exact - Fraction(m)) <= Fraction(r)
    om, orad = _old_mid_rad(old)
    ulp = math.ulp(abs(om)) if om else 5e-324
    assert r <= FACTOR * orad + ulp
    assert lower(value) <= exact <= upper(value)


def test_floats_and_integers_are_exact_balls_and_keep_zero_radius():
    arr = IV_OPS.const(np.array([[0.1, -3.0], [1e300, 5e-324]]))
    mid, rad = mid_rad(arr)
    np.testing.assert_array_equal(mid, [[0.1, -3.0], [1e300, 5e-324]])
    np.testing.assert_array_equal(rad, 0.0)
    assert mid_rad(np.array([IV.mpf(7)], dtype=object))[1][0] == 0.0


def test_what_cannot_be_bounded_is_not_finite():
    """A division by a ball around 0, or the log of one reaching below 0: an infinite radius."""
    around_zero = interval(-1.0, 1.0)
    for bad in (IV.mpf(1) / around_zero, IV.log(interval(-1.0, 2.0)), IV.sqrt(interval(-1, 1))):
        _, (r,) = mid_rad(np.array([bad], dtype=object))
        assert r == math.inf
        assert lower(bad) == -math.inf and upper(bad) == math.inf
    assert not (around_zero > 0 or around_zero < 0)


def test_a_range_is_contained_and_bounds_round_outward():
    for lo, hi in ((1.0, 2.0), (-1e-300, 1e300), (0.1, 0.1), (-3.5, -3.25)):
        b = interval(lo, hi)
        blo, bhi = _ball_bounds(b)
        assert blo <= Fraction(lo) and Fraction(hi) <= bhi
        assert lower(b) <= lo and hi <= upper(b)
    third = from_fraction(Fraction(1, 3))
    assert Fraction(lower(third)) < Fraction(1, 3) < Fraction(upper(third))


@pytest.mark.parametrize("value", [Fraction(1, 3), Fraction(-(10**40), 7), Fraction(5, 1)])
def test_fractions_match_mpmath_to_its_width(value):
    new, old = from_fraction(value), OLD.mpf(value.numerator) / OLD.mpf(value.denominator)
    lo, hi = _ball_bounds(new)
    olo, ohi = _old_bounds(old)
    assert lo <= value <= hi
    assert hi - lo <= FACTOR * (ohi - olo)
