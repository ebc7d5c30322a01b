"""What the tests of the direct Clarabel assembly share (peers/test_assemble, unit/test_schur).

Imported as ``conic_helpers`` (like ``peers_cvxpy``).
"""

from __future__ import annotations

from typing import Any

import numpy as np


def random_sizes(rng: np.random.Generator) -> tuple[int, int, int, list[int]]:
    """A random problem's sizes: n states, nw inputs, nz outputs and the terms' widths.

    n ∈ [1, 4], nw, nz ∈ [1, 2]; one to five terms of one or two loops each. The draws
    are made in this order, so a seed gives the same problem wherever it is used.
    """
    n, nw, nz = int(rng.integers(1, 5)), int(rng.integers(1, 3)), int(rng.integers(1, 3))
    widths = [int(w) for w in rng.integers(1, 3, size=int(rng.integers(1, 6)))]
    return n, nw, nz, widths


def assert_same_conic_data(mine: Any, ref: dict[str, Any]) -> None:
    """The assembled problem ``mine`` hands Clarabel the data PICOS's conversion made.

    ``ref`` holds PICOS's ``A`` (sparse), ``b``, ``q`` and ``cones``. A and b agree to
    1e-13 of their largest entry (at least 1), q and the cones exactly.
    """
    scale = max(1.0, float(np.abs(ref["A"]).max()))
    assert mine.A.shape == ref["A"].shape
    np.testing.assert_allclose(mine.A.toarray(), ref["A"].toarray(), rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(
        mine.b, ref["b"], rtol=0, atol=1e-13 * max(1.0, np.abs(ref["b"]).max())
    )
    np.testing.assert_array_equal(mine.q, ref["q"])
    assert [str(c) for c in mine.clarabel_cones()] == [str(c) for c in ref["cones"]]
