"""The command line: exit codes, JSON reports, ``-o``, SPEC discovery and error messages.

Most tests call :data:`lpvtool.cli.app` in-process through ``typer.testing.CliRunner``;
a few run the real console script in a subprocess, to prove that stdout holds only
JSON with ``--json`` and that no traceback reaches the user.

Exit codes: 0 certified, 1 not certified (refuted), 2 bad input or usage, 3 inconclusive
(including conditions infeasible).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from cli_helpers import (
    BASE,
    assert_bad_input,
    edit,
    flat,
    leftovers,
    lpvtool_command,
    run,
    strict_json,
    where,
)
from typer.testing import Result

from lpvtool import __version__

ROOT = Path(__file__).resolve().parents[2]
SPECS = ROOT / "specs"
BUCK = SPECS / "buck.yaml"
MASS_SPRING = SPECS / "mass_spring.yaml"
REMARK = SPECS / "remark_3_1_2.yaml"

CONDITIONS = {"vertex", "pairwise", "all_pairs", "not_applicable"}
VERDICTS = {"certified", "conditions_infeasible", "refuted", "inconclusive"}
TEST_KEYS = {
    "name",
    "theorem",
    "conditions",
    "status",
    "margin",
    "gamma",
    "Q",
    "worst_eigenvalue",
    "hypotheses",
}


# -- helpers (those tests/cli/test_human_output.py needs too are in tests/cli_helpers.py) --------


@pytest.fixture(autouse=True)
def _wide_console(monkeypatch: pytest.MonkeyPatch) -> None:
    """Keep Rich from hard-wrapping messages, so substrings can be matched.

    (The wrapping itself is tested, in a subprocess, by ``test_error_message_is_one_line``.)
    """
    monkeypatch.setenv("COLUMNS", "1000")


def test_where_helper() -> None:
    assert where(BASE, "theta: [1, 3]") == (4, 3)
    assert where(BASE, '"-theta/m"') == (8, 16)


def by_name(report: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {t["name"]: t for t in report["tests"]}


def run_subprocess(
    *args: object, cwd: Path, columns: int | None = None
) -> subprocess.CompletedProcess:
    """Run the installed ``lpvtool`` for real (stdin, stdout and stderr are not terminals)."""
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in {"COLUMNS", "LINES", "FORCE_COLOR", "TTY_COMPATIBLE", "LPVTOOL_DEBUG"}
    }
    env["NO_COLOR"] = "1"
    if columns is not None:
        env["COLUMNS"] = str(columns)
    return subprocess.run(
        [*lpvtool_command(), *(str(a) for a in args)],
        cwd=cwd,
        env=env,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


# -- --version, schema, usage ----------------------------------------------------


def test_version() -> None:
    result = run("--version")
    assert result.exit_code == 0
    assert result.stdout == "lpvtool 0.1.0\n"
    assert __version__ == "0.1.0"


def test_schema_is_a_json_schema() -> None:
    result = run("schema")
    assert result.exit_code == 0
    schema = strict_json(result.stdout)
    assert schema["type"] == "object"
    assert {"name", "parameters", "states", "inputs", "model", "design"} <= set(
        schema["properties"]
    )
    assert "$schema" in schema


@pytest.mark.parametrize(
    "args",
    [[], ["nosuch"], ["check", "--bogus"], ["check", str(MASS_SPRING), "--gamma", "abc"]],
    ids=["no-args", "unknown-command", "unknown-option", "gamma-not-a-number"],
)
def test_usage_errors_exit_2(args: list[str]) -> None:
    result = run(*args)
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output


# -- vertices, design ----------------------------------------------------------------


def test_vertices_buck() -> None:
    result = run("vertices", BUCK, "--json")
    assert result.exit_code == 0, result.output
    report = strict_json(result.stdout)
    assert report["name"] == "buck"
    assert report["version"] == __version__
    assert [p["name"] for p in report["parameters"]] == ["E", "R"]
    assert [v["index"] for v in report["vertices"]] == [1, 2, 3, 4]
    thetas = [v["theta"] for v in report["vertices"]]
    # eq. (8): θ_1 = E varies fastest; vertex 1 is the all-lower corner.
    # 0.1 is not a binary float: the box is rounded outward, so R's lower bound is the
    # float just below 1/10 (the certified box contains the declared one).
    assert thetas == [
        {"E": 0, "R": pytest.approx(0.1, abs=1e-16)},
        {"E": 40, "R": pytest.approx(0.1, abs=1e-16)},
        {"E": 0, "R": 3},
        {"E": 40, "R": 3},
    ]
    assert thetas[0]["R"] <= 0.1
    dep_a = report["dependence"]["A"]
    assert dep_a["kind"] == "rational_multi_affine"
    assert dep_a["denominator"] == "R"
    assert report["dependence"]["B"]["kind"] == "affine"
    assert report["dependence"]["C"]["kind"] == "constant"


@pytest.mark.parametrize("command", ["vertices", "design", "check"])
@pytest.mark.parametrize("spec", [MASS_SPRING, REMARK], ids=["mass_spring", "remark_3_1_2"])
def test_human_output_renders(command: str, spec: Path) -> None:
    result = run(command, spec)
    assert result.exit_code in (0, 1), result.output
    assert isinstance(result.exception, (SystemExit, type(None))), repr(result.exception)
    assert "Traceback" not in result.output
    assert result.stdout.strip()
    with pytest.raises(json.JSONDecodeError):
        json.loads(result.stdout)


def test_design_mass_spring_gains_and_poles() -> None:
    result = run("design", MASS_SPRING, "--json")
    assert result.exit_code == 0, result.output
    report = strict_json(result.stdout)
    m, b = 2.0, 0.5
    expected = [[[m - 1, 2 * m - b]], [[m - 3, 2 * m - b]]]  # eq. (16)
    assert expected == [[[1.0, 3.5]], [[-1.0, 3.5]]]
    np.testing.assert_allclose(report["gains"], expected, atol=1e-9)
    vertices = report["design"]["vertices"]
    assert [v["theta"] for v in vertices] == [{"theta": 1}, {"theta": 3}]
    for v, k in zip(vertices, expected, strict=True):
        np.testing.assert_allclose(v["K"], k, atol=1e-9)
        poles = [complex(p["re"], p["im"]) for p in v["closed_loop_poles"]]
        np.testing.assert_allclose(poles, [-1, -1], atol=1e-6)
        # Independently: A_i − B K_i has the characteristic polynomial s² + 2s + 1.
        theta = v["theta"]["theta"]
        A = np.array([[0, 1], [-theta / m, -b / m]])
        B = np.array([[0], [1 / m]])
        np.testing.assert_allclose(np.poly(A - B @ np.array(v["K"])), [1, 2, 1], atol=1e-9)


# -- check: exit codes and report ----------------------------------------------------


@pytest.fixture(scope="module")
def mass_spring_check() -> Result:
    return run("check", MASS_SPRING, "--json")


def test_check_mass_spring_certified(mass_spring_check: Result) -> None:
    assert mass_spring_check.exit_code == 0, mass_spring_check.output
    report = strict_json(mass_spring_check.stdout)
    assert report["verdict"] == "certified"
    tests = by_name(report)
    for name in ("closed_loop_qs", "lq_cost", "l2_gain"):
        assert tests[name]["status"] == "certified", tests[name]


def test_check_report_shape(mass_spring_check: Result) -> None:
    report = strict_json(mass_spring_check.stdout)
    assert {"name", "version", "parameters", "vertices", "gains", "tests", "verdict"} <= set(report)
    assert report["name"] == "mass_spring"
    assert report["version"] == __version__
    assert report["parameters"] == [{"name": "theta", "min": 1.0, "max": 3.0}]
    assert report["vertices"] == [
        {"index": 1, "theta": {"theta": 1.0}},
        {"index": 2, "theta": {"theta": 3.0}},
    ]
    n, m = len(report["states"]), len(report["inputs"])
    assert (n, m) == (2, 1)
    assert len(report["gains"]) == len(report["vertices"])
    for K in report["gains"]:
        assert np.array(K, dtype=float).shape == (m, n)
    assert report["verdict"] in VERDICTS
    assert report["tests"], "no tests in the report"
    for t in report["tests"]:
        assert TEST_KEYS <= set(t), (t["name"], TEST_KEYS - set(t))
        assert t["conditions"] in CONDITIONS, t
        assert isinstance(t["status"], str)
        assert isinstance(t["hypotheses"], list)
    assert {"closed_loop_qs", "lq_cost", "l2_gain"} <= set(by_name(report))


def test_check_remark_3_1_2_not_certified() -> None:
    result = run("check", REMARK, "--json")
    assert result.exit_code == 1, result.output
    report = strict_json(result.stdout)
    assert report["verdict"] == "refuted"  # frozen at the centre, A_cl is unstable
    tests = by_name(report)
    assert tests["closed_loop_qs"]["status"] == "refuted"
    assert tests["central_point"]["A_s_hurwitz"] is False  # det A_s = −0.5 < 0


#: Issue 13's example: QS holds, the pairwise conditions fail, elevation 5 proves it.
ISSUE13 = Path(__file__).resolve().parents[1] / "data" / "bernstein" / "issue13.yaml"


def test_infeasible_conditions_exit_3_and_a_refutation_exits_1() -> None:
    """Issue 13.1: a sufficient test that fails disproves nothing, so it is not exit 1.

    A − B K(θ) = −1 − 5(1 − 2θ)² ≤ −1 is stable with Q = 1, but its pairwise (Tanaka)
    conditions are infeasible; the default Bernstein test certifies it at elevation 5.
    """
    pairwise = run("check", ISSUE13, "--conditions", "pairwise", "--json")
    assert pairwise.exit_code == 3, pairwise.output
    assert strict_json(pairwise.stdout)["verdict"] == "conditions_infeasible"
    elevated = run("check", ISSUE13, "--json")  # the spec asks for elevation 5
    assert elevated.exit_code == 0, elevated.output
    assert strict_json(elevated.stdout)["verdict"] == "certified"
    refuted = run("check", REMARK, "--json")
    assert refuted.exit_code == 1 and strict_json(refuted.stdout)["verdict"] == "refuted"


@pytest.fixture(scope="module")
def buck_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[subprocess.CompletedProcess, Path]:
    """``lpvtool check specs/buck.yaml --json -o report.json``, for real (one buck run)."""
    folder = tmp_path_factory.mktemp("buck")
    proc = run_subprocess("check", BUCK, "--json", "-o", "report.json", cwd=folder)
    return proc, folder


def test_check_buck_subprocess_exit_and_clean_stdout(
    buck_run: tuple[subprocess.CompletedProcess, Path],
) -> None:
    proc, _ = buck_run
    assert proc.returncode == 1, (proc.stdout[-2000:], proc.stderr)
    assert "Traceback" not in proc.stdout + proc.stderr
    report = strict_json(proc.stdout)  # the whole of stdout is one JSON document
    assert report["verdict"] == "refuted"  # γ = 0.01 is below the frozen H∞ norm


def test_check_buck_l2_gain_not_certifiable_at_paper_gamma(
    buck_run: tuple[subprocess.CompletedProcess, Path],
) -> None:
    """γ = 0.01 of Section 4.1 cannot be certified (known discrepancy with the paper)."""
    report = strict_json(buck_run[0].stdout)
    tests = by_name(report)
    l2 = tests["l2_gain"]
    assert l2["status"] == "refuted"
    assert l2["gamma"] == pytest.approx(0.01)
    assert l2["conditions"] == "bernstein"  # the default; all_pairs gave 423
    # refined from today's 212 (issue 19) to within 5 % of the common-Q floor 21.964
    assert 21.96 <= l2["refinement"]["common_q_floor"] <= l2["gamma_min"] <= 23.06
    qs = tests["closed_loop_qs"]
    assert qs["status"] == "certified"
    assert qs["conditions"] == "bernstein"
    assert qs["proof"] is True
    paper = tests["closed_loop_qs.paper_vertex"]
    assert paper["status"] == "vertex_only"
    assert paper["proof"] is False
    assert paper["conditions"] == "vertex"


def test_check_output_file_equals_stdout(
    buck_run: tuple[subprocess.CompletedProcess, Path],
) -> None:
    proc, folder = buck_run
    written = (folder / "report.json").read_text(encoding="utf-8")
    assert written == proc.stdout
    strict_json(written)
    assert leftovers(folder, {"report.json"}) == []  # no temporary file left behind
    assert "report.json" in flat(proc.stderr)  # "wrote report.json"


def test_check_buck_gamma_500_certified(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """γ_min ≈ 212 < 500 under Bernstein; also renders the human-readable report."""
    monkeypatch.chdir(tmp_path)
    result = run("check", BUCK, "--gamma", 500, "-o", "out.json")
    assert result.exit_code == 0, result.output
    assert "Traceback" not in result.output
    assert "certified" in result.stdout
    report = strict_json((tmp_path / "out.json").read_text(encoding="utf-8"))
    assert report["verdict"] == "certified"
    l2 = by_name(report)["l2_gain"]
    assert l2["status"] == "certified"
    assert l2["gamma"] == pytest.approx(500)
    assert l2["conditions"] == "bernstein"
    assert leftovers(tmp_path, {"out.json"}) == []


@pytest.mark.parametrize("gamma", ["-1", "0", "nan", "inf"])
def test_check_bad_gamma_exit_2_and_no_file(
    gamma: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    result = run("check", MASS_SPRING, "--gamma", gamma, "--json", "-o", "out.json")
    assert_bad_input(result, "--gamma: the γ to test must be a positive number")
    assert leftovers(tmp_path, set()) == []


def test_check_unknown_solver_lists_solvers(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    result = run("check", MASS_SPRING, "--solver", "nosuch", "--json", "-o", "out.json")
    message = assert_bad_input(result, "nosuch", "clarabel", "cvxopt")
    assert "vailable" in message  # "Available solvers: ..."
    assert leftovers(tmp_path, set()) == []


def test_check_cvxopt_subprocess(tmp_path: Path) -> None:
    """Another solver; and no solver chatter reaches stdout (fd-level, so a subprocess)."""
    proc = run_subprocess("check", MASS_SPRING, "--solver", "cvxopt", "--json", cwd=tmp_path)
    assert proc.returncode == 0, (proc.stdout[-2000:], proc.stderr)
    assert "Traceback" not in proc.stdout + proc.stderr
    report = strict_json(proc.stdout)
    assert report["verdict"] == "certified"


def test_check_no_scale() -> None:
    result = run("check", MASS_SPRING, "--no-scale", "--json")
    assert result.exit_code == 0, result.output
    assert strict_json(result.stdout)["verdict"] == "certified"


@pytest.mark.parametrize("command", ["check", "batch"])
def test_solver_without_semidefinite_cones_is_refused_at_once(
    command: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """OSQP is a PICOS solver but cannot take LMIs: exit 2 before any work, and the
    message lists only the solvers that can."""
    monkeypatch.chdir(tmp_path)
    result = run(command, MASS_SPRING, "--solver", "osqp", "--json")
    message = assert_bad_input(result, "--solver", "osqp", "semidefinite", "clarabel", "cvxopt")
    listed = message.split("available here:")[1]
    assert "osqp" not in listed
    assert leftovers(tmp_path, set()) == []


# -- -o FILE -------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["vertices", "design"])
def test_output_file_equals_stdout_and_overwrites(
    command: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out.json").write_text("old", encoding="utf-8")
    result = run(command, MASS_SPRING, "--json", "-o", "out.json")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "out.json").read_text(encoding="utf-8") == result.stdout
    strict_json(result.stdout)
    assert leftovers(tmp_path, {"out.json"}) == []


@pytest.mark.parametrize("command", ["vertices", "design", "check", "cover", "simulate"])
@pytest.mark.parametrize("how", ["same", "other_path", "link"])
def test_output_never_overwrites_the_input_spec(
    command: str, how: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue 13: `-o` naming the spec itself (by any path) is refused with exit 2."""
    monkeypatch.chdir(tmp_path)
    spec = tmp_path / "plant.yaml"
    text = MASS_SPRING.read_text(encoding="utf-8")
    spec.write_text(text, encoding="utf-8")
    target = {"same": "plant.yaml", "other_path": "./sub/../plant.yaml", "link": "link.yaml"}[how]
    (tmp_path / "sub").mkdir()
    if how == "link":
        (tmp_path / "link.yaml").symlink_to(spec)
    result = run(command, "plant.yaml", "--json", "-o", target)
    assert_bad_input(result, "is the input spec", "refusing to overwrite")
    assert spec.read_text(encoding="utf-8") == text


def test_output_file_without_json_writes_report(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    result = run("design", MASS_SPRING, "-o", "out.json")
    assert result.exit_code == 0, result.output
    report = strict_json((tmp_path / "out.json").read_text(encoding="utf-8"))
    assert report["name"] == "mass_spring"
    assert "gains" in report
    assert "out.json" in flat(result.stderr)


def test_bad_input_keeps_existing_output_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.yaml").write_text(edit("inputs:", "inptus:"), encoding="utf-8")
    (tmp_path / "out.json").write_text("old", encoding="utf-8")
    result = run("check", "bad.yaml", "--json", "-o", "out.json")
    assert_bad_input(result, "bad.yaml")
    assert (tmp_path / "out.json").read_text(encoding="utf-8") == "old"
    assert leftovers(tmp_path, {"bad.yaml", "out.json"}) == []


def test_output_into_missing_folder_exit_2(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    result = run("vertices", MASS_SPRING, "-o", tmp_path / "no" / "such" / "out.json")
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert flat(result.stderr).startswith("error:")
    assert leftovers(tmp_path, set()) == []


# -- SPEC discovery ------------------------------------------------------------------


def test_discovery_only_yaml(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    shutil.copy(MASS_SPRING, tmp_path / "plant.yaml")
    monkeypatch.chdir(tmp_path)
    result = run("check", "--json")
    assert result.exit_code == 0, result.output
    report = strict_json(result.stdout)
    assert report["name"] == "mass_spring"
    assert Path(report["spec"]).name == "plant.yaml"


def test_discovery_prefers_lpvtool_yaml(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    shutil.copy(MASS_SPRING, tmp_path / "lpvtool.yaml")
    shutil.copy(REMARK, tmp_path / "another.yaml")  # would exit 1
    monkeypatch.chdir(tmp_path)
    result = run("check", "--json")
    assert result.exit_code == 0, result.output
    report = strict_json(result.stdout)
    assert report["name"] == "mass_spring"
    assert Path(report["spec"]).name == "lpvtool.yaml"


def test_discovery_two_specs_lists_both(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    shutil.copy(MASS_SPRING, tmp_path / "first.yaml")
    shutil.copy(REMARK, tmp_path / "second.yml")
    monkeypatch.chdir(tmp_path)
    result = run("check", "--json")
    assert_bad_input(result, "first.yaml", "second.yml")


@pytest.mark.parametrize("other", [None, "notes.txt"])
def test_discovery_no_spec(
    other: str | None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if other:
        (tmp_path / other).write_text("name: x\n", encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    result = run("check", "--json")
    assert_bad_input(result, "lpvtool.yaml")


# -- bad specs -----------------------------------------------------------------------

_SYNTAX = edit("  poles: [-1, -1]\n", "  poles: [-1, -1\n  x: 1\n")
_THETTA = edit('"-theta/m"', '"-thetta/m"')
_HOSTILE = "__import__('os').system('echo hi')"

BAD_SPECS: list[tuple[str, str, list[str]]] = [
    (
        "yaml-syntax",
        _SYNTAX,
        ["bad.yaml:{}:{}:".format(*where(_SYNTAX, ": 1")), "invalid YAML"],
    ),
    (
        "unknown-top-key",
        edit("inputs:", "inptus:"),
        ["bad.yaml:6:1:", "inptus", "unknown key", "did you mean 'inputs'"],
    ),
    (
        "unknown-design-key",
        edit("  poles:", "  polse:"),
        ["bad.yaml:", "design.polse", "did you mean 'poles'"],
    ),
    (
        "unknown-name",
        _THETTA,
        [
            "bad.yaml:{}:{}:".format(*where(_THETTA, "thetta")),
            "model.A[1][0]",
            "unknown name 'thetta'",
            "did you mean 'theta'",
        ],
    ),
    (
        "too-many-rows",
        edit('"-b/m"]]', '"-b/m"], [0, 0]]'),
        ["bad.yaml:", "model.A", "3 rows", "2 rows"],
    ),
    (
        "too-many-columns",
        edit('"-b/m"]]', '"-b/m", 0]]'),
        ["bad.yaml:", "model.A[1]", "3 entries", "expected 2"],
    ),
    (
        "min-greater-than-max",
        edit("theta: [1, 3]", "theta: [3, 1]"),
        ["bad.yaml:4:", "parameters.theta", "min < max"],
    ),
    (
        "min-equals-max",
        edit("theta: [1, 3]", "theta: [2, 2]"),
        ["bad.yaml:4:", "parameters.theta", "min < max"],
    ),
    (
        "hostile-expression",
        edit('"-b/m"', f'"{_HOSTILE}"'),
        ["bad.yaml:8:", "model.A[1][1]"],
    ),
    ("empty-file", "", ["bad.yaml", "empty"]),
]


@pytest.mark.parametrize(
    ("text", "needles"), [c[1:] for c in BAD_SPECS], ids=[c[0] for c in BAD_SPECS]
)
def test_bad_spec_exit_2_with_one_clear_message(
    text: str, needles: list[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.yaml").write_text(text, encoding="utf-8")
    result = run("check", "bad.yaml", "--json", "-o", "out.json")
    assert_bad_input(result, *needles)
    assert leftovers(tmp_path, {"bad.yaml"}) == []  # no report, no temporary file


@pytest.mark.parametrize("command", ["vertices", "design"])
def test_bad_spec_other_commands(
    command: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.yaml").write_text(_THETTA, encoding="utf-8")
    assert_bad_input(run(command, "bad.yaml", "--json"), "bad.yaml:", "model.A[1][0]", "thetta")


@pytest.mark.parametrize(
    "expression",
    [
        "__import__('os').system('touch PWNED')",
        "open('PWNED', 'w')",
        "exec('open(\\'PWNED\\', \\'w\\')')",
        "eval('1')",
        "(lambda: 1)()",
        "().__class__.__mro__[1].__subclasses__()",
        "theta.__class__",
        "[x for x in (1, 2)]",
    ],
)
def test_hostile_expressions_rejected(
    expression: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    quoted = "'" + expression.replace("'", "''") + "'"  # a YAML single-quoted scalar
    (tmp_path / "bad.yaml").write_text(edit('"-b/m"', quoted), encoding="utf-8")
    result = run("check", "bad.yaml", "--json")
    assert_bad_input(result, "bad.yaml:8:", "model.A[1][1]")
    assert not (tmp_path / "PWNED").exists()


def test_missing_spec_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert_bad_input(run("check", "nosuch.yaml", "--json"), "nosuch.yaml", "not found")


def test_spec_is_a_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "dir.yaml").mkdir()
    monkeypatch.chdir(tmp_path)
    assert_bad_input(run("vertices", "dir.yaml", "--json"), "dir.yaml", "directory")


@pytest.fixture(scope="module")
def hostile_run(tmp_path_factory: pytest.TempPathFactory) -> subprocess.CompletedProcess:
    """The hostile spec through the real script, with an 80-column (non-terminal) stderr."""
    folder = tmp_path_factory.mktemp("hostile")
    (folder / "bad.yaml").write_text(edit('"-b/m"', f'"{_HOSTILE}"'), encoding="utf-8")
    return run_subprocess("check", "bad.yaml", "--json", cwd=folder, columns=80)


def test_hostile_expression_subprocess(hostile_run: subprocess.CompletedProcess) -> None:
    proc = hostile_run
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert proc.stdout == ""  # in particular, `echo hi` never ran
    assert "Traceback" not in proc.stderr
    message = flat(proc.stderr)
    assert message.startswith("error: bad.yaml:8:")
    assert "model.A[1][1]" in message
    assert message.count("error:") == 1


def test_error_message_is_one_line(hostile_run: subprocess.CompletedProcess) -> None:
    lines = hostile_run.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert _HOSTILE in lines[0]


# -- design failures -----------------------------------------------------------------

UNCONTROLLABLE = """\
name: unc
parameters:
  theta: [1, 3]
states: [x1, x2]
inputs: [u]
model:
  A: [[-1, 0], [0, -2]]
  B: [[1], ["theta - 1"]]   # at theta = 1 the mode -2 is not reachable
design:
  method: place
  poles: [-3, -4]
"""


@pytest.mark.parametrize(
    "text",
    [UNCONTROLLABLE, edit('B: [[0], ["1/m"]]', 'B: [[0], ["(theta - 1)/m"]]')],
    ids=["mode-unreachable", "B-zero"],
)
@pytest.mark.parametrize("command", ["design", "check"])
def test_uncontrollable_vertex_for_place(
    command: str, text: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "unc.yaml").write_text(text, encoding="utf-8")
    result = run(command, "unc.yaml", "--json", "-o", "out.json")
    assert_bad_input(result, "vertex 1 (theta=1)")
    assert leftovers(tmp_path, {"unc.yaml"}) == []


# -- error text is printed verbatim: '[...]' in a message is not Rich markup ------------


def test_markup_closing_tag_in_expression(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.yaml").write_text(edit('"-b/m"', '"[/m]"'), encoding="utf-8")
    assert_bad_input(run("check", "bad.yaml", "--json"), "model.A[1][1]", "[/m]")


def test_markup_tag_in_unknown_key_is_shown(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.yaml").write_text(edit("inputs:", '"[bold]x": 1\ninputs:'), encoding="utf-8")
    assert_bad_input(run("check", "bad.yaml", "--json"), "unknown key '[bold]x'")


def test_markup_in_folder_name_of_usage_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "d[" / "x]"  # the path contains "d[/x]"
    folder.mkdir(parents=True)
    monkeypatch.chdir(folder)
    assert_bad_input(run("check", "--json"), "d[/x]")
