"""Bounds of an exact value over a box: rigorous, and not looser than num/den's split.

numerics/boxes.exact_bounds bounds a quotient three ways (num and den apart, term by term
over a monomial den, quotient plus remainder) and keeps the tightest: each holds, so their
intersection does. The examples are the review's: bounding (3R + 2)/R as num/den alone
gave [0.767, 110] on R ∈ [0.1, 3], where the value's range is [3.667, 23].
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from lpvtool.numerics.boxes import exact_bounds
from lpvtool.spec.exact_expr import ExactNames, parse_exact

BOX = {"R": (0.1, 3.0), "E": (0.0, 40.0)}


@pytest.mark.parametrize(
    ("text", "truth"),
    [
        ("2/R + 3", lambda E, R: 2 / R + 3),
        ("R/(R+1)", lambda E, R: R / (R + 1)),
        ("1/(R+1) + R", lambda E, R: 1 / (R + 1) + R),
        ("E/R + R*E", lambda E, R: E / R + R * E),
        ("(E+1)/(R+2)", lambda E, R: (E + 1) / (R + 2)),
    ],
)
def test_the_bounds_hold_on_a_dense_grid(text, truth):
    lo, hi = exact_bounds(parse_exact(text, ExactNames(("E", "R"))), BOX)
    E, R = np.meshgrid(np.linspace(0.0, 40.0, 201), np.linspace(0.1, 3.0, 291))
    values = truth(E, R)
    assert Fraction(float(values.min())) >= lo - Fraction(1, 10**9)
    assert Fraction(float(values.max())) <= hi + Fraction(1, 10**9)


@pytest.mark.parametrize(
    ("text", "lo", "hi"),
    [
        ("2/R + 3", Fraction(11, 3), Fraction(23)),  # term by term: 3 + 2/R
        ("1/(R+1) + R", Fraction(7, 20), Fraction(3) + Fraction(10, 11)),  # q + r/den, as mpmath
    ],
)
def test_a_sum_with_a_quotient_is_bounded_as_written(text, lo, hi):
    got = exact_bounds(parse_exact(text, ExactNames(("E", "R"))), BOX)
    # 0.1 and 3 are read as the floats they are: the ends move by an ulp at most
    assert abs(float(got[0]) - float(lo)) < 1e-12
    assert float(got[1]) <= float(hi) + 1e-12
