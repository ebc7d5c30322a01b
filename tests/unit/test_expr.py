"""The safe expression parser: exact results, hostile inputs rejected with a position."""

from __future__ import annotations

import re
from fractions import Fraction
from pathlib import Path

import pytest
import sympy
from hypothesis import example, given, settings
from hypothesis import strategies as st

from lpvtool.spec.expr import (
    DEFAULT_FUNCTIONS,
    MAX_EXPRESSION_LENGTH,
    MAX_NESTING_DEPTH,
    ExpressionError,
    did_you_mean,
    parse_expression,
)

R = sympy.Symbol("R", real=True)
E = sympy.Symbol("E", real=True)
x = sympy.Symbol("x", real=True)
C = sympy.Rational(47, 10**6)
NAMES: dict[str, sympy.Expr] = {"R": R, "E": E, "x": x, "C": C, "L": sympy.Rational(1, 100)}


def parse(text: str) -> sympy.Expr:
    return parse_expression(text, NAMES)


# -- valid expressions ---------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("47e-6", sympy.Rational(47, 10**6)),
        ("0.1", sympy.Rational(1, 10)),
        ("0.01", sympy.Rational(1, 100)),
        ("1.5e3", sympy.Integer(1500)),
        ("1_000", sympy.Integer(1000)),
        ("0x10", sympy.Integer(16)),
        ("3", sympy.Integer(3)),
        ("-2", sympy.Integer(-2)),
        ("+2", sympy.Integer(2)),
        ("2**-1", sympy.Rational(1, 2)),
        ("2**0.5", sympy.sqrt(2)),
        ("(1 + 2) * 3", sympy.Integer(9)),
        ("1/L", sympy.Integer(100)),
        ("-1/(R*C)", -1 / (R * C)),
        ("E/L", 100 * E),
        ("R**2 - 2*R + 1", R**2 - 2 * R + 1),
        ("sin(pi/6)", sympy.Rational(1, 2)),
        ("cos(0)", sympy.Integer(1)),
        ("tan(pi/4)", sympy.Integer(1)),
        ("exp(0)", sympy.Integer(1)),
        ("log(1)", sympy.Integer(0)),
        ("sqrt(4)", sympy.Integer(2)),
        ("abs(-3)", sympy.Integer(3)),
        ("abs(R)", sympy.Abs(R)),
        ("exp(x)", sympy.exp(x)),
        ("pi", sympy.pi),
        ("  1 + x", 1 + x),
        ("1 +\n x", 1 + x),
    ],
)
def test_valid_expressions(text: str, expected: sympy.Expr) -> None:
    result = parse(text)
    assert result == expected
    assert sympy.simplify(result - expected) == 0


def test_numbers_are_exact_rationals() -> None:
    value = parse("47e-6")
    assert value == sympy.Rational(47, 10**6)
    assert isinstance(value, sympy.Rational)
    assert isinstance(parse("3"), sympy.Integer)
    assert not parse("-1/(R*C)").atoms(sympy.Float)


def test_names_map_to_the_given_objects() -> None:
    assert parse("R") is R
    assert parse("C") == C


def test_long_flat_sums_are_not_too_deep() -> None:
    text = "+".join(["x"] * 400)
    assert len(text) < MAX_EXPRESSION_LENGTH
    assert parse(text) == 400 * x


def test_functions_table_is_extensible() -> None:
    t = sympy.Symbol("t", real=True)
    functions = {**DEFAULT_FUNCTIONS, "step": sympy.Heaviside}
    assert parse_expression("2*step(t)", {"t": t}, functions=functions) == 2 * sympy.Heaviside(t)
    with pytest.raises(ExpressionError, match="unknown function 'step'"):
        parse_expression("step(t)", {"t": t})


# -- hostile and invalid inputs --------------------------------------------------

HOSTILE = [
    # (text, words in the message, 1-based column)
    ("__import__('os').system('x')", "may be called", 1),
    ("().__class__", "attribute", 1),
    ("a.b", "attribute", 1),
    ("x[0]", "subscript", 1),
    ("lambda: 1", "lambda", 1),
    ("[1]", "list", 1),
    ("{1}", "set", 1),
    ("{1: 2}", "dict", 1),
    ("(1, 2)", "tuple", 1),
    ("1 if 1 else 2", "conditional", 1),
    ("[i for i in x]", "comprehension", 1),
    ("f(x=1)", "unknown function 'f'", 1),
    ("sin(x=1)", "keyword argument 'x='", 5),
    ("sin(**x)", "keyword argument '**'", 5),
    ("sin(*x)", "starred", 5),
    ("sin(1, 2)", "exactly one argument", 1),
    ("sin()", "exactly one argument", 1),
    ("open('f')", "unknown function 'open'", 1),
    ("2**2**2**2**2", "exponent", 2),
    ("9**9**9", "exponent", 2),
    ("x**x", "exponent", 2),
    ("x ** 65", "exponent", 3),
    ("x" * 2000, "characters", MAX_EXPRESSION_LENGTH + 1),
    ("(" * 100 + "1" + ")" * 100, "nested", MAX_NESTING_DEPTH + 1),
    ("-" * 100 + "1", "nested", MAX_NESTING_DEPTH + 1),
    ("1/0", "division by zero", 2),
    ("x/(1-1)", "division by zero", 2),
    ("0**-1", "division by zero", 2),
    ("log(0)", "not finite", 1),
    ("tan(pi/2)", "not finite", 1),
    ("sqrt(-1)", "not real", 1),
    ("(-8)**(1/3)", "not real", 5),
    ("1e999", "float64", 1),
    ("9" * 400, "float64", 1),
    ("exp(1000)", "float64", 1),
    ("exp(exp(100))", "float64", 1),
    ("((1e-300)**64)**64", "too large", 10),
    ("True", "boolean", 1),
    ("None", "constant", 1),
    ("1j", "complex", 1),
    ("'s'", "string", 1),
    ("b'x'", "string", 1),
    ("f'{x}'", "f-string", 1),
    ("x ^ 2", "'^'", 3),
    ("x // 2", "'//'", 3),
    ("x % 2", "'%'", 3),
    ("x @ x", "'@'", 3),
    ("x << 1", "'<<'", 3),
    ("x | 1", "'|'", 3),
    ("~x", "'~'", 1),
    ("not x", "'not'", 1),
    ("x < 1", "comparison", 1),
    ("x and 1", "boolean operator", 1),
    ("(y := 1)", "assignment expression", 2),
    ("sin", "must be called", 1),
    ("x(2)", "not a function", 1),
    ("1 +", "invalid syntax", 4),
    ("(1", "invalid syntax", 1),
    ("", "empty", 1),
    ("   ", "empty", 1),
    ("1 + Rr", "did you mean 'R'", 5),
    ("2*r", "did you mean 'R'", 3),
    ("inf", "unknown name 'inf'", 1),
]


@pytest.mark.parametrize(("text", "words", "column"), HOSTILE, ids=lambda v: repr(v)[:30])
def test_rejected_with_position(text: str, words: str, column: int) -> None:
    with pytest.raises(ExpressionError) as info:
        parse(text)
    err = info.value
    assert words in err.message
    assert err.column == column
    assert err.text == text
    assert f"character {column}" in str(err)


def test_unknown_name_is_reported_for_callers() -> None:
    with pytest.raises(ExpressionError) as info:
        parse("2*Q + 1")
    assert info.value.name == "Q"
    assert "known: C, E, L, R, pi, x" in info.value.message


def test_null_byte_is_rejected() -> None:
    with pytest.raises(ExpressionError):
        parse("1\x00")


def test_did_you_mean() -> None:
    assert did_you_mean("Bww", ["A", "B", "Bw"]) == "; did you mean 'Bw'?"
    assert did_you_mean("bw", ["A", "B", "Bw"]) == "; did you mean 'Bw'?"
    assert did_you_mean("zzz", ["A", "B"]) == ""


def test_non_ascii_columns_count_characters() -> None:
    with pytest.raises(ExpressionError) as info:
        parse_expression("θ + bad", {"θ": x})
    assert info.value.column == 5


# -- properties ------------------------------------------------------------------


@st.composite
def arithmetic(draw: st.DrawFn, depth: int = 0) -> tuple[str, Fraction]:
    """A random integer expression and its value computed with fractions."""
    if depth >= 4 or draw(st.booleans()):
        k = draw(st.integers(min_value=0, max_value=10**6))
        return str(k), Fraction(k)
    op = draw(st.sampled_from(["+", "-", "*", "/", "**", "neg"]))
    left_text, left = draw(arithmetic(depth + 1))
    if op == "neg":
        return f"-({left_text})", -left
    if op == "**":
        p = draw(st.integers(min_value=-3, max_value=3))
        if left == 0 and p < 0:
            p = -p
        return f"({left_text})**{p}", left**p
    right_text, right = draw(arithmetic(depth + 1))
    if op == "/" and right == 0:
        op = "+"
    text = f"({left_text}) {op} ({right_text})"
    value = {"+": left + right, "-": left - right, "*": left * right}.get(op)
    return text, value if value is not None else left / right


@settings(max_examples=200, deadline=None)
@given(arithmetic())
def test_arithmetic_is_exact(case: tuple[str, Fraction]) -> None:
    text, value = case
    try:
        result = parse_expression(text, {})
    except ExpressionError as err:
        # Only the size bounds may refuse a well-formed integer expression.
        assert "float64" in err.message or "too large" in err.message
        return
    assert result == sympy.Rational(value.numerator, value.denominator)


@settings(max_examples=200, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False))
@example(1.242188806476807e-308)  # a subnormal that CI's random draw found
def test_float_text_reads_back_exactly(value: float) -> None:
    result = parse_expression(repr(value), {})
    assert result == sympy.Rational(repr(value))
    # Fraction → float rounds correctly; sympy's float() of a Rational can be one ulp off
    # for subnormals (1.242188806476807e-308), which is sympy's conversion, not the parse.
    assert float(Fraction(int(result.p), int(result.q))) == value


@settings(max_examples=300, deadline=None)
@given(
    st.one_of(
        st.text(max_size=40),
        st.text(alphabet="0123456789.+-*/()[]{}^%@~<>=,:;'\"ejxRpiscon_ \n", max_size=40),
    )
)
def test_any_text_parses_or_raises_expression_error(text: str) -> None:
    try:
        result = parse(text)
    except ExpressionError as err:
        assert 1 <= err.column <= max(len(text), MAX_EXPRESSION_LENGTH) + 1
    else:
        assert isinstance(result, sympy.Basic)


# -- no code execution anywhere ---------------------------------------------------

FORBIDDEN = re.compile(r"sympify\(|parse_expr\(|eval\(|\bexec\(|sympy\.S\(")


def test_no_eval_in_package_source() -> None:
    package = Path(__file__).resolve().parents[2] / "lpvtool"
    offenders = []
    for source in sorted(package.rglob("*.py")):
        for number, line in enumerate(source.read_text(encoding="utf-8").splitlines(), 1):
            if FORBIDDEN.search(line):
                offenders.append(f"{source.relative_to(package.parent)}:{number}: {line.strip()}")
    assert not offenders, "code-evaluating calls found:\n" + "\n".join(offenders)


def test_long_flat_chains_do_not_hit_the_recursion_limit() -> None:
    a = sympy.Symbol("a")
    text = "+".join(["a"] * 499)  # 997 characters, under the length limit
    assert parse_expression(text, {"a": a}) == 499 * a
    assert parse_expression("*".join(["a"] * 40) + "/a", {"a": a}) == a**39


# -- issue 13: whole-expression bounds, float64 coefficients, folded identifiers ----

from lpvtool.spec.expr import MAX_EXPANDED_TERMS, MAX_TOTAL_DEGREE  # noqa: E402

A, B, Cc, D = sympy.symbols("a b c d", real=True)
FOUR = {**NAMES, "a": A, "b": B, "c": Cc, "d": D}


@pytest.mark.parametrize(
    ("text", "words", "column"),
    [
        # nested powers compound: each ** is within the cap, the whole is not
        ("(((x+1)**64)**64)**64", "total degree 4096", 13),
        ("((x+1)**64)**2", "total degree 128", 12),
        ("(x+1)**64*(x+1)", "total degree 65", 10),
        ("1/(x+1)**40*(x+2)**40", "total degree 80", 12),
        ("(((pi+1)**64)**64)**64", "terms once expanded", 14),
        ("(a+b+c+d)**30", "terms once expanded", 10),
        ("((a+b+c+d)**8)**4", "terms once expanded", 15),
        # a coefficient outside float64 range, however it is written
        ("x*1e200*1e160", "float64", 8),
        ("1e200*(x*1e200)", "float64", 6),
        ("(x*1e300)*1e10", "float64", 10),
        # identifiers folded by Unicode NFKC: fullwidth, ligatures, math letters
        ("ｘ + 1", "NFKC", 1),
        ("R*ｘ", "NFKC", 3),
        ("ｓｉｎ(x)", "NFKC", 1),
        ("\ufb01 + 1", "NFKC", 1),  # the ligature 'ﬁ'
        ("\U0001d431 + 1", "NFKC", 1),  # mathematical bold small x
    ],
)
def test_whole_expression_bounds_and_folded_names(text: str, words: str, column: int) -> None:
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, FOUR)
    assert words in info.value.message
    assert info.value.column == column


def test_bounds_leave_ordinary_expressions_alone() -> None:
    assert parse_expression("(x+1)**64", FOUR) == (x + 1) ** 64
    assert parse_expression("(a+b+c+d)**20", FOUR) == (A + B + Cc + D) ** 20
    assert parse_expression("sqrt(x+1)**64", FOUR) == (x + 1) ** 32
    assert parse_expression("x*1e200*1e100", FOUR) == x * sympy.Integer(10) ** 300
    assert parse_expression("θ + 1", {"θ": x}) == x + 1  # non-ASCII names as given
    assert MAX_TOTAL_DEGREE >= 64 and MAX_EXPANDED_TERMS >= 1000


def test_nested_powers_are_rejected_before_any_expansion() -> None:
    # Before issue 13 this built (x+1)**262144, which sympy then expanded for minutes.
    with pytest.raises(ExpressionError, match="total degree"):
        parse_expression("(((x+1)**64)**64)**64*(((x+2)**64)**64)**64", FOUR)
