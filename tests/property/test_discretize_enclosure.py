"""Property: the zoh remainder (Z1) encloses the true discretisation of random plants.

Random 2-state plants, affine or rational in one or two parameters, random Ts, degree
and cells: at random θ of every cell and of the box, scipy's expm of the augmented matrix
(Van Loan) lies within the model's remainder (plus float64 noise).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from lpvtool.plant.discretize import discretize_zoh
from lpvtool.plant.model import LPVModel, build_model
from lpvtool.spec.load import parse_spec

_small = st.integers(min_value=-3, max_value=3)


def _entry(draw: st.DrawFn, names: list[str]) -> str:
    c0, c1 = draw(_small), draw(_small)
    name = draw(st.sampled_from(names))
    form = draw(st.sampled_from(["affine", "rational", "constant"]))
    if form == "constant":
        return str(c0)
    if form == "affine":
        return f"{c0} + {c1}*{name}"
    return f"{c0} + {c1}/({name} + 2)"


@st.composite
def plants(draw: st.DrawFn) -> str:
    names = draw(st.sampled_from([["a"], ["a", "b"]]))
    A = [[_entry(draw, names) for _ in range(2)] for _ in range(2)]
    B = [[_entry(draw, names)] for _ in range(2)]
    params = "\n".join(f"  {n}: [0, 1]" for n in names)
    rows = lambda M: "[" + ", ".join("[" + ", ".join(f'"{e}"' for e in r) + "]" for r in M) + "]"  # noqa: E731
    return (
        f"name: random\nparameters:\n{params}\nstates: [x1, x2]\ninputs: [u]\n"
        f"model:\n  A: {rows(A)}\n  B: {rows(B)}\ndesign:\n  method: none\n"
    )


def _check(plant: LPVModel, model: LPVModel, Ts: float, rng: np.random.Generator) -> None:
    p = model.polytope
    points = np.vstack([p.lower + (p.upper - p.lower) * rng.random((6, len(p.names))), p.vertices])
    assert model.remainder is not None
    for theta in points:
        A, B, Bw = (plant.evaluate(k, theta) for k in ("A", "B", "Bw"))
        M = np.zeros((4, 4))
        M[:2, :2], M[:2, 2:3], M[:2, 3:4] = A, B, Bw
        E = scipy.linalg.expm(M * Ts)
        for name, true in (("A", E[:2, :2]), ("B", E[:2, 2:3]), ("Bw", E[:2, 3:4])):
            error = np.abs(model.evaluate(name, theta) - true)
            slack = 1e-12 * max(1.0, float(np.max(np.abs(true))))
            assert np.all(error <= model.remainder.bound(name, true.shape) + slack), (
                name,
                theta,
                error,
                model.remainder.bound(name, true.shape),
            )


@settings(max_examples=12)
@given(
    text=plants(),
    Ts=st.sampled_from([0.01, 0.1, 0.5]),
    degree=st.integers(min_value=1, max_value=3),
    cells=st.integers(min_value=1, max_value=3),
)
def test_the_remainder_encloses_random_plants(
    text: str, Ts: float, degree: int, cells: int
) -> None:
    plant = build_model(parse_spec(text))
    zoh = discretize_zoh(plant, Ts, degree=degree, cells=cells)
    rng = np.random.default_rng(0)
    for model in (zoh.model, *zoh.cell_models()):
        _check(plant, model, Ts, rng)
