"""The LMI family registry (issue 18): one module names the families, and every
registered family's equation gives the same matrix in float and in interval arithmetic."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import lpvtool
from lpvtool.lmi.enclosure import enclose_lmis, term_intervals
from lpvtool.lmi.families import BY_BUILDER, FAMILIES, NUMPY, Family, LoopData, get
from lpvtool.numerics.intervals import IV_OPS, mid_rad, to_interval

PACKAGE = Path(lpvtool.__file__).parent
REGISTRY = PACKAGE / "lmi" / "families" / "__init__.py"


def test_only_the_registry_names_the_families():
    """No module but the registry holds a family name as a string literal: code
    dispatches on Family fields, and JSON values come from ``family.name``."""
    names = {f.name for f in FAMILIES.values()}
    assert names == {"lyapunov", "lq", "brl"}
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path == REGISTRY:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Constant) and node.value in names:
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno}: {node.value!r}")
    assert not found, "family names outside the registry:\n" + "\n".join(found)


def test_the_registry_looks_families_up_by_name_and_by_builder():
    for name, family in FAMILIES.items():
        assert get(name) is family
        assert get(family) is family
        assert BY_BUILDER[family.lmi] is family
        assert family.name in repr(family)
        assert set(family.domain) <= {"continuous", "discrete"}
        assert family.settles_through is None or family.settles_through in FAMILIES.values()
    with pytest.raises(ValueError, match="unknown LMI family"):
        get("h2")


def _random_case(seed: int) -> tuple[LoopData, np.ndarray, np.ndarray, float]:
    rng = np.random.default_rng(seed)
    n, nw, nz = (int(k) for k in rng.integers(1, 4, size=3))
    d = LoopData(
        rng.normal(size=(n, n)) - 2 * np.eye(n),
        rng.normal(size=(n, nw)),
        rng.normal(size=(nz, n)),
        rng.normal(size=(nz, nw)),
    )
    M = rng.normal(size=(n, n))
    Q = M @ M.T + n * np.eye(n)
    R = rng.normal(size=(n, n))
    Pi = R @ R.T + np.eye(n)
    return d, Q, Pi, float(rng.uniform(0.5, 3.0))


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("family", list(FAMILIES.values()), ids=lambda f: f.name)
def test_every_family_gives_one_matrix_in_float_and_interval_arithmetic(
    family: Family, seed: int
) -> None:
    """family.lmi on numpy, on mpmath intervals (the any-builder verification) and the
    batched interval64 enclosure of family.tail (the default verification) agree: the
    float matrix lies in both enclosures, up to its own rounding."""
    d, Q, Pi, g = _random_case(seed)
    F = np.asarray(family.lmi(NUMPY, Q, d, Pi=Pi, g=g), dtype=float)
    slack = 1e-12 * max(1.0, float(np.abs(F).max()))

    d_iv = LoopData(*(IV_OPS.const(x) for x in (d.A, d.Bw, d.C, d.Dw)))
    mid, rad = mid_rad(family.lmi(IV_OPS, Q, d_iv, Pi=Pi, g=to_interval(g)))
    assert mid.shape == F.shape
    assert np.all(np.abs(F - mid) <= rad + slack)

    enc = enclose_lmis(family, Q, term_intervals([[(0, 0)]], {(0, 0): d}), Pi=Pi, g=g)
    assert enc.mid.shape == (1, *F.shape)
    assert np.all(np.abs(F - enc.mid[0]) <= enc.rad[0] + slack)
