"""The YAML loader: shipped specs, and one test per class of bad input."""

from __future__ import annotations

import dataclasses
import json
import random
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import sympy
import yaml
from cli_helpers import where
from hypothesis import given, settings
from hypothesis import strategies as st

from lpvtool.errors import ModelError, SpecError, SpecErrors
from lpvtool.pipeline.run import design_for, prepare
from lpvtool.spec import MATRIX_NAMES, SPEC_SCHEMA, Spec, load_spec, parse_spec

SPECS = Path(__file__).resolve().parents[2] / "specs"
SHIPPED = ["buck.yaml", "mass_spring.yaml", "remark_3_1_2.yaml"]

BASE = """\
name: t
constants: {C: 47e-6, L: 0.01}
parameters:
  E: [0, 40]
  R: [0.1, 3]
states: [v_c, i_L]
inputs: [u]
model:
  A: [["-1/(R*C)", "1/C"], ["-1/L", 0]]
  B: [[0], ["E/L"]]
design:
  method: lqr
  Q: identity
  R: 1
analysis:
  gamma: 0.01
  Pi: identity
"""

LQR_DESIGN = "  method: lqr\n  Q: identity\n  R: 1\n"
MODEL_BLOCK = 'model:\n  A: [["-1/(R*C)", "1/C"], ["-1/L", 0]]\n  B: [[0], ["E/L"]]\n'


def edit(old: str, new: str, text: str = BASE) -> str:
    assert text.count(old) == 1, f"{old!r} must occur once"
    return text.replace(old, new)


def load_text(tmp_path: Path, text: str, name: str = "plant.yaml") -> Spec:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return load_spec(path)


def spec_error(tmp_path: Path, text: str) -> SpecError:
    with pytest.raises(SpecError) as info:
        load_text(tmp_path, text)
    return info.value


def check(
    err: SpecError,
    *,
    path: str | None,
    at: tuple[int, int] | None,
    words: tuple[str, ...],
) -> None:
    message = str(err)
    assert "plant.yaml" in message
    if path is not None:
        assert f": {path}: " in message
        assert err.path == path
    if at is not None:
        assert f"plant.yaml:{at[0]}:{at[1]}: " in message
        assert (err.line, err.column) == at
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"


# -- the shipped specs ------------------------------------------------------------


def test_buck() -> None:
    spec = load_spec(SPECS / "buck.yaml")
    E, R = (p.symbol for p in spec.parameters)
    C, L = sympy.Rational(47, 10**6), sympy.Rational(1, 100)
    assert spec.name == "buck"
    assert spec.constants == {"C": C, "L": L}
    # Outward rounding: 0.1 is not a binary float, so the box starts just below 1/10.
    assert [(p.name, p.lower, p.upper) for p in spec.parameters] == [
        ("E", 0.0, 40.0),
        ("R", float(np.nextafter(0.1, 0)), 3.0),
    ]
    assert sympy.Rational(spec.parameters[1].lower) < sympy.Rational(1, 10)
    assert E == sympy.Symbol("E", real=True) and R == sympy.Symbol("R", real=True)
    assert spec.states == ("v_c", "i_L") and spec.inputs == ("u",)
    assert spec.outputs == ("z1", "z2") and spec.disturbances == ("w",)
    m = spec.matrices
    assert list(m) == list(MATRIX_NAMES)
    assert m["A"] == sympy.ImmutableMatrix([[-1 / (R * C), 1 / C], [-1 / L, 0]])
    assert m["B"] == sympy.ImmutableMatrix([[0], [E / L]])
    assert m["C"] == sympy.eye(2)
    assert m["D"] == sympy.zeros(2, 1)
    assert m["Bw"] == m["B"] and m["Dw"] == m["D"]
    assert all(isinstance(v, sympy.ImmutableMatrix) for v in m.values())
    assert m["A"].free_symbols == {R} and m["B"].free_symbols == {E}
    assert spec.design.method == "lqr"
    np.testing.assert_array_equal(spec.design.Q, np.eye(2))
    np.testing.assert_array_equal(spec.design.R, np.eye(1))
    assert spec.design.poles is None and spec.design.gains is None
    assert spec.analysis.gamma == 0.01
    np.testing.assert_array_equal(spec.analysis.Pi, np.eye(2))
    assert spec.n_states == 2 and spec.n_inputs == 1
    text = (SPECS / "buck.yaml").read_text()
    assert spec.where("model.A[0][0]") == where(text, '"-1/(R*C)"')
    assert spec.where("parameters.R") == where(text, "[0.1, 3]", after="  R:")
    assert spec.where("parameters.R[1]") == where(text, "3]", after="  R: [0.1, ")
    assert spec.where("design.method") == where(text, "lqr", after="method: ")
    assert spec.where("analysis.gamma") == where(text, "0.01", after="gamma: ")
    assert spec.where("no.such.key") == (None, None)


def test_mass_spring() -> None:
    spec = load_spec(SPECS / "mass_spring.yaml")
    (theta,) = (p.symbol for p in spec.parameters)
    assert (spec.parameters[0].lower, spec.parameters[0].upper) == (1.0, 3.0)
    assert spec.constants == {"m": 2, "b": sympy.Rational(1, 2)}
    half = sympy.Rational(1, 2)
    assert spec.matrices["A"] == sympy.ImmutableMatrix([[0, 1], [-theta * half, -half * half]])
    assert spec.matrices["B"] == sympy.ImmutableMatrix([[0], [half]])
    assert spec.design.method == "place"
    assert spec.design.poles == (-1, -1)
    assert spec.analysis.gamma is None and spec.analysis.Pi is None
    assert spec.outputs == ("z1", "z2") and spec.disturbances == ("w1",)


def test_remark_3_1_2_counterexample() -> None:
    spec = load_spec(SPECS / "remark_3_1_2.yaml")
    assert spec.design.method == "gains"
    assert spec.design.gains is not None and len(spec.design.gains) == 2
    A = np.array(spec.matrices["A"].tolist(), dtype=float)
    B = np.array(spec.matrices["B"].tolist(), dtype=float)
    assert not spec.matrices["B"].free_symbols
    closed = [A - B @ K for K in spec.design.gains]
    np.testing.assert_array_equal(closed[0], [[0, 1], [-1, -2]])
    np.testing.assert_array_equal(closed[1], [[0, -2], [0.5, -2]])
    for A_cl in closed:
        assert np.linalg.eigvals(A_cl).real.max() < 0  # each vertex is Hurwitz
    A_s = closed[0] + closed[1]
    np.testing.assert_array_equal(A_s, [[0, -1], [-0.5, -4]])
    assert np.linalg.eigvals(A_s).real.max() > 0  # ... but A_s is not


def test_spec_is_frozen_and_arrays_read_only() -> None:
    spec = load_spec(SPECS / "buck.yaml")
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.name = "other"  # type: ignore[misc]
    assert spec.design.Q is not None
    with pytest.raises(ValueError, match="read-only"):
        spec.design.Q[0, 0] = 2.0


def test_simulations_are_typed_scenarios_of_the_spec(tmp_path: Path) -> None:
    scenario = "  step: {t_final: 0.01, x0: [10, 0.5], parameters: {E: 20, R: 1}}\n"
    text = BASE + "simulations:\n" + scenario
    spec = load_text(tmp_path, text)
    assert not hasattr(spec, "raw")
    (scenario,) = spec.simulations
    assert scenario.name == "step" and scenario.t_final == 0.01
    assert scenario.x0.tolist() == [10, 0.5] and scenario.signals.names == ("E", "R")


def test_bad_scenario_is_a_located_spec_error(tmp_path: Path) -> None:
    text = BASE + "simulations:\n  step: {t_end: 0.01, parameters: {E: 20, R: 1}}\n"
    err = spec_error(tmp_path, text)
    check(
        err,
        path="simulations.step.t_end",
        at=where(text, "0.01", after="t_end: "),
        words=("unknown key 't_end'", "allowed here: description, t_final"),
    )


def test_defaults(tmp_path: Path) -> None:
    spec = load_text(
        tmp_path,
        edit(LQR_DESIGN, "  method: lqr\n").replace(
            "analysis:\n  gamma: 0.01\n  Pi: identity\n", ""
        ),
    )
    np.testing.assert_array_equal(spec.design.Q, np.eye(2))
    np.testing.assert_array_equal(spec.design.R, np.eye(1))
    assert spec.analysis.gamma is None and spec.analysis.Pi is None
    assert spec.matrices["C"] == sympy.eye(2) and spec.matrices["Bw"] == spec.matrices["B"]


def test_weights_number_and_matrix(tmp_path: Path) -> None:
    text = edit("Q: identity", 'Q: [[2, "1/2"], ["1/2", 1]]')
    text = edit("R: 1\n", 'R: "2*L"\n', text)
    spec = load_text(tmp_path, text)
    np.testing.assert_array_equal(spec.design.Q, [[2, 0.5], [0.5, 1]])
    np.testing.assert_array_equal(spec.design.R, [[0.02]])
    assert spec.design.Q is not None and spec.design.Q.dtype == np.float64


def test_complex_poles_as_pairs(tmp_path: Path) -> None:
    spec = load_text(tmp_path, edit(LQR_DESIGN, "  method: place\n  poles: [[-1, 2], [-1, -2]]\n"))
    assert spec.design.poles == (complex(-1, 2), complex(-1, -2))


def test_explicit_disturbance_input(tmp_path: Path) -> None:
    text = edit('  B: [[0], ["E/L"]]\n', '  B: [[0], ["E/L"]]\n  Bw: [[1, 0], [0, 1]]\n')
    spec = load_text(tmp_path, text)
    assert spec.matrices["Bw"].shape == (2, 2)
    assert spec.matrices["Dw"] == sympy.zeros(2, 2)  # l != m: Dw defaults to 0
    assert spec.disturbances == ("w1", "w2")


def test_expression_bounds_and_yaml_numbers(tmp_path: Path) -> None:
    text = edit("R: [0.1, 3]", 'R: ["L*10", 3.0e+0]')
    spec = load_text(tmp_path, text)
    assert (spec.parameters[1].lower, spec.parameters[1].upper) == (np.nextafter(0.1, 0), 3.0)


# -- bad input, one class at a time -------------------------------------------------


def test_yaml_syntax_error(tmp_path: Path) -> None:
    err = spec_error(tmp_path, "name: t\nparameters: [1, 2\n")
    check(err, path=None, at=(3, 1), words=("invalid YAML", "expected ','"))


def test_file_not_found(tmp_path: Path) -> None:
    with pytest.raises(SpecError) as info:
        load_spec(tmp_path / "missing.yaml")
    assert "missing.yaml" in str(info.value) and "not found" in str(info.value)


def test_directory(tmp_path: Path) -> None:
    with pytest.raises(SpecError, match="directory"):
        load_spec(tmp_path)


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "plant.yaml"
    path.write_bytes(b"name: \xff\n")
    with pytest.raises(SpecError, match="UTF-8"):
        load_spec(path)


def test_empty_file(tmp_path: Path) -> None:
    err = spec_error(tmp_path, "# nothing\n")
    check(err, path=None, at=None, words=("empty", "expected a mapping"))


def test_not_a_mapping(tmp_path: Path) -> None:
    err = spec_error(tmp_path, "- 1\n- 2\n")
    check(err, path=None, at=(1, 1), words=("expected a mapping", "found a list"))


@pytest.mark.parametrize("key", ["name", "parameters", "states", "inputs", "model", "design"])
def test_missing_top_level_key(tmp_path: Path, key: str) -> None:
    lines = BASE.splitlines(keepends=True)
    start = next(i for i, line in enumerate(lines) if line.startswith(f"{key}:"))
    end = start + 1
    while end < len(lines) and lines[end].startswith(" "):
        end += 1
    err = spec_error(tmp_path, "".join(lines[:start] + lines[end:]))
    check(err, path=key, at=(1, 1), words=(f"missing required key '{key}'",))


def test_missing_nested_keys(tmp_path: Path) -> None:
    err = spec_error(tmp_path, edit('  B: [[0], ["E/L"]]\n', ""))
    check(err, path="model.B", at=where(BASE, "A: ["), words=("missing required key 'B'",))
    err = spec_error(tmp_path, edit("  method: lqr\n", ""))
    check(err, path="design.method", at=None, words=("missing required key 'method'", "lqr"))
    err = spec_error(tmp_path, edit(LQR_DESIGN, "  method: place\n"))
    check(err, path="design.poles", at=None, words=("'poles'", "2 poles"))


@pytest.mark.parametrize(
    ("old", "new", "path", "suggestion"),
    [
        ("states:", "stats:", "stats", "did you mean 'states'"),
        ("  B: [[0]", "  b: [[0]", "model.b", "did you mean 'B'"),
        ("  Q: identity", "  q: identity", "design.q", "did you mean 'Q'"),
        ("  gamma: 0.01", "  gama: 0.01", "analysis.gama", "did you mean 'gamma'"),
        ("method: lqr", "method: lqrr", "design.method", "did you mean 'lqr'"),
    ],
)
def test_unknown_keys_with_suggestion(
    tmp_path: Path, old: str, new: str, path: str, suggestion: str
) -> None:
    text = edit(old, new)
    err = spec_error(tmp_path, text)
    token = new.strip() if path != "design.method" else "lqrr"
    check(err, path=path, at=where(text, token), words=(suggestion,))


def test_unknown_name_in_expression(tmp_path: Path) -> None:
    text = edit("-1/(R*C)", "-1/(Rr*C)")
    err = spec_error(tmp_path, text)
    # the column points inside the quoted scalar, at 'Rr'
    check(err, path="model.A[0][0]", at=where(text, "Rr*C"), words=("'Rr'", "did you mean 'R'"))


def test_unknown_name_in_plain_scalar(tmp_path: Path) -> None:
    text = edit("R: 1\n", "R: 2*Lx\n")
    err = spec_error(tmp_path, text)
    check(err, path="design.R", at=where(text, "Lx"), words=("'Lx'", "did you mean 'L'"))


def test_hostile_expression(tmp_path: Path) -> None:
    text = edit('"1/C"', "\"__import__('os').system('echo hi')\"")
    err = spec_error(tmp_path, text)
    check(err, path="model.A[0][1]", at=where(text, "__import__"), words=("may be called",))


@pytest.mark.parametrize(
    ("old", "new", "path", "needle", "words"),
    [
        (
            'B: [[0], ["E/L"]]',
            'B: [[0], ["E/L"], [1]]',
            "model.B",
            "[[0], [",
            ("3 rows", "A is 2×2", "B must have 2 rows"),
        ),
        (
            '["-1/L", 0]',
            '["-1/L", 0, 1]',
            "model.A[1]",
            '["-1/L", 0, 1]',
            ("3 entries", "expected 2"),
        ),
        (
            'B: [[0], ["E/L"]]',
            'B: [[0, 1], ["E/L", 1]]',
            "model.B[0]",
            "[0, 1]",
            ("2 entries", "expected 1", "one per input"),
        ),
        ('B: [[0], ["E/L"]]', 'B: [0, "E/L"]', "model.B[0]", '0, "E/L"]', ("expected a row",)),
        (
            '  B: [[0], ["E/L"]]\n',
            '  B: [[0], ["E/L"]]\n  C: [[1, 0, 0]]\n',
            "model.C[0]",
            "[1, 0, 0]",
            ("3 entries", "expected 2"),
        ),
        (
            '  B: [[0], ["E/L"]]\n',
            '  B: [[0], ["E/L"]]\n  D: [[0]]\n',
            "model.D",
            "[[0]]",
            ("1 row", "D must have 2 rows"),
        ),
        (
            '  B: [[0], ["E/L"]]\n',
            '  B: [[0], ["E/L"]]\n  Bw: [[1, 0], [1]]\n',
            "model.Bw[1]",
            "[1]]\n",
            ("1 entry", "expected 2", "like model.Bw[0]"),
        ),
        (
            '  B: [[0], ["E/L"]]\n',
            '  B: [[0], ["E/L"]]\n  Dw: [[0, 0], [0, 0]]\n',
            "model.Dw[0]",
            "[0, 0], [0, 0]",
            ("2 entries", "expected 1"),
        ),
        ("A: [[", "A: 5 #[[", "model.A", "5 #", ("expected a matrix", "found the number 5")),
    ],
)
def test_matrix_shapes(
    tmp_path: Path, old: str, new: str, path: str, needle: str, words: tuple[str, ...]
) -> None:
    text = edit(old, new)
    if path == "model.A":
        text = text.replace('A: 5 #[["-1/(R*C)", "1/C"], ["-1/L", 0]]', "A: 5")
        needle = "5\n"
    err = spec_error(tmp_path, text)
    check(err, path=path, at=where(text, needle), words=words)


@pytest.mark.parametrize(
    ("entry", "words"),
    [
        ("yes", ("expected a number", "boolean yes")),
        ("true", ("boolean true",)),
        ("null", ("empty value",)),
        ("2001-01-01", ("timestamp",)),
        ("[1]", ("expected a number", "found a list")),
        ("{a: 1}", ("found a mapping",)),
        (".nan", ("finite", ".nan")),
        (".inf", ("finite", ".inf")),
        ("-.inf", ("finite",)),
        ('"inf"', ("finite", "'inf'")),
        ('"nan"', ("finite", "'nan'")),
        ("1e999", ("float64",)),
        ("1.0e+999", ("finite",)),
        ('"1/0"', ("division by zero",)),
        ('"v_c"', ("the state 'v_c'", "constants and parameters")),
    ],
)
def test_non_numeric_and_non_finite_entries(
    tmp_path: Path, entry: str, words: tuple[str, ...]
) -> None:
    text = edit('["-1/L", 0]', f'["-1/L", {entry}]')
    err = spec_error(tmp_path, text)
    line, column = where(text, f"{entry}]")
    assert err.line == line
    assert err.column is not None and column <= err.column < column + len(entry)
    check(err, path="model.A[1][1]", at=None, words=(f":{line}:", *words))


def test_parameter_min_not_below_max(tmp_path: Path) -> None:
    text = edit("R: [0.1, 3]", "R: [3, 0.1]")
    err = spec_error(tmp_path, text)
    check(err, path="parameters.R", at=where(text, "[3, 0.1]"), words=("min < max", "3", "0.1"))
    text = edit("R: [0.1, 3]", "R: [1, 1]")
    check(spec_error(tmp_path, text), path="parameters.R", at=None, words=("min < max",))


def test_parameter_bounds_shape_and_names(tmp_path: Path) -> None:
    text = edit("R: [0.1, 3]", "R: [0.1, 3, 4]")
    check(spec_error(tmp_path, text), path="parameters.R", at=None, words=("[min, max]", "3"))
    text = edit("R: [0.1, 3]", 'R: [0.1, "E"]')
    check(
        spec_error(tmp_path, text),
        path="parameters.R[1]",
        at=None,
        words=("parameter bounds may use only constants", "parameter 'E'"),
    )


def test_duplicate_yaml_key(tmp_path: Path) -> None:
    text = edit("  R: [0.1, 3]\n", "  R: [0.1, 3]\n  R: [1, 2]\n")
    err = spec_error(tmp_path, text)
    check(
        err, path="parameters.R", at=where(text, "R: [1, 2]"), words=("duplicate key 'R'", "line 5")
    )


def test_duplicate_key_deep_inside_simulations(tmp_path: Path) -> None:
    text = BASE + "simulations:\n  a: {t: 1, t: 2}\n"
    err = spec_error(tmp_path, text)
    check(err, path="simulations.a.t", at=where(text, "t: 2"), words=("duplicate key 't'",))


@pytest.mark.parametrize(
    ("old", "new", "path", "needle", "words"),
    [
        (
            "states: [v_c, i_L]",
            "states: [v_c, v_c]",
            "states[1]",
            "v_c]",
            ("'v_c'", "already used by a state"),
        ),
        ("inputs: [u]", "inputs: [v_c]", "inputs[0]", "v_c]\nmodel", ("already used by a state",)),
        ("inputs: [u]", "inputs: [E]", "inputs[0]", "E]", ("already used by a parameter",)),
        (
            "L: 0.01}",
            "L: 0.01, E: 1}",
            "parameters.E",
            "E: [0",
            ("'E'", "already used by a constant"),
        ),
        (
            "states: [v_c, i_L]",
            "states: [pi, i_L]",
            "states[0]",
            "pi,",
            ("shadow the constant pi",),
        ),
        ("L: 0.01}", "L: 0.01, sin: 1}", "constants.sin", "sin:", ("shadow a function",)),
        ("states: [v_c, i_L]", "states: [v-c, i_L]", "states[0]", "v-c", ("identifier", "'v-c'")),
        ("states: [v_c, i_L]", "states: [lambda, i_L]", "states[0]", "lambda", ("keyword",)),
        (
            "states: [v_c, i_L]",
            "states: [1, i_L]",
            "states[0]",
            "1, i_L",
            ("state name", "number 1"),
        ),
        ("states: [v_c, i_L]", "states: []", "states", "[]", ("at least one",)),
        ("  E: [0, 40]", "  1: [0, 40]", "parameters.1", "1: [0", ("identifier",)),
    ],
)
def test_bad_or_duplicated_names(
    tmp_path: Path, old: str, new: str, path: str, needle: str, words: tuple[str, ...]
) -> None:
    text = edit(old, new)
    err = spec_error(tmp_path, text)
    check(err, path=path, at=where(text, needle), words=words)


def test_constants(tmp_path: Path) -> None:
    spec = load_text(tmp_path, edit("L: 0.01}", 'L: 0.01, tau: "L*C*2"}'))
    assert spec.constants["tau"] == sympy.Rational(94, 10**8)
    text = edit("{C: 47e-6, L: 0.01}", '{C: "2*L", L: 0.01}')
    check(
        spec_error(tmp_path, text),
        path="constants.C",
        at=where(text, 'L", L'),
        words=("defined before it", "constant 'L'"),
    )
    text = edit("{C: 47e-6, L: 0.01}", '{C: "2*E", L: 0.01}')
    check(spec_error(tmp_path, text), path="constants.C", at=None, words=("parameter 'E'",))
    text = edit("{C: 47e-6, L: 0.01}", '{C: "log(0)", L: 0.01}')
    check(spec_error(tmp_path, text), path="constants.C", at=None, words=("not finite",))
    text = edit("{C: 47e-6, L: 0.01}", '{C: "sqrt(-2)", L: 0.01}')
    check(spec_error(tmp_path, text), path="constants.C", at=None, words=("not real",))


GAINS_4 = "  method: gains\n  gains: [[[1, 2]], [[1, 2]], [[1, 2]], [[1, 2]]]\n"


def test_gains(tmp_path: Path) -> None:
    spec = load_text(
        tmp_path,
        edit(LQR_DESIGN, GAINS_4.replace("[[1, 2]], [[1, 2]]]", '[[1, "2*L"]], [[1, 2]]]')),
    )
    assert spec.design.gains is not None and len(spec.design.gains) == 4
    np.testing.assert_array_equal(spec.design.gains[2], [[1, 0.02]])


def test_gains_wrong_count(tmp_path: Path) -> None:
    text = edit(LQR_DESIGN, "  method: gains\n  gains: [[[1, 2]], [[1, 2]], [[1, 2]]]\n")
    spec = load_text(tmp_path, text)  # the count is checked against the scheduling box
    with pytest.raises(SpecError) as info:
        prepare(spec, str(tmp_path / "plant.yaml"))
    err = info.value
    check(
        err, path="design.gains", at=where(text, "[[[1"), words=("3 matrices", "2^q = 4", "q = 2")
    )


def test_gain_wrong_shape(tmp_path: Path) -> None:
    text = edit(
        LQR_DESIGN, "  method: gains\n  gains: [[[1, 2]], [[1, 2]], [[1, 2, 3]], [[1, 2]]]\n"
    )
    err = spec_error(tmp_path, text)
    check(
        err,
        path="design.gains[2][0]",
        at=where(text, "[1, 2, 3]"),
        words=("3 entries", "expected 2"),
    )
    text = edit(
        LQR_DESIGN, "  method: gains\n  gains: [[[1, 2]], [[1, 2], [3, 4]], [[1, 2]], [[1, 2]]]\n"
    )
    err = spec_error(tmp_path, text)
    check(err, path="design.gains[1]", at=where(text, "[[1, 2], [3"), words=("2 rows", "1×2"))


def test_gain_references_parameter(tmp_path: Path) -> None:
    text = edit(
        LQR_DESIGN, '  method: gains\n  gains: [[[1, 2]], [[1, 2]], [[1, "3*E"]], [[1, 2]]]\n'
    )
    err = spec_error(tmp_path, text)
    check(
        err,
        path="design.gains[2][0][1]",
        at=where(text, 'E"]'),
        words=("gains may use only constants", "parameter 'E'"),
    )


@pytest.mark.parametrize(
    ("old", "new", "path", "words"),
    [
        ("Q: identity", "Q: [[1]]", "design.Q", ("1 row", "2 rows")),
        ("Q: identity", "Q: [[1, 0]]", "design.Q", ("1 row", "2 rows")),
        ("R: 1\n", "R: [[1, 0], [0, 1]]\n", "design.R", ("2 rows", "1 row")),
        ("Q: identity", "Q: [[1, 2], [0, 1]]", "design.Q", ("symmetric", "transpose")),
        ("Q: identity", "Q: [[1, 0], [0, -1]]", "design.Q", ("positive semidefinite", "-1")),
        ("Q: identity", "Q: -1", "design.Q", ("positive semidefinite",)),
        ("R: 1\n", "R: 0\n", "design.R", ("positive definite", "c > 0")),
        ("R: 1\n", "R: [[0]]\n", "design.R", ("positive definite",)),
        ("Q: identity", "Q: identiy", "design.Q", ("did you mean 'identity'",)),
        ("Q: identity", "Q: true", "design.Q", ("boolean",)),
        ("Q: identity", 'Q: "E"', "design.Q", ("parameter 'E'",)),
    ],
)
def test_lqr_weights(tmp_path: Path, old: str, new: str, path: str, words: tuple[str, ...]) -> None:
    text = edit(old, new)
    err = spec_error(tmp_path, text)
    key = path.split(".")[1]
    line, _ = where(text, f"  {key}: ", after="design:")
    check(err, path=path, at=None, words=(f"plant.yaml:{line}:", *words))


def test_q_zero_is_allowed(tmp_path: Path) -> None:
    spec = load_text(tmp_path, edit("Q: identity", "Q: 0"))
    np.testing.assert_array_equal(spec.design.Q, np.zeros((2, 2)))


@pytest.mark.parametrize(
    ("poles", "path", "words"),
    [
        ("[-1, -2, -3]", "design.poles", ("3 poles", "expected 2")),
        ("[-1]", "design.poles", ("1 pole", "expected 2")),
        ('["-1+2j", -2]', "design.poles[0]", ("[re, im]", "'-1+2j'")),
        ("[[-1, 2], -2]", "design.poles[0]", ("conjugate pairs",)),
        ("[[-1, 2, 3], -2]", "design.poles[0]", ("[re, im]",)),
        ("[yes, -2]", "design.poles[0]", ("boolean",)),
        ("-1", "design.poles", ("expected a list", "number -1")),
    ],
)
def test_poles(tmp_path: Path, poles: str, path: str, words: tuple[str, ...]) -> None:
    text = edit(LQR_DESIGN, f"  method: place\n  poles: {poles}\n")
    err = spec_error(tmp_path, text)
    check(err, path=path, at=None, words=(f"plant.yaml:{where(text, 'poles:')[0]}:", *words))


def test_design_key_of_another_method(tmp_path: Path) -> None:
    text = edit("  R: 1\n", "  R: 1\n  poles: [-1, -1]\n")
    err = spec_error(tmp_path, text)
    check(
        err,
        path="design.poles",
        at=where(text, "[-1, -1]"),
        words=("only by method 'place'", "'lqr'"),
    )


def test_method_type(tmp_path: Path) -> None:
    err = spec_error(tmp_path, edit("method: lqr", "method: [lqr]"))
    check(err, path="design.method", at=None, words=("lqr, place, gains", "found a list"))


@pytest.mark.parametrize(
    ("gamma", "words"),
    [
        ("0", ("γ > 0", "found 0")),
        ("-1", ("γ > 0",)),
        ('"-L"', ("γ > 0",)),
        (".inf", ("finite",)),
        ("abc", ("unknown name 'abc'",)),
    ],
)
def test_gamma(tmp_path: Path, gamma: str, words: tuple[str, ...]) -> None:
    text = edit("gamma: 0.01", f"gamma: {gamma}")
    err = spec_error(tmp_path, text)
    line, column = where(text, gamma + "\n")
    check(err, path="analysis.gamma", at=(line, column) if gamma != '"-L"' else None, words=words)


@pytest.mark.parametrize(
    ("pi", "words"),
    [
        ("[[1, 0], [0, -1]]", ("positive definite", "-1")),
        ("[[1, 0], [0, 0]]", ("positive definite",)),
        ("[[1, 1], [0, 1]]", ("symmetric",)),
        ("[[1, 0]]", ("1 row", "2 rows")),
        ("0", ("positive definite",)),
    ],
)
def test_pi(tmp_path: Path, pi: str, words: tuple[str, ...]) -> None:
    text = edit("Pi: identity", f"Pi: {pi}")
    err = spec_error(tmp_path, text)
    check(err, path="analysis.Pi", at=where(text, pi + "\n"), words=words)


def test_pi_matrix_is_stored(tmp_path: Path) -> None:
    spec = load_text(tmp_path, edit("Pi: identity", "Pi: [[2, 1], [1, 2]]"))
    np.testing.assert_array_equal(spec.analysis.Pi, [[2, 1], [1, 2]])


@pytest.mark.parametrize(
    ("old", "new", "path", "words"),
    [
        (
            "parameters:\n  E: [0, 40]\n  R: [0.1, 3]\n",
            "parameters: 5\n",
            "parameters",
            ("expected a mapping", "number 5"),
        ),
        (
            "parameters:\n  E: [0, 40]\n  R: [0.1, 3]\n",
            "parameters: {}\n",
            "parameters",
            ("at least one parameter",),
        ),
        ("states: [v_c, i_L]", "states: v_c", "states", ("expected a list", "'v_c'")),
        ("name: t", "name: [t]", "name", ("expected a string", "found a list")),
        ("name: t", "name: 12", "name", ("expected a string", "number 12")),
        ("  E: [0, 40]", "  E: 40", "parameters.E", ("[min, max]", "number 40")),
        (MODEL_BLOCK, "model: []\n", "model", ("expected a mapping", "found a list")),
        (
            "analysis:\n  gamma: 0.01\n  Pi: identity\n",
            "analysis: 1\n",
            "analysis",
            ("expected a mapping",),
        ),
        (
            "name: t",
            "name: t\nsimulations: [1]",
            "simulations",
            ("expected a mapping", "found a list"),
        ),
        ("inputs: [u]", "inputs: [u]\noutputs: [a, b, c]", "outputs", ("3 names", "2 outputs")),
        (
            "inputs: [u]",
            "inputs: [u]\ndisturbances: [a, b]",
            "disturbances",
            ("2 names", "1 column"),
        ),
    ],
)
def test_wrong_types_and_counts(
    tmp_path: Path, old: str, new: str, path: str, words: tuple[str, ...]
) -> None:
    err = spec_error(tmp_path, edit(old, new))
    check(err, path=path, at=None, words=words)
    assert err.line is not None and err.column is not None


def test_default_output_name_clash(tmp_path: Path) -> None:
    text = edit("states: [v_c, i_L]", "states: [z1, i_L]")
    check(
        spec_error(tmp_path, text), path="states[0]", at=None, words=("default outputs name 'z1'",)
    )


# -- the schema ---------------------------------------------------------------------


def test_schema_is_valid_json_schema() -> None:
    jsonschema.Draft202012Validator.check_schema(SPEC_SCHEMA)
    assert json.loads(json.dumps(SPEC_SCHEMA)) == SPEC_SCHEMA


@pytest.mark.parametrize("name", SHIPPED)
def test_schema_validates_shipped_specs(name: str) -> None:
    data = yaml.safe_load((SPECS / name).read_text())
    jsonschema.Draft202012Validator(SPEC_SCHEMA).validate(data)


def test_schema_rejects_what_the_loader_rejects() -> None:
    validator = jsonschema.Draft202012Validator(SPEC_SCHEMA)
    data = yaml.safe_load((SPECS / "buck.yaml").read_text())
    for bad in (
        {**data, "stats": []},
        {**data, "design": {"method": "lqrr"}},
        {**data, "design": {"method": "place"}},
        {**data, "design": {"method": "lqr", "poles": [-1, -1]}},
        {key: value for key, value in data.items() if key != "model"},
    ):
        assert not validator.is_valid(bad)


def _properties_without_description(schema: object, where: str = "") -> list[str]:
    missing: list[str] = []
    if isinstance(schema, dict):
        for key, sub in schema.get("properties", {}).items():
            if isinstance(sub, dict) and "description" not in sub:
                missing.append(f"{where}.{key}")
        for key, sub in schema.items():
            missing += _properties_without_description(sub, f"{where}.{key}")
    elif isinstance(schema, list):
        for i, sub in enumerate(schema):
            missing += _properties_without_description(sub, f"{where}[{i}]")
    return missing


def test_every_schema_property_is_described() -> None:
    missing = [m for m in _properties_without_description(SPEC_SCHEMA) if ".allOf" not in m]
    assert not missing


# -- robustness ----------------------------------------------------------------------

_NOISE = list("[]{}:,-\"' \n\t01.e*/()abcRE&*!|>#?%@`") + ["é", "\x00", "\x85"]


@settings(max_examples=300, deadline=None)
@given(st.randoms(use_true_random=False))
def test_mutated_specs_raise_only_spec_errors(rng: random.Random) -> None:
    chars = list((SPECS / "buck.yaml").read_text())
    for _ in range(rng.randint(1, 4)):
        position = rng.randrange(len(chars))
        choice = rng.random()
        if choice < 0.4:
            del chars[position]
        elif choice < 0.8:
            chars.insert(position, rng.choice(_NOISE))
        else:
            chars[position] = rng.choice(_NOISE)
    try:
        spec = parse_spec("".join(chars), file="fuzz.yaml")
    except SpecError as err:
        assert str(err).startswith("fuzz.yaml")
    else:
        assert set(spec.matrices) == set(MATRIX_NAMES)


def test_deep_nesting_and_aliases(tmp_path: Path) -> None:
    deep = BASE + "simulations: {a: " + "[" * 3000 + "]" * 3000 + "}\n"
    check(spec_error(tmp_path, deep), path=None, at=None, words=("nested too deeply",))
    bomb = BASE + "simulations:\n  a: &a [1, 1, 1, 1, 1, 1, 1, 1]\n"
    for level in "bcdefgh":
        previous = chr(ord(level) - 1)
        bomb += f"  {level}: &{level} [" + ", ".join([f"*{previous}"] * 8) + "]\n"
    err = spec_error(tmp_path, bomb)  # shared nodes are walked once
    check(err, path="simulations.a", at=where(bomb, "&a"), words=("expected a scenario mapping",))


def test_yaml_anchors_for_matrices(tmp_path: Path) -> None:
    text = edit('B: [[0], ["E/L"]]', 'B: &B [[0], ["E/L"]]\n  Bw: *B')
    spec = load_text(tmp_path, text)
    assert spec.matrices["Bw"] == spec.matrices["B"]


# -- issue 13: limits and overflow are located errors ------------------------------


@pytest.mark.parametrize(
    ("entry", "words"),
    [
        ("(((E+1)**64)**64)**64", ("total degree 4096",)),
        ("E*1e200*1e160", ("float64", "1.000E+360")),
        ("ｅ + R", ("NFKC", "'e'")),
        ("Ｅ/L", ("NFKC", "'E'")),
    ],
)
def test_hostile_entries_are_located_spec_errors(
    tmp_path: Path, entry: str, words: tuple[str, ...]
) -> None:
    text = edit('B: [[0], ["E/L"]]', f'B: [[0], ["{entry}"]]')
    line, column = where(text, f'"{entry}"')
    err = spec_error(tmp_path, text)
    check(err, path="model.B[1][0]", at=None, words=words)
    assert err.line == line and err.column is not None and err.column > column


def test_nested_powers_exit_2_from_vertices_quickly(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from lpvtool.cli import app

    text = edit('B: [[0], ["E/L"]]', 'B: [[0], ["(((E+1)**64)**64)**64"]]')
    path = tmp_path / "plant.yaml"
    path.write_text(text, encoding="utf-8")
    for command in ("vertices", "design"):
        result = CliRunner().invoke(app, [command, str(path)])
        assert result.exit_code == 2
        assert "plant.yaml:" in result.output and "model.B[1][0]" in result.output


def test_parameter_range_overflowing_float64_is_located(tmp_path: Path) -> None:
    text = edit("E: [0, 40]", "E: [-1e308, 1e308]")
    err = spec_error(tmp_path, text)
    check(err, path="parameters.E", at=None, words=("float64", "max − min"))
    assert err.line == where(text, "[-1e308")[0]


def test_texts_keep_entries_as_written(tmp_path: Path) -> None:
    spec = load_text(tmp_path, BASE)
    assert spec.texts["model.A[0][0]"] == "-1/(R*C)"
    assert spec.texts["model.B[1][0]"] == "E/L"


def test_poles_whose_polynomial_overflows_are_located(tmp_path: Path) -> None:
    # Found by tests/property/test_hostile_specs.py: repeated poles at -1e308 crashed the
    # design (exit 3).
    text = edit(LQR_DESIGN, '  method: place\n  poles: ["-1e308", "-1e308"]\n')
    err = spec_error(tmp_path, text)
    check(err, path="design.poles", at=None, words=("float64", "smaller magnitude"))


# -- every error at once, and messages that name the likely cause -------------------


def test_every_bad_matrix_entry_is_reported_at_once(tmp_path: Path) -> None:
    text = edit('"-1/(R*C)", "1/C"', '"-1/(Rr*C)", "1/Cc"')
    err = spec_error(tmp_path, text)
    assert isinstance(err, SpecErrors)
    assert [e.path for e in err.errors] == ["model.A[0][0]", "model.A[0][1]"]
    lines = str(err).splitlines()
    assert len(lines) == 2
    # The first line is what a single error gave; the fields are the first error's.
    first_line = where(text, '"-1/(Rr')[0]
    assert lines[0].startswith(f"{tmp_path / 'plant.yaml'}:{first_line}:")
    assert "unknown name 'Rr'" in lines[0] and "unknown name 'Cc'" in lines[1]
    assert (err.path, err.line) == ("model.A[0][0]", err.errors[0].line)
    for line, error in zip(lines, err.errors, strict=True):
        assert line == error.format() and line.startswith(str(tmp_path / "plant.yaml") + ":")


def test_bad_keys_and_matrices_of_a_section_are_reported_at_once(tmp_path: Path) -> None:
    text = edit("  Q: identity\n", "  Q: identity\n  Qq: 1\n  RR: 2\n")
    err = spec_error(tmp_path, text)
    assert isinstance(err, SpecErrors)
    assert [e.path for e in err.errors] == ["design.Qq", "design.RR"]
    text = edit('B: [[0], ["E/L"]]', 'B: [[0], ["E/L"], [1]]', edit('"-1/L", 0', '"-1/L", "x"'))
    err = spec_error(tmp_path, text)
    assert isinstance(err, SpecErrors)
    assert [e.path for e in err.errors] == ["model.A[1][1]", "model.B"]


def test_one_error_is_a_plain_spec_error(tmp_path: Path) -> None:
    err = spec_error(tmp_path, edit('"1/C"', '"1/Cc"'))
    assert not isinstance(err, SpecErrors) and err.path == "model.A[0][1]"


def test_spec_errors_flatten_and_need_one_error() -> None:
    a = SpecError("a", file="f", path="x", line=1, column=2)
    b = SpecError("b", file="f", path="y", line=3, column=4)
    both = SpecErrors([a, SpecErrors([b, a])])
    assert both.errors == (a, b, a)
    assert str(both) == "f:1:2: x: a\nf:3:4: y: b\nf:1:2: x: a"
    with pytest.raises(ValueError):
        SpecErrors([])


def test_yaml_indentation_error_names_indentation(tmp_path: Path) -> None:
    text = edit('  B: [[0], ["E/L"]]', '    B: [[0], ["E/L"]]')
    err = spec_error(tmp_path, text)
    check(err, path=None, at=where(text, "B: [[0]"), words=("invalid YAML", "indentation"))
    tab = spec_error(tmp_path, "name: t\nparameters:\n\tE: [0, 1]\n")
    check(tab, path=None, at=(3, 1), words=("spaces", "tab"))


def test_unclosed_yaml_bracket_names_where_it_opened(tmp_path: Path) -> None:
    text = edit('A: [["-1/(R*C)", "1/C"], ["-1/L", 0]]', 'A: [["-1/(R*C)", "1/C"], ["-1/L", 0]')
    err = spec_error(tmp_path, text)
    line, column = where(text, '[["-1/(R*C)"')
    check(err, path=None, at=None, words=(f"'[' opened at line {line}, column {column}",))
    text = edit("constants: {C: 47e-6, L: 0.01}", "constants: {C: 47e-6, L: 0.01")
    err = spec_error(tmp_path, text)
    check(err, path=None, at=None, words=("'{' opened at line 2, column 12",))
    err = spec_error(tmp_path, 'name: "t\nstates: [a]\n')
    check(err, path=None, at=None, words=("quote opened at line 1, column 7",))


def test_unclosed_bracket_in_an_expression_points_where_it_opened(tmp_path: Path) -> None:
    text = edit('"-1/(R*C)"', '"-1/(R*C"')
    err = spec_error(tmp_path, text)
    check(err, path="model.A[0][0]", at=where(text, "(R*C"), words=("'(' was never closed",))


def test_singular_model_names_file_parameter_key_and_expression(tmp_path: Path) -> None:
    text = edit("R: [0.1, 3]", "R: [0, 3]")
    path = tmp_path / "plant.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ModelError) as info:
        design_for(prepare(load_spec(path), str(path)))
    message = str(info.value)
    entry_line = where(text, '"-1/(R*C)"')[0]
    assert message.startswith(f"{path}:{entry_line}:")
    assert "'-1/(R*C)'" in message
    assert f"parameters.R ([0, 3], line {where(text, 'R: [0, 3]')[0]})" in message
