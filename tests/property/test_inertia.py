"""The instability proof by the inertia theorem (lpvtool.numerics.interval64.prove_unstable).

It replaces "a float eigenvalue with Re λ beyond its error bound": that bound rested
on an assumed eigensolver backward error and on Bauer–Fike, which bounds the true
eigenvalues' distance to the computed ones, not the other way round.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from lpvtool.numerics.interval64 import Interval, prove_unstable


def point(M: list[list[float]] | np.ndarray, rad: float = 0.0) -> Interval:
    M = np.asarray(M, dtype=float)
    return Interval(M, np.full(M.shape, rad))


@pytest.mark.parametrize(
    "M",
    [
        [[1.0]],
        [[0.0, 1.0], [-1.0, 1e-3]],  # an oscillation growing slowly
        [[-1.0, 1e6], [0.0, 1e-6]],  # far from normal, one small unstable mode
        [[1e-3, 1.0], [0.0, 1e-3]],  # a Jordan block
        np.diag([-5.0, -1.0, 2.0, -3.0]),
    ],
)
def test_unstable_matrices_are_proven_unstable(M: list[list[float]]) -> None:
    proof = prove_unstable(point(M))  # exact matrices; radii are in the cases below
    assert proof.proven, proof.how
    assert "inertia theorem" in proof.how


@pytest.mark.parametrize(
    ("M", "rad"),
    [
        ([[1e-12]], 2e-12),  # the enclosure holds stable matrices too
        ([[0.0, 1.0], [-1.0, 0.0]], 0.0),  # on the imaginary axis: not Re λ > 0
        ([[-1.0]], 0.0),
        ([[0.0, 1.0], [-1.0, -1e-3]], 1e-9),
        # unstable at the midpoint, but a change of 1e-12 in the (2, 1) entry moves the
        # small eigenvalue by about 1e6 · 1e-12 = 1e-6: the enclosure holds stable ones
        ([[-1.0, 1e6], [0.0, 1e-6]], 1e-12),
    ],
)
def test_what_may_be_stable_is_never_proven_unstable(M: list[list[float]], rad: float) -> None:
    assert not prove_unstable(point(M, rad)).proven


@given(
    arrays(np.float64, (3, 3), elements=st.floats(-10, 10)),
    st.floats(1e-6, 10),
)
def test_hurwitz_matrices_are_never_proven_unstable(B: np.ndarray, shift: float) -> None:
    """−(BᵀB + sI) + (C − Cᵀ) is Hurwitz: its symmetric part is negative definite."""
    C = np.triu(B, 1)
    A = -(B.T @ B + shift * np.eye(3)) + (C - C.T)
    assert not prove_unstable(point(A)).proven


def test_a_non_finite_matrix_proves_nothing() -> None:
    assert not prove_unstable(point([[np.inf]])).proven
