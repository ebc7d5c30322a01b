"""Dependence classes, common coordinates and compiled evaluation."""

import numpy as np
import pytest
import sympy
from plants import exp1_plant

from lpvtool.errors import ModelError
from lpvtool.plant.model import build_model, classify_entries, common_coordinates
from lpvtool.spec import load_spec, parse_spec

E, R = sympy.symbols("E R", real=True)
V = np.array([[0, 0.1], [40, 0.1], [0, 3], [40, 3]], dtype=float)


@pytest.mark.parametrize(
    ("entries", "kind"),
    [
        ([sympy.Integer(3)], "constant"),
        ([2 * E + R, sympy.Integer(1)], "affine"),
        ([E * R, E], "multi_affine"),
        ([1 / R, E / R], "rational_multi_affine"),
        ([E**2], "other"),
        ([sympy.sin(E)], "other"),
        ([1 / (R**2)], "other"),
    ],
)
def test_classification(entries, kind):
    assert classify_entries(entries, (E, R), V).kind == kind


def test_common_denominator_that_vanishes_at_a_vertex_has_no_sign():
    # d = E·R is multi-affine, but it is 0 at the E = 0 vertices.
    dep = classify_entries([1 / R, 1 / E], (E, R), V)
    assert dep.kind == "rational_multi_affine"
    assert dep.denominator_sign == 0


def test_buck_dependence_and_denominator_signs():
    model = build_model(load_spec("specs/buck.yaml"))
    dep = model.dependence
    assert dep["A"].kind == "rational_multi_affine"
    assert str(dep["A"].denominator) == "R"
    assert dep["A"].denominator_at_vertices == pytest.approx((0.1, 0.1, 3.0, 3.0), abs=1e-16)
    assert dep["A"].denominator_sign == 1
    assert dep["B"].kind == "affine"
    assert dep["C"].kind == "constant"
    coords = common_coordinates(model, ("A", "B"))
    assert coords.kind == "beta"


def test_lambdify_matches_subs_on_many_points():
    model = build_model(load_spec("specs/buck.yaml"))
    rng = np.random.default_rng(1)
    p = model.polytope
    th = p.lower + rng.random((200, 2)) * (p.upper - p.lower)
    A = model.evaluate("A", th)
    assert A.shape == (200, 2, 2)
    for k in (0, 57, 199):
        exact = model.matrices["A"].subs({E: th[k, 0], R: th[k, 1]})
        np.testing.assert_allclose(A[k], np.array(exact, dtype=float), rtol=1e-13)
    # constant entries broadcast
    assert model.evaluate("C", th).shape == (200, 2, 2)


def test_theta_outside_box_is_an_error():
    model = build_model(load_spec("specs/buck.yaml"))
    with pytest.raises(ModelError, match="outside the parameter box"):
        model.evaluate("A", np.array([10.0, 0.0]))


def test_singular_model_is_reported_not_nan():
    text = """
name: s
parameters: {E: [0, 1], R: [0, 1]}
states: [x]
inputs: [u]
model: {A: [["-1/R"]], B: [[1]]}
design: {method: lqr}
"""
    model = build_model(parse_spec(text, file="s.yaml"))
    with pytest.raises(ModelError, match="not finite"):
        model.evaluate("A", np.array([0.5, 0.0]))
    coords = common_coordinates(model, ("A",))
    assert coords.kind == "none"


def test_public_api_is_exported():
    import lpvtool

    for name in lpvtool.__all__:
        assert getattr(lpvtool, name) is not None
    with pytest.raises(AttributeError):
        lpvtool.no_such_name  # noqa: B018


# -- issue 13 (3): spec names never collide with names of the generated code -----

import builtins  # noqa: E402
import json  # noqa: E402
import keyword  # noqa: E402
import math  # noqa: E402

from lpvtool.numerics.evaluate import entry_evaluator, lambdify_safe  # noqa: E402
from lpvtool.pipeline.run import check_options, check_spec, design_for, prepare  # noqa: E402


def _reserved_names() -> list[str]:
    """Every name of the namespaces lambdify prints into: numpy, math, sympy, builtins."""
    pool = set(dir(np)) | set(dir(math)) | set(dir(sympy)) | set(dir(builtins))
    pool |= {"e", "E", "pi", "I", "N", "S", "Q", "O", "beta", "gamma", "zeta", "lambda"}
    pool |= {"_lambdifygenerated", "_Dummy_1", "_Dummy_2", "numpy", "math", "x", "inf", "nan"}
    return sorted(n for n in pool if n.isidentifier())


def test_lambdify_safe_with_every_reserved_name_as_an_argument():
    # Every reserved name is an argument of some call, beside 63 others and the names the
    # printer itself writes (e, pi, the generated function's own name): the same proof as
    # one call with all ~1,600 arguments, whose printing alone took 43 s of CPU.
    names = _reserved_names()
    chunk = 64
    for start in range(0, len(names), chunk):
        symbols = [sympy.Symbol(n, real=True) for n in names[start : start + chunk]]
        entries = [2 * s + sympy.exp(1) + sympy.pi for s in symbols]
        values = np.linspace(1.0, 2.0, len(symbols))
        got = lambdify_safe(symbols, entries)(*values)
        np.testing.assert_allclose(got, 2 * values + math.e + math.pi, rtol=1e-15)
        scalar = lambdify_safe(symbols, entries[-1], modules="math")(*values)
        assert scalar == pytest.approx(2 * values[-1] + math.e + math.pi, rel=1e-15)


def test_entry_evaluator_broadcasts_constants_and_names_the_shape():
    th = sympy.Symbol("e", real=True)
    f = entry_evaluator((th,), [sympy.Integer(3), sympy.E * th, sympy.Integer(10) ** 400 * th])
    out = f(np.array([[1.0], [2.0], [3.0]]))
    assert out.shape == (3, 3)
    np.testing.assert_array_equal(out[:, 0], 3.0)
    np.testing.assert_allclose(out[:, 1], math.e * np.array([1.0, 2.0, 3.0]))
    assert np.all(np.isinf(out[:, 2]))  # overflow is a value to report, not an OverflowError


def test_lambdify_safe_refuses_text_and_foreign_symbols():
    a, b = sympy.symbols("a b")
    with pytest.raises(ValueError, match="not among the arguments"):
        lambdify_safe((a,), [a + b])
    with pytest.raises(TypeError):
        lambdify_safe((a,), ["a + 1"])  # type: ignore[list-item]


COLLIDING = [
    "e",
    "E",
    "I",
    "N",
    "S",
    "Q",
    "O",
    "beta",
    "gamma",
    "zeta",
    "inf",
    "nan",
    "numpy",
    "math",
    "array",
    "where",
    "select",
    "absolute",
    "sign",
    "real",
    "x",
    "Abs",
    "Float",
    "Symbol",
    "Dummy",
    "_Dummy_1",
    "_lambdifygenerated",
    "euler_gamma",
    "lambda",
    "pi",
    "exp",
    "sqrt",
]


@pytest.mark.parametrize("role", ["parameter", "constant", "state"])
@pytest.mark.parametrize("name", COLLIDING)
def test_reserved_names_as_parameter_constant_and_state(name, role):
    from lpvtool.errors import SpecError

    text = exp1_plant(name, role)
    if role == "state" and name == "x1":  # pragma: no cover - not in the list
        return
    try:
        spec = parse_spec(text, file="r.yaml")
    except SpecError as exc:  # reserved in expressions, or a Python keyword: said so
        assert keyword.iskeyword(name) or name in ("pi", "exp", "sqrt"), str(exc)
        assert "r.yaml" in str(exc)
        return
    scale = 3.0 if role == "constant" else 1.0
    prepared = prepare(spec, "r.yaml")
    a = prepared.model.evaluate("A", np.array([[1.0], [2.0]]))[:, 0, 0]
    np.testing.assert_allclose(a, -math.e * scale * np.array([1.0, 2.0]), rtol=1e-14)
    # LQR on the right plant: for ẋ = a x + u, Q = R = 1, K = a + sqrt(a² + 1).
    K = design_for(prepared).K[:, 0, 0]
    np.testing.assert_allclose(K, a + np.sqrt(a**2 + 1), rtol=1e-8)
    # check proves the same plant: its interval enclosures use exp(1), not the name,
    # so a valid certificate is neither withdrawn nor reported as a bug (issue 13, 3).
    report = check_spec(prepared, check_options(prepared, grid=2)).report
    assert report["verdict"] == "certified", report["summary"]
    assert "BUG" not in json.dumps(report, ensure_ascii=False)


# -- issue 13 (9): a float overflow names the file, line, key path and the text ----


def test_overflowing_entry_is_located_with_the_text_as_written():
    text = """
name: o
parameters: {th: [1, 2]}
states: [x1]
inputs: [u]
model: {A: [["exp(1000*th)"]], B: [[1]]}
design: {method: lqr}
"""
    model = build_model(parse_spec(text, file="o.yaml"))
    with pytest.raises(ModelError) as info:
        model.at_vertices("A")
    message = str(info.value)
    assert message.startswith("o.yaml:6:")
    assert "model.A[0][0]" in message
    assert "'exp(1000*th)'" in message
    assert "float64" in message


def test_lambdify_safe_takes_a_namespace_list_like_sympy():
    t = sympy.Symbol("t")  # simulate's time symbol; a spec may also call a parameter t

    def step(x, h0=0.5):
        return 1.0 if x > 0 else 0.0

    f = lambdify_safe(
        [t], [sympy.Heaviside(t - 1) * sympy.E], modules=[{"Heaviside": step}, "math"]
    )
    assert f(2.0) == [math.e] and f(0.5) == [0.0]
