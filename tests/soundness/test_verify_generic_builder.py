"""verify_certificate with a builder the batched encloser does not know (synthesis blocks).

The generic path evaluates the builder in interval arithmetic and proves −F ≻ 0 by the
shifted Cholesky test; it must accept a true certificate and refuse a false one.
"""

from __future__ import annotations

import numpy as np
import pytest

from lpvtool.lmi.families import LoopData, lyapunov_lmi
from lpvtool.lmi.verify import verify_certificate
from lpvtool.numerics.intervals import IV_OPS


def wrapped(ops, Q, d, *, Pi=None, g=None):  # not the same object as families.lyapunov_lmi
    return lyapunov_lmi(ops, Q, d, Pi=Pi, g=g)


def enclosed(A: np.ndarray) -> dict[tuple[int, int], LoopData]:
    n = A.shape[0]
    z = np.zeros((n, 1))
    return {
        (0, 0): LoopData(
            IV_OPS.const(A), IV_OPS.const(z), IV_OPS.const(z.T), IV_OPS.const(np.zeros((1, 1)))
        )
    }


def test_a_true_certificate_is_verified() -> None:
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    Q = np.array([[2.0, 0.5], [0.5, 1.0]])
    assert np.max(np.linalg.eigvalsh(A @ Q + Q @ A.T)) < 0
    v = verify_certificate(wrapped, Q, [[(0, 0)]], enclosed(A))
    assert v.verified, v.message


def test_a_false_certificate_is_refused() -> None:
    A = np.array([[-1.0, 0.0], [0.0, 1e-12]])  # one unstable mode, barely
    v = verify_certificate(wrapped, np.eye(2), [[(0, 0)]], enclosed(A))
    assert not v.verified


def test_float_data_are_refused_not_trusted() -> None:
    A = -np.eye(2)
    z = np.zeros((2, 1))
    data = {(0, 0): LoopData(A, z, z.T, np.zeros((1, 1)))}
    with pytest.raises(ValueError, match="interval enclosures"):
        verify_certificate(wrapped, np.eye(2), [[(0, 0)]], data)
