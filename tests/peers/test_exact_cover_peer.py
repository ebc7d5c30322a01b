"""The covering on python-flint (:mod:`lpvtool.plant.exact_cover`) against its sympy peer.

On the shipped specs with ``scheduling:`` (and the buck under ``--cover``), and on
random one- and two-parameter plants built of the constructs of issue 19's covering
target (1/p, √(a − b·p), products, powers): the same fictitious parameters (values,
texts as sympy prints them, bounds), the same kept and dropped parameters, the same
rewritten plant, and rates (R1) that agree.
"""

from __future__ import annotations

import random
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import sympy

from lpvtool.lmi.pdlf.rate_map import rates_through
from lpvtool.lmi.pdlf.types import RateBox
from lpvtool.numerics.exact import exact_symbol
from lpvtool.plant.cover import auto_cover, schedule_model
from lpvtool.plant.model import build_model
from lpvtool.spec.expr import parse_expression
from lpvtool.spec.load import load_spec, parse_spec

ROOT = Path(__file__).resolve().parents[2]


def _sympy_model(model):
    """The same model as the loader's sympy fallback gives it (no exact entries)."""
    return replace(model, exact=None, matrices={n: model.matrices[n] for n in model.matrices})


def _same(exact_pair, sympy_pair, plant):
    (new_e, cov_e), (new_s, cov_s) = exact_pair, sympy_pair
    assert cov_e.coordinates == cov_s.coordinates
    assert cov_e.kept == cov_s.kept and cov_e.dropped == cov_s.dropped
    symbols = {str(s): s for s in plant.symbols}
    for fe, fs in zip(cov_e.fictitious, cov_s.fictitious, strict=True):
        assert fe.name == fs.name
        text = fe.as_dict()["expression"]
        assert sympy.simplify(parse_expression(text, symbols) - fs.expression) == 0
        assert text == str(fs.expression)  # printed as sympy prints it
        assert (fe.lower, fe.upper) == (fs.lower, fs.upper)
    assert new_e.polytope.names == new_s.polytope.names
    assert np.array_equal(new_e.polytope.lower, new_s.polytope.lower)
    assert np.array_equal(new_e.polytope.upper, new_s.polytope.upper)
    for name in new_s.matrices:
        assert new_e.entry_texts(name) == new_s.entry_texts(name)
        diff = (new_e.matrices[name] - new_s.matrices[name]).applyfunc(sympy.expand)
        assert diff == sympy.zeros(*diff.shape)
        assert new_e.dependence[name].kind == new_s.dependence[name].kind


@pytest.mark.parametrize("spec", ["buck_inv_r", "buck_synth"])
def test_declared_scheduling_is_sympys(spec):
    loaded = load_spec(ROOT / "specs" / f"{spec}.yaml")
    assert loaded.exact_scheduling is not None  # read on python-flint
    plant = build_model(loaded)
    mine = schedule_model(plant, {}, declared=True, exact=loaded.exact_scheduling)
    theirs = schedule_model(_sympy_model(plant), dict(loaded.scheduling), declared=True)
    _same(mine, theirs, plant)


def test_the_buck_cover_is_sympys():
    plant = build_model(load_spec(ROOT / "specs" / "buck.yaml"))
    _same(auto_cover(plant), auto_cover(_sympy_model(plant)), plant)


# the loader reads a θ-atom (√(3 − p), sin p) with sympy (exact_read.check_atoms): rational
# constructs only here, as the flint pass gives them
_ONE = ["1/p", "p**2", "1/(p + 1)", "p/(p + 2)", "1/p**2", "p**3/(p + 1)"]
_TWO = ["1/q", "p/q", "1/(p + q)", "q**2", "p*q", "1/(p*q)", "p/(p*q + 1)"]


def _random_plant(rng: random.Random, two: bool) -> str:
    pool = _TWO + _ONE if two else _ONE
    entries = []
    for _ in range(4):
        factors = rng.sample(pool, rng.randint(1, 2))
        c = rng.choice(["1", "-2", "3/7", "5"])
        entries.append(f'"{c}*' + "*".join(f"({f})" for f in factors) + '"')
    params = "{p: [0.5, 2], q: [1, 3]}" if two else "{p: [0.5, 2]}"
    return f"""
name: random
parameters: {params}
states: [x1, x2]
inputs: [u]
model:
  A: [[{entries[0]}, {entries[1]}], [{entries[2]}, 0]]
  B: [[0], [{entries[3]}]]
design: {{method: lqr}}
"""


@pytest.mark.parametrize("seed", range(12))
def test_random_covers_agree_with_sympys(seed):
    """Each sympy ρ is one of ours up to an affine image; the rewritten plants agree.

    sympy expands denominators with their content (1/(7p² + 21p + 14)), the exact entries
    keep them monic (1/(p² + 3p + 2)): the same parameter up to a factor, so the bounds
    are compared on the image, and the plants at ξ(θ).
    """
    from lpvtool.plant.cover import affine_image

    rng = random.Random(seed)
    text = _random_plant(rng, two=seed % 2 == 1)
    plant = build_model(parse_spec(text, file="r.yaml"))
    assert plant.exact is not None
    new_e, cov_e = auto_cover(plant)
    _, cov_s = auto_cover(_sympy_model(plant))
    assert all(isinstance(f.expression, type(plant.exact["A"][0])) for f in cov_e.fictitious)
    symbols = {str(x): x for x in plant.symbols}
    ours = [(parse_expression(f.as_dict()["expression"], symbols), f) for f in cov_e.fictitious]
    assert len(ours) <= len(cov_s.fictitious)  # reduced entries never need more
    # with fewer parameters (the quotient + remainder split, exact_cover._terms) the
    # factors differ from sympy's: only the plant at ξ(θ) is compared below
    same_count = len(ours) == len(cov_s.fictitious)
    for fs in cov_s.fictitious if same_count else ():
        hits = [
            (image, fe)
            for e, fe in ours
            if (image := affine_image(fs.expression, e, plant.symbols)) is not None
        ]
        assert hits, f"{fs.expression} is no image of {[str(e) for e, _ in ours]}"
        (c, d), fe = hits[0]
        lo, hi = sorted((float(c) * fe.lower + float(d), float(c) * fe.upper + float(d)))
        width = fs.upper - fs.lower
        assert lo <= fs.lower + 1e-9 * width and hi >= fs.upper - 1e-9 * width
        if c == 1 and d == 0:
            assert (fe.lower, fe.upper) == (fs.lower, fs.upper)
    lo, hi = plant.polytope.lower, plant.polytope.upper
    grid = np.stack(np.meshgrid(*[np.linspace(a, b, 5) for a, b in zip(lo, hi, strict=False)]), -1)
    theta = grid.reshape(-1, len(lo))
    xi = cov_e.schedule(plant.parameter_names)(theta)
    assert np.all(xi >= new_e.polytope.lower) and np.all(xi <= new_e.polytope.upper)
    for name in ("A", "B"):
        want = plant.evaluate(name, theta)
        got = new_e.evaluate(name, xi)
        assert np.allclose(got, want, rtol=1e-11, atol=1e-11)


@pytest.mark.parametrize("text", ["1/p", "sqrt(3 - p)", "p/(p + 2)", "1/(p*q)", "sqrt(p + q)"])
def test_rates_through_exact_contain_sympys(text):
    from lpvtool.spec.exact_expr import ExactNames, parse_exact

    names = ("p", "q")
    symbols = {n: sympy.Symbol(n, real=True) for n in names}
    rates = RateBox(names, ((-1.0, 2.0), (-0.5, 0.5)))
    lower, upper = np.array([0.5, 1.0]), np.array([2.0, 3.0])
    exact = parse_exact(text, ExactNames(names))
    mine = rates_through(
        ("xi",), [exact], [exact_symbol(n, names) for n in names], lower, upper, rates
    )
    theirs = rates_through(
        ("xi",), [parse_expression(text, symbols)], list(symbols.values()), lower, upper, rates
    )
    (lo_e, hi_e), (lo_s, hi_s) = mine.bounds[0], theirs.bounds[0]
    assert lo_e <= hi_e
    # both are rigorous; the exact one is no wider than sympy's beyond rounding
    assert lo_e >= lo_s - 4 * np.spacing(abs(lo_s)) and hi_e <= hi_s + 4 * np.spacing(abs(hi_s))


#: Scheduling expressions whose sympy form is their reduced one: the same code, bit for bit.
SAME_CODE = [
    "E",
    "1/R",
    "(E + 1)/(R*T)",
    "-3*E/(7*R)",
    "R**2",
    "1/(E+R)",
    "E*R*T",
    "3/(2*E*R)",
    "1/R**2",
    "E/(E+R+1)",
    "E*R + 2",
    "1 - 2*E",
    "E**2 + R + T + 1",
]


def _schedulings(texts):
    from lpvtool.export.schedule import Scheduling
    from lpvtool.spec.exact_expr import ExactNames, parse_exact

    names = ("E", "R", "T")
    symbols = {n: sympy.Symbol(n, real=True) for n in names}
    box = dict(
        parameters=names,
        lower=np.array([0.0, 0.1, 0.5]),
        upper=np.array([40.0, 3.0, 2.0]),
        coordinates=tuple(f"x{i}" for i in range(len(texts))),
    )
    theirs = Scheduling(expressions=tuple(parse_expression(t, symbols) for t in texts), **box)
    mine = Scheduling(expressions=tuple(parse_exact(t, ExactNames(names)) for t in texts), **box)
    return mine, theirs


def test_exported_schedule_code_from_exact_values_is_sympys():
    mine, theirs = _schedulings(SAME_CODE)
    assert mine.exact and not theirs.exact
    assert [c.python for c in mine.codes] == [c.python for c in theirs.codes]
    assert [c.c for c in mine.codes] == [c.c for c in theirs.codes]
    assert [c.flops for c in mine.codes] == [c.flops for c in theirs.codes]
    assert mine.texts == theirs.texts
    theta = np.random.default_rng(5).random((500, 3)) * [40.0, 2.9, 1.5] + [0.0, 0.1, 0.5]
    assert np.array_equal(mine.evaluate(theta), theirs.evaluate(theta))


def test_a_sum_of_fractions_is_written_reduced_and_agrees_within_rounding():
    """sympy keeps 2E/R − 1/(3T) as written; the exact value is (2ET − R/3)/(RT)."""
    mine, theirs = _schedulings(["2*E/R - 1/(3*T)"])
    assert mine.codes[0].python != theirs.codes[0].python
    theta = np.random.default_rng(6).random((500, 3)) * [40.0, 2.9, 1.5] + [0.0, 0.1, 0.5]
    assert np.allclose(mine.evaluate(theta), theirs.evaluate(theta), rtol=1e-13, atol=1e-13)


def _flat(rng: random.Random, names, terms: int) -> str:
    out = []
    for _ in range(terms):
        parts = [rng.choice(names) for _ in range(rng.randint(0, 2))]
        c = rng.choice(["1", "-1", "2", "-3/7", "5"])
        out.append("*".join([c, *parts]))
    return " + ".join(out)


def test_factor_text_prints_quotients_as_sympy_does():
    """factor_text of num/den (reduced, den monic) is sympy's str of the same quotient."""
    from lpvtool.numerics.exact_text import sympy_like
    from lpvtool.spec.exact_expr import ExactNames, parse_exact
    from lpvtool.spec.expr import ExpressionError

    names = ("E", "R", "rho")
    symbols = {n: sympy.Symbol(n, real=True) for n in names}
    rng = random.Random(19)
    printed = 0
    for _ in range(300):
        text = f"({_flat(rng, names, rng.randint(1, 3))})/({_flat(rng, names, rng.randint(1, 3))})"
        try:
            value = parse_exact(text, ExactNames(names))
        except (ZeroDivisionError, ArithmeticError, ValueError, ExpressionError):
            continue
        got = sympy_like(value)
        if got is None:
            continue
        # sympy's str of the same (reduced) quotient, read from its parts
        back = parse_expression(got, symbols)
        assert sympy.cancel(back - parse_expression(text, symbols)) == 0, text
        num, den = (str(p).replace("^", "**") for p in (value.num, value.den))
        assert got == str(parse_expression(f"({num})/({den})", symbols)), text
        printed += 1
    assert printed > 150


@pytest.mark.parametrize(
    "entry",
    [
        "0.9 - sqrt(2 - p) - 1/sqrt(2 - p)",  # issue 19's covering example (sqrt_cover)
        "-sqrt(2 - p) - 3",
        "2*sin(p) - 1",
        "-exp(p)/4 - 1/(p + 1)",
    ],
)
def test_theta_atoms_cover_as_sympy_does(entry):
    """Atoms of θ, read by the loader's flint pass, cover as the sympy reading does.

    The loader's exact model (the flint pass holds θ-atoms) against the sympy reading of
    the same text: the fictitious parameters, their texts and bounds, and the rewritten
    plant agree.
    """
    text = (ROOT / "tests/data/refine/sqrt_cover.yaml").read_text()
    text = text.replace('"0.9 - sqrt(2 - p) - 1/sqrt(2 - p)"', f'"{entry}"')
    exact_model = build_model(parse_spec(text, file="a.yaml"))
    assert exact_model.exact is not None  # the flint pass holds θ-atoms
    model = build_model(parse_spec(text, file="a.yaml", exact=False))
    new_e, cov_e = auto_cover(exact_model)
    new_s, cov_s = auto_cover(model)
    assert all(type(f.expression).__name__ == "Exact" for f in cov_e.fictitious)
    # the same parameters, texts and bounds (the numbering ρ_k may differ: a set)
    ours = {f.as_dict()["expression"]: (f.lower, f.upper) for f in cov_e.fictitious}
    theirs = {str(f.expression): (f.lower, f.upper) for f in cov_s.fictitious}
    assert ours == theirs
    assert cov_e.kept == cov_s.kept and cov_e.dropped == cov_s.dropped
    theta = np.linspace(model.polytope.lower, model.polytope.upper, 41)
    xi = cov_e.schedule(model.parameter_names)(theta)
    assert np.allclose(new_e.evaluate("A", xi), model.evaluate("A", theta), rtol=1e-12)
