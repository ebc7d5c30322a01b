"""Code and text generated from exact entries, against sympy (the test's reference).

``simulate`` evaluates A(θ), B(θ), θ(t), its denominators' factors and dθ/dt through
functions written from the exact entries. On the shipped specs they must give sympy
``lambdify``'s floats bit for bit where the old path did (the recorded trajectories
stay identical), and sympy's derivative within rounding. A report prints a flat sum
entry (``1 - 2*theta``) through ``sympy_sum_text``: sympy's ``str``, without sympy.
"""

from __future__ import annotations

import math
import random
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy

from lpvtool.numerics.evaluate import lambdify_safe
from lpvtool.numerics.exact import exact_number, exact_symbol, sympy_sum_text
from lpvtool.numerics.exact_code import derivative_functions, entry_functions, step_arguments
from lpvtool.plant.model import build_model
from lpvtool.spec.exact_expr import ExactNames, flat_sum, parse_exact
from lpvtool.spec.expr import parse_expression
from lpvtool.spec.load import load_spec

ROOT = Path(__file__).resolve().parents[2]
SPECS = sorted(ROOT.glob("specs/*.yaml"))


@pytest.mark.parametrize("path", SPECS, ids=[p.stem for p in SPECS])
def test_plant_functions_are_lambdifys_floats(path):
    model = build_model(load_spec(path))
    if model.exact is None:
        pytest.skip("read by sympy")
    rng = np.random.default_rng(7)
    lo, hi = model.polytope.lower, model.polytope.upper
    names = model.parameter_names
    for name in ("A", "B"):
        ours = entry_functions(model.exact[name], names, module="math")
        theirs = lambdify_safe(list(model.symbols), list(model.matrices[name]), modules="math")
        for theta in rng.uniform(lo, hi, size=(200, len(names))):
            a = [float(v) for v in ours(*theta)]
            b = [float(v) for v in theirs(*theta)]
            assert a == b, (name, theta)


def _signal(text: str):
    t = ("t",)
    table = {"t": exact_symbol("t", t), "C": exact_number(Fraction(47, 10**6), t)}
    return parse_exact(text, ExactNames.of(t, table), extra_functions=("step",))


SIGNALS = [
    "20 + 18*sin(40*pi*t)",
    "1.55 + 1.3*sin(40*pi*t)",
    "15 - 2*step(t - 0.005)",
    "exp(-t/3)*cos(2*t) + sqrt(1 + t**2)",
    "log(2 + t)/(1 + t**2) + tan(t/4)",
    "abs(t - 0.5)*C",
]


@pytest.mark.parametrize("text", SIGNALS)
def test_signals_and_derivatives_against_sympy(text):
    value = _signal(text)
    ts = sympy.Symbol("t", real=True)
    names = {"t": ts, "C": sympy.Rational(47, 10**6)}
    functions = {
        "sin": sympy.sin,
        "cos": sympy.cos,
        "tan": sympy.tan,
        "exp": sympy.exp,
        "log": sympy.log,
        "sqrt": sympy.sqrt,
        "abs": sympy.Abs,
        "step": lambda x: sympy.Heaviside(x, 1),
    }
    expr = parse_expression(text, names, functions=functions)
    tt = np.linspace(0.01, 0.99, 97)
    f = entry_functions([value], ("t",), module="numpy")
    g = sympy.lambdify(
        [ts], expr, modules=[{"Heaviside": lambda x, h: np.heaviside(x, h)}, "numpy"]
    )
    np.testing.assert_allclose(f(tt)[0], g(tt), rtol=1e-14, atol=1e-14)
    scalar = entry_functions([value], ("t",), module="math")
    np.testing.assert_allclose([scalar(x)[0] for x in tt], g(tt), rtol=1e-14, atol=1e-14)
    df = derivative_functions([value], ("t",), 0)
    derivative = sympy.diff(expr, ts).replace(sympy.DiracDelta, lambda *a: sympy.Integer(0))
    dg = sympy.lambdify([ts], derivative, "numpy")
    away = tt[np.abs(tt - 0.005) > 1e-6]
    d_ours = np.broadcast_to(np.asarray(df(away)[0], dtype=float), away.shape)
    d_theirs = np.broadcast_to(np.asarray(dg(away), dtype=float), away.shape)
    np.testing.assert_allclose(d_ours, d_theirs, rtol=1e-12, atol=1e-12)
    assert bool(step_arguments(value)) == ("step" in text)


def test_a_pole_raises_in_the_scalar_code_and_is_inf_in_numpy():
    value = _signal("1/(t - 1/2)")
    with pytest.raises(ZeroDivisionError):
        entry_functions([value], ("t",), module="math")(0.5)
    with np.errstate(divide="ignore"):
        values = entry_functions([value], ("t",), module="numpy")(np.array([0.5]))
    assert math.isinf(values[0][0])


def test_unused_atoms_are_not_computed_and_constants_broadcast():
    """log(t - 1) cancels out: it is not evaluated (math.log would raise at t = 0.5)."""
    value = _signal("log(t - 1) - log(t - 1) + 2")
    assert entry_functions([value], ("t",), module="math")(0.5) == [2.0]


def _random_sum(rng: random.Random) -> str:
    parts = []
    for _ in range(rng.randint(2, 4)):
        c = rng.choice(["1", "2", "-1", "-3", "3/7", "-5/2", "7", "0.25"])
        f = "*".join(
            rng.choice(["E", "R", "theta", "a_1", "E**2", "R**3", "theta**2"])
            for _ in range(rng.randint(0, 3))
        )
        parts.append(c + ("*" + f if f else ""))
    return rng.choice([" + ", " - "]).join(parts)


def test_sum_text_is_sympys_str_on_flat_sums():
    """sympy_sum_text prints a flat polynomial text as sympy's str of its reading."""
    names = ("E", "R", "theta", "a_1")
    symbols = {n: sympy.Symbol(n, real=True) for n in names}
    rng = random.Random(11)
    texts = ["1 - 2*theta", "2 - theta**2", "1 - E*theta", "-1 + 2*theta", "E*R + E - R"]
    texts += [_random_sum(rng) for _ in range(300)]
    printed = 0
    for text in texts:
        assert flat_sum(text), text
        got = sympy_sum_text(parse_exact(text, ExactNames(names)))
        if got is not None:
            printed += 1
            assert got == str(parse_expression(text, symbols)), text
    assert printed > 200


@pytest.mark.parametrize(
    "text", ["2*(1 - theta)", "(theta + 1)**2", "sin(theta) + 1", "1/(theta + 1)", "theta**0.5"]
)
def test_a_text_that_sympy_keeps_unexpanded_is_not_flat(text):
    assert not flat_sum(text)
