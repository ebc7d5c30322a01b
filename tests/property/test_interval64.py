"""Float64 interval arithmetic with outward rounding, and the rigorous definiteness test.

Every enclosure is checked against exact rational arithmetic (fractions), and every
"proven positive definite" against an exact LDLᵀ factorisation.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from lpvtool.lmi.enclosure import VertexEnclosure, check_lmis, enclose_lmis
from lpvtool.lmi.families import LYAPUNOV
from lpvtool.numerics.interval64 import (
    Interval,
    certify_positive_definite,
    gamma_bound,
    sum_upper,
    upper_matmul,
)

finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False, width=64)
radius = st.floats(0, 1e-3, allow_nan=False, allow_infinity=False)


def exact_matmul(X: np.ndarray, Y: np.ndarray) -> list[list[Fraction]]:
    n, k = X.shape
    m = Y.shape[1]
    return [
        [
            sum((Fraction(X[i, p]) * Fraction(Y[p, j]) for p in range(k)), Fraction(0))
            for j in range(m)
        ]
        for i in range(n)
    ]


def inside(value: Fraction, mid: float, rad: float) -> bool:
    return abs(value - Fraction(mid)) <= Fraction(rad)


@st.composite
def interval_pair(draw):
    n, k, m = draw(st.integers(1, 4)), draw(st.integers(1, 6)), draw(st.integers(1, 4))
    Xm = draw(arrays(np.float64, (n, k), elements=finite))
    Xr = draw(arrays(np.float64, (n, k), elements=radius))
    Ym = draw(arrays(np.float64, (k, m), elements=finite))
    Yr = draw(arrays(np.float64, (k, m), elements=radius))
    sx = draw(arrays(np.float64, (n, k), elements=st.sampled_from([-1.0, 0.0, 1.0])))
    sy = draw(arrays(np.float64, (k, m), elements=st.sampled_from([-1.0, 0.0, 1.0])))
    return Interval(Xm, Xr), Interval(Ym, Yr), sx, sy


def member(x: Interval, signs: np.ndarray) -> list[list[Fraction]]:
    """An exact member mid + s·rad (s ∈ {−1, 0, 1}) as fractions."""
    return [
        [
            Fraction(x.mid[i, j]) + int(signs[i, j]) * Fraction(x.rad[i, j])
            for j in range(x.shape[1])
        ]
        for i in range(x.shape[0])
    ]


@settings(max_examples=60, deadline=None)
@given(interval_pair())
def test_interval_product_encloses_the_exact_product_of_members(case):
    X, Y, sx, sy = case
    Z = X.matmul(Y)
    xs, ys = member(X, sx), member(Y, sy)
    for i in range(Z.shape[0]):
        for j in range(Z.shape[1]):
            exact = sum((xs[i][p] * ys[p][j] for p in range(X.shape[1])), Fraction(0))
            assert inside(exact, Z.mid[i, j], Z.rad[i, j])


@settings(max_examples=60, deadline=None)
@given(interval_pair())
def test_sums_and_differences_enclose(case):
    X, _, sx, _ = case
    Y = Interval(X.mid[::-1].copy(), X.rad[::-1].copy())
    xs, ys = member(X, sx), member(Y, sx[::-1])
    for op, f in ((X + Y, lambda a, b: a + b), (X - Y, lambda a, b: a - b)):
        for i in range(X.shape[0]):
            for j in range(X.shape[1]):
                assert inside(f(xs[i][j], ys[i][j]), op.mid[i, j], op.rad[i, j])


@settings(max_examples=60, deadline=None)
@given(
    arrays(np.float64, (3, 5), elements=st.floats(0, 1e300)),
    arrays(np.float64, (5, 2), elements=st.floats(0, 1e-300)),
)
def test_upper_bounds_of_nonnegative_products_and_sums(X, Y):
    P = upper_matmul(X, Y)
    exact = exact_matmul(X, Y)
    for i in range(3):
        for j in range(2):
            assert Fraction(P[i, j]) >= exact[i][j] if np.isfinite(P[i, j]) else True
    S = sum_upper(X, axis=1)
    for i in range(3):
        if np.isfinite(S[i]):
            assert Fraction(S[i]) >= sum((Fraction(v) for v in X[i]), Fraction(0))


def test_gamma_bound_is_an_upper_bound():
    u = Fraction(1, 2**53)
    for k in (1, 2, 7, 100, 10**6):
        assert Fraction(gamma_bound(k)) >= k * u / (1 - k * u)


def exactly_positive_definite_fractions(A: list[list[Fraction]]) -> bool:
    """LDLᵀ in rational arithmetic: every pivot > 0 (``A`` is left as it is)."""
    n = len(A)
    A = [row[:] for row in A]
    for j in range(n):
        if A[j][j] <= 0:
            return False
        for i in range(j + 1, n):
            f = A[i][j] / A[j][j]
            for c in range(j, n):
                A[i][c] -= f * A[j][c]
    return True


def exactly_positive_definite(M: np.ndarray) -> bool:
    """The float matrix ``M``, read exactly, is positive definite."""
    n = M.shape[0]
    return exactly_positive_definite_fractions(
        [[Fraction(M[i, j]) for j in range(n)] for i in range(n)]
    )


@st.composite
def near_singular_symmetric(draw):
    n = draw(st.integers(1, 5))
    V = draw(arrays(np.float64, (n, n), elements=st.floats(-1, 1)))
    lam = draw(arrays(np.float64, (n,), elements=st.floats(-1e-12, 1.0)))
    M = (V * lam) @ V.T + draw(st.sampled_from([0.0, 1e-15, 1e-9, -1e-15])) * np.eye(n)
    return (M + M.T) / 2


@settings(max_examples=150, deadline=None)
@given(near_singular_symmetric())
def test_proven_positive_definite_is_exactly_positive_definite(M):
    test = certify_positive_definite(Interval.point(M[None]))
    if test.proven[0]:
        assert exactly_positive_definite(M)


@settings(max_examples=80, deadline=None)
@given(near_singular_symmetric(), st.floats(0, 1e-3), st.integers(0, 2**31))
def test_a_proof_covers_the_members_of_the_interval(M, r, seed):
    """Members M + r S with symmetric sign patterns S, checked exactly."""
    n = M.shape[0]
    test = certify_positive_definite(Interval(M[None], np.full((1, n, n), r)))
    if not test.proven[0]:
        return
    rng = np.random.default_rng(seed)
    for _ in range(4):
        S = rng.choice([-1, 0, 1], size=(n, n))
        S = np.triu(S) + np.triu(S, 1).T
        member = [
            [Fraction(M[i, j]) + int(S[i, j]) * Fraction(r) for j in range(n)] for i in range(n)
        ]
        assert exactly_positive_definite_fractions(member)


def test_clearly_definite_matrices_are_proven():
    batch = np.stack([np.eye(3), np.diag([1e-8, 1.0, 1e8]), [[2, 1, 0], [1, 2, 1], [0, 1, 2]]])
    assert certify_positive_definite(Interval.point(batch)).proven.all()
    assert not certify_positive_definite(Interval.point(-batch)).proven.any()
    singular = np.array([[[1.0, 1.0], [1.0, 1.0]]])
    assert not certify_positive_definite(Interval.point(singular)).proven[0]


@pytest.mark.parametrize("gap", [2.0**-40, 2.0**-50])
def test_a_tiny_positive_gap_is_not_overclaimed_under_a_wide_radius(gap):
    M = np.array([[[1.0, 1.0], [1.0, 1.0 + gap]]])  # PD, λ_min ≈ gap / 2
    assert not certify_positive_definite(Interval(M, np.full(M.shape, gap))).proven[0]


def test_outward_rounding_refuses_a_certificate_that_plain_float64_accepts():
    """ẋ = ((2⁵³ + 2) − (2⁵³ + 1)) x = +x: unstable, but float64 forms A − BK as −2.

    Plain float64 finds A Q + Q Aᵀ = −4 ≺ 0 for Q = 1 and would certify; the
    outward-rounded enclosure of A − B K contains +1 and the proof is refused.
    """
    A = np.array([[9007199254740994.0]])
    B = np.array([[1.0, 1.0, 1.0, 1.0]])
    K = np.array([[1.0], [9007199254740994.0], [-1.0], [-1.0]])
    Q = np.array([[1.0]])
    G = A - B @ K
    naive = G @ Q + Q @ G.T
    assert np.linalg.eigvalsh(naive)[-1] < 0  # float64 without outward rounding accepts
    zero = np.zeros((1, 1, 1))
    enc = VertexEnclosure(
        Interval.point(A[None]),
        Interval.point(B[None]),
        Interval.point(zero),
        Interval.point(np.zeros((1, 1, 4))),
        Interval.point(zero),
        Interval.point(zero),
        K[None],
    )
    terms = enc.terms([((0, 0),)])
    assert terms.A.mid[0, 0, 0] + terms.A.rad[0, 0, 0] >= 1  # the true value +1 is inside
    check = check_lmis(enclose_lmis(LYAPUNOV, Q, terms), Q)
    assert not check.verified


def test_compiled_enclosures_equal_the_tree_walk_on_every_shipped_spec():
    from pathlib import Path

    from lpvtool.numerics.intervals import enclose_matrix, enclose_matrix_at
    from lpvtool.plant.model import build_model
    from lpvtool.spec import load_spec

    for path in sorted(Path("specs").glob("*.yaml")):
        model = build_model(load_spec(path))
        for name, M in model.matrices.items():
            fast = enclose_matrix_at(M, model.symbols, model.polytope.vertices)
            for v, got in zip(model.polytope.vertices, fast, strict=True):
                ref = enclose_matrix(M, model.symbols, v)
                for a, b in zip(ref.ravel(), got.ravel(), strict=True):
                    assert a.mid() == b.mid() and a.rad() == b.rad(), (path, name)
