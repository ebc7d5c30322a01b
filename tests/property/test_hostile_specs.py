"""Hostile specs from the schema: a located exit 2 or a normal result, never a crash (issue 13).

Specs are drawn from the shape :data:`lpvtool.spec.SPEC_SCHEMA` describes (its
required keys, matrix names and design methods), filled with hostile values:
deep nesting, nested and huge exponents, huge and tiny numbers, Unicode and
reserved names, wrong shapes, many parameters, short scenarios with hostile
solver settings. Each is run in-process through ``vertices``, ``design``,
``check`` (no grid, a small ``--max-lmis``) and, with a scenario, ``simulate``,
whose work is bounded before it starts (the expression bounds, the work limits
and the scenario limits). Each case also runs under a per-case bound that
catches a hang without measuring speed: a CPU-time budget (``ITIMER_PROF``,
which counts this process's CPU seconds, not the wall clock, so a loaded machine
does not trip it) fifty times what the slowest case needs, and a bound on the
process's peak resident memory. A few heavy cases run in a subprocess under
``RLIMIT_AS``.
"""

from __future__ import annotations

import contextlib
import json
import os
import resource
import signal
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from lpvtool.cli import app
from lpvtool.errors import DesignError, ModelError, SpecError, UsageError
from lpvtool.pipeline.run import design_for, prepare
from lpvtool.spec import SPEC_SCHEMA, load_spec
from lpvtool.spec.schema import DESIGN_METHODS

PROPERTIES = SPEC_SCHEMA["properties"]
REQUIRED = tuple(SPEC_SCHEMA["required"])
MATRICES = tuple(PROPERTIES["model"]["properties"])
NORMAL_EXITS = {0, 1, 2, 3}

HOSTILE_NAMES = ["e", "E", "I", "N", "S", "Q", "beta", "gamma", "zeta", "inf", "nan"]
NFKC_NAMES = ["ｔｈ", "\ufb01", "\U0001d431"]
PLAIN_NAMES = ["th", "a", "b", "R"]
NUMBERS = ["3", "0.5", "1e-12", "1e308", "1e-320", "1e-400", "9" * 40, "1e200", "0", "-0.0"]
FUNCTIONS = ["sin", "cos", "tan", "exp", "log", "sqrt", "abs", "open", "__import__"]
EXPONENTS = ["2", "64", "65", "-64", "0.5", "1e10", "-1"]


def expressions(names: list[str], *, hostile: bool) -> st.SearchStrategy[str]:
    """Expression texts over ``names``: hostile ones, or well-formed ones that start work."""
    if not hostile:
        simple = st.one_of(st.sampled_from(names), st.sampled_from(["2", "0.5", "pi", "1e-3"]))
        return st.recursive(
            simple,
            lambda inner: st.one_of(
                st.tuples(inner, st.sampled_from(["+", "-", "*", "/"]), inner).map(
                    lambda t: f"({t[0]}){t[1]}({t[2]})"
                ),
                st.tuples(st.sampled_from(["sin", "exp", "sqrt", "abs"]), inner).map(
                    lambda t: f"{t[0]}({t[1]})"
                ),
            ),
            max_leaves=4,
        )
    atoms = st.one_of(
        st.sampled_from(names),
        st.sampled_from(NUMBERS),
        st.sampled_from(["pi", "e", "ｔｈ", names[0] + "1"]),  # reserved, folded, unknown
    )

    def extend(inner: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
        return st.one_of(
            st.tuples(inner, st.sampled_from(["+", "-", "*", "/"]), inner).map(
                lambda t: f"({t[0]}){t[1]}({t[2]})"
            ),
            st.tuples(inner, st.sampled_from(EXPONENTS)).map(lambda t: f"({t[0]})**{t[1]}"),
            st.tuples(st.sampled_from(FUNCTIONS), inner).map(lambda t: f"{t[0]}({t[1]})"),
        )

    nested = st.recursive(atoms, extend, max_leaves=5)
    x = names[0]
    special = st.sampled_from(
        [
            f"((({x}+1)**64)**64)**64",
            "(" * 60 + x + ")" * 60,
            "+".join([x] * 300),
            f"{x}*1e200*1e160",
            f"exp(1000*{x})",
            f"1/({x}-{x})",
            f"(1e300*{x}+1)**2",
            f"exp(1)*{x}",
            f"-1/({x}-1)",
        ]
    )
    return st.one_of(nested, nested, nested, special)  # hypothesis favours the first ones


@st.composite
def scenarios(draw: st.DrawFn, params: list[str], n: int, *, hostile: bool) -> dict[str, object]:
    """A short scenario: θ(t) for every parameter, x0, and (hostile) solver settings."""
    theta = st.sampled_from(["1.5", "2", "1 + 0.5*sin(t)"] + (["1e308", "t/0"] if hostile else []))
    scenario: dict[str, object] = {
        "t_final": draw(st.sampled_from([0.01, 0.02] + (["1e-300"] if hostile else []))),
        "parameters": {p: draw(theta) for p in params},
        "x0": [draw(st.sampled_from([1, 0.5] + (["1e308", -1e300] if hostile else [])))] * n,
        "samples": draw(st.sampled_from([5, 11] + ([1, 10**9] if hostile else []))),
    }
    if hostile:
        for key, values in (
            ("rtol", [1e-6, 1e-300, 0, 1e300]),
            ("atol", [1e-9, 1e-300, -1]),
            ("max_step", [None, 1e-12, 1e-3]),
        ):
            value = draw(st.sampled_from(values))
            if value is not None:
                scenario[key] = value
    return scenario


@st.composite
def specs(draw: st.DrawFn) -> tuple[dict[str, object], bool]:
    """A spec dict with the schema's keys and hostile values, and whether to --cover."""
    hostile = draw(st.booleans())
    q = draw(st.sampled_from([1, 1, 1, 2, 2, 3, 11, 30] if hostile else [1, 2]))
    first = draw(st.sampled_from(PLAIN_NAMES * 3 + HOSTILE_NAMES + NFKC_NAMES[:1]))
    params = [first] + [f"p{k}" for k in range(1, q)]
    n = draw(st.integers(1, 2))
    states = [draw(st.sampled_from(["x", *HOSTILE_NAMES]))] + [f"x{k}" for k in range(1, n)]
    exprs = expressions(params[:3], hostile=hostile)
    low = draw(st.sampled_from(["1", "0", "1", "-1e308", "1e-320"] if hostile else ["1"]))
    high = draw(st.sampled_from(["3", "2", "3", "1e308", "1e-300"] if hostile else ["3"]))
    wrong_shape = hostile and draw(st.sampled_from([False] * 9 + [True]))
    rows = n + (1 if wrong_shape else 0)
    A = [[draw(exprs) for _ in range(n)] for _ in range(rows)]
    B = [[draw(st.sampled_from(["1", first, "1e-320"]) | exprs)] for _ in range(n)]
    spec: dict[str, object] = {
        "name": "fuzz",
        "parameters": {p: [low, high] for p in params},
        "states": states,
        "inputs": ["u"],
        "model": {MATRICES[0]: A, MATRICES[1]: B},
    }
    method = draw(st.sampled_from(DESIGN_METHODS if hostile else ("lqr", "lqr", "place")))
    design: dict[str, object] = {"method": method}
    if method == "place":
        design["poles"] = [draw(st.sampled_from([-1, -2, "-1e308", 0])) for _ in range(n)]
    elif method == "gains":
        count = draw(st.sampled_from([2**q, 2**q, 3])) if q <= 3 else 2
        design["gains"] = [[[draw(st.sampled_from([1, 0, "1e308"]))] * n] for _ in range(count)]
    spec["design"] = design
    if draw(st.booleans()):
        spec["simulations"] = {"s": draw(scenarios(params, n, hostile=hostile))}
    if draw(st.sampled_from([False, False, False, True])):
        spec["constants"] = {draw(st.sampled_from(["E", "k", "I"])): draw(st.sampled_from(NUMBERS))}
    assert set(REQUIRED) <= set(spec)
    return spec, draw(st.booleans())


#: The CPU seconds one hostile case may use (all its commands together). The slowest
#: case needs about 2 s of CPU; a case that reaches this bound is a hang.
CASE_CPU_SECONDS = 120.0
#: The peak resident memory the test process may reach while the cases run.
PEAK_RSS_BYTES = 4 * 2**30


class CaseHang(Exception):
    """A hostile case used more than :data:`CASE_CPU_SECONDS` of CPU time."""


@contextlib.contextmanager
def cpu_bound(seconds: float) -> Iterator[None]:
    """Raise :class:`CaseHang` in the body once it has used ``seconds`` of CPU time."""

    def expire(signum: int, frame: object) -> None:
        raise CaseHang(f"a hostile case used more than {seconds:g} s of CPU time: a hang")

    previous = signal.signal(signal.SIGPROF, expire)
    signal.setitimer(signal.ITIMER_PROF, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, previous)


def peak_rss_bytes() -> int:
    """This process's peak resident set size (Linux reports kilobytes)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _run_cli(argv: list[str]) -> None:
    """The command line: an exit code of the documented set, never a traceback.

    Exit 2 (bad input) names the spec file; numpy's and scipy's warnings (which
    show lpvtool's source paths) never reach the output.
    """
    result = CliRunner().invoke(app, argv)
    output = result.output
    assert result.exit_code in NORMAL_EXITS, output
    assert result.exception is None or isinstance(result.exception, SystemExit), output
    assert "internal error" not in output, output
    assert "Traceback" not in output, output
    assert "Warning" not in output, output
    if result.exit_code == 2:
        assert Path(argv[-1]).name in output, output


def _design_in_process(file: Path, *, cover: bool) -> None:
    """The core: every refusal is an lpvtool error, and the input errors are located."""
    try:
        prepared = prepare(load_spec(file), str(file), cover=cover)
        design_for(prepared)
    except SpecError as exc:
        assert exc.file == str(file) and (exc.line is not None or exc.path), str(exc)
    except (ModelError, UsageError) as exc:
        assert str(file) in str(exc), str(exc)
    except DesignError as exc:  # a plant no gain can handle: said (its location: design's job)
        assert str(exc)


def _plain(A: str, **extra: object) -> dict[str, object]:
    return {
        "name": "fuzz",
        "parameters": {"th": [0, 1]},
        "states": ["x"],
        "inputs": ["u"],
        "model": {"A": [[A]], "B": [[1]]},
        "design": {"method": "lqr"},
        **extra,
    }


#: Known hostile cases (issue 13): overflow in check's balancing, LMIs and bounds;
#: an rtol below solve_ivp's floor.
NEAR_OVERFLOW = (_plain("1e308*th - 1e308"), False)
TINY_RTOL = (
    _plain(
        "-1 - th",
        simulations={
            "s": {"t_final": 0.01, "parameters": {"th": "0.5"}, "x0": [1], "rtol": 1e-300}
        },
    ),
    False,
)


@pytest.mark.filterwarnings("error::RuntimeWarning", "error::UserWarning")
@settings(
    max_examples=30,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(specs())
@example(NEAR_OVERFLOW)
@example(TINY_RTOL)
def test_hostile_specs_give_a_located_error_or_a_result(
    case: tuple[dict[str, object], bool],
) -> None:
    spec, cover = case
    with tempfile.TemporaryDirectory() as folder, cpu_bound(CASE_CPU_SECONDS):
        file = Path(folder) / "fuzz.yaml"
        file.write_text(yaml.safe_dump(spec, allow_unicode=True), encoding="utf-8")
        _run_cli(["vertices", *(["--cover"] if cover else []), str(file)])
        _design_in_process(file, cover=cover)
        _run_cli(["check", "--grid", "0", "--max-lmis", "64", str(file)])
        if "simulations" in spec:
            _run_cli(["simulate", str(file)])
    assert peak_rss_bytes() < PEAK_RSS_BYTES, f"peak RSS {peak_rss_bytes() / 2**30:.2f} GiB"


def test_the_per_case_bound_stops_a_hang() -> None:
    """The CPU bound turns endless work into a failure (a busy loop stands in for a hang)."""
    with pytest.raises(CaseHang), cpu_bound(0.2):
        while True:
            sum(range(1000))


HEAVY = {
    "q30": {
        "parameters": {f"t{k}": [0, 1] for k in range(30)},
        "A": [["-1 - " + " - ".join(f"t{k}" for k in range(30))]],
    },
    "nested_powers": {"parameters": {"th": [0, 1]}, "A": [["-(((th+1)**64)**64)**64"]]},
    "many_factors": {
        "parameters": {"th": [0, 1]},
        "A": [["-1 - (" + " + ".join(f"sin({k}*th)" for k in range(1, 40)) + ")"]],
    },
}

_LIMITED = """
import contextlib, io, json, resource, sys
limit = int(sys.argv[1])
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
from lpvtool.cli import main
results = []
for argv in json.loads(sys.argv[2]):
    sys.argv = ["lpvtool", *argv]
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            main()
        code = 0
    except SystemExit as exc:
        code = exc.code
    results.append([code, err.getvalue()])
print(json.dumps(results))
"""


def test_heavy_cases_stay_within_a_memory_bound(tmp_path: Path) -> None:
    runs: list[list[str]] = []
    expected: list[int] = []
    for name, case in sorted(HEAVY.items()):
        spec = {
            "name": name,
            "parameters": case["parameters"],
            "states": ["x"],
            "inputs": ["u"],
            "model": {"A": case["A"], "B": [[1]]},
            "design": {"method": "lqr"},
        }
        file = tmp_path / f"{name}.yaml"
        file.write_text(yaml.safe_dump(spec), encoding="utf-8")
        runs += [["vertices", "--cover", str(file)], ["design", str(file)]]
        expected += [2, 0 if name == "many_factors" else 2]
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    env.pop("LPVTOOL_DEBUG", None)
    limit = 1536 * 2**20  # address space: the imports of numpy, sympy and scipy fit well below
    done = subprocess.run(
        [sys.executable, "-c", _LIMITED, str(limit), json.dumps(runs)],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    results = json.loads(done.stdout.strip().splitlines()[-1])
    for argv, want, (code, err) in zip(runs, expected, results, strict=True):
        assert code == want, (argv, err)
        assert "MemoryError" not in err and "internal error" not in err, (argv, err)
        if code == 2:
            assert Path(argv[-1]).name in err, (argv, err)
