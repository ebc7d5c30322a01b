"""Human output: every table readable at 80 and 120 columns, honest marks, short summaries.

Each shipped spec's check (summary and -v), design, vertices, cover and simulate output,
and a batch over ``specs/`` (plus one malformed spec), are rendered at widths 80 and
120, in a terminal and piped; no cell may end in ``…`` and no line may be longer than
the width. The reports come from one run each (module fixtures); rendering is cheap.

Then the rest of the command line a person meets (issue 9): help without Python types,
-v/-q, batch --json, write targets checked first, a broken pipe, solvers without
semidefinite cones, spec discovery and project defaults, several spec errors at once,
the cost of a large run, progress, and what start-up imports.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from cli_helpers import (
    ANSI,
    BASE,
    assert_bad_input,
    edit,
    flat,
    lpvtool_command,
    run,
    strict_json,
)
from rich.console import Console
from typer.testing import CliRunner

from lpvtool.batch import BatchOptions, find_specs, read_jobs, run_batch
from lpvtool.cli import app
from lpvtool.cli.batch import spec_exit_code
from lpvtool.pipeline.run import prepare
from lpvtool.pipeline.simulate import simulate_spec
from lpvtool.render.batch import batch_table
from lpvtool.render.simulation import render_simulations
from lpvtool.render.tables import (
    render_check,
    render_cover,
    render_design,
    render_vertices,
    summary_table,
    verdict_line,
)
from lpvtool.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
SPECS = sorted((ROOT / "specs").glob("*.yaml"))
MALFORMED = ROOT / "tests" / "data" / "batch" / "malformed.yaml"
WIDTHS = (80, 120)


def rendered(draw: Callable[[Console], None], *, width: int, terminal: bool) -> str:
    """What ``draw`` prints on a console of ``width`` columns (a terminal, or piped)."""
    console = Console(
        file=io.StringIO(),
        width=width,
        force_terminal=terminal,
        color_system="truecolor" if terminal else None,
        record=True,
        highlight=False,
    )
    draw(console)
    return console.export_text(styles=False)


def assert_readable(text: str, width: int, what: str) -> None:
    assert text.strip(), f"{what}: nothing printed"
    for number, line in enumerate(text.splitlines(), 1):
        assert "…" not in line, f"{what} at {width} columns, line {number}: {line!r}"
        assert len(line) <= width, f"{what} at {width} columns, line {number} is {len(line)} long"


@pytest.fixture(scope="module")
def batch_result() -> Any:
    """One batch over specs/ and a malformed spec: the check report of every shipped spec."""
    paths = [*(str(p) for p in SPECS), str(MALFORMED)]
    options = BatchOptions(gamma=None, solver="clarabel", grid=11, scale=True, cover=False)
    return run_batch(read_jobs(find_specs(paths)), options, workers=2)


@pytest.fixture(scope="module")
def reports() -> dict[tuple[str, str], dict[str, Any]]:
    """The vertices, design and cover reports of every shipped spec (``--json``)."""
    runner = CliRunner()
    out = {}
    for spec in SPECS:
        for command in ("vertices", "design", "cover"):
            result = runner.invoke(app, [command, str(spec), "--json"])
            if command == "cover" and result.exit_code == 2:
                continue  # "nothing to cover"
            assert result.exit_code == 0, (spec, command, result.output)
            out[(spec.name, command)] = json.loads(result.stdout)
    return out


def check_report(batch_result: Any, name: str) -> dict[str, Any]:
    for r in batch_result.results:
        if Path(r.spec).name == name:
            assert r.report is not None, r.error
            return dict(r.report)
    raise AssertionError(name)


@pytest.mark.parametrize("terminal", [False, True], ids=["piped", "tty"])
@pytest.mark.parametrize("width", WIDTHS)
def test_check_output_of_every_spec_fits(batch_result: Any, width: int, terminal: bool) -> None:
    for spec in SPECS:
        report = check_report(batch_result, spec.name)
        for verbose in (False, True):
            text = rendered(
                lambda c, r=report, v=verbose: render_check(r, c, verbose=v),
                width=width,
                terminal=terminal,
            )
            assert_readable(text, width, f"check{' -v' if verbose else ''} {spec.name}")


@pytest.mark.parametrize("width", WIDTHS)
def test_the_verdict_line_of_every_spec_is_one_line(batch_result: Any, width: int) -> None:
    """The verdict line carries the numbers and never wraps, with or without -v and -q.

    It is the last line, or the last but one when a ``next:`` hint follows it (issue 23 §3).
    """
    for spec in SPECS:
        report = check_report(batch_result, spec.name)
        verdict = str(verdict_line(report))
        assert len(verdict) <= 80, f"{spec.name}: the verdict line is {len(verdict)} long"
        for verbose, quiet in ((False, False), (True, False), (False, True)):
            text = rendered(
                lambda c, r=report, v=verbose, q=quiet: render_check(r, c, verbose=v, quiet=q),
                width=width,
                terminal=False,
            )
            lines = text.rstrip("\n").splitlines()
            if lines[-1].startswith("next: "):
                assert report.get("next_step") and not quiet, (spec.name, verbose, quiet)
                lines = lines[:-1]
            assert lines[-1] == verdict, (spec.name, verbose, quiet)


@pytest.mark.parametrize("terminal", [False, True], ids=["piped", "tty"])
@pytest.mark.parametrize("width", WIDTHS)
def test_design_vertices_cover_output_fits(
    reports: dict[tuple[str, str], dict[str, Any]], width: int, terminal: bool
) -> None:
    draw = {"vertices": render_vertices, "design": render_design, "cover": render_cover}
    assert {name for name, _ in reports} == {p.name for p in SPECS}
    for (name, command), report in reports.items():
        text = rendered(
            lambda c, r=report, f=draw[command]: f(r, c), width=width, terminal=terminal
        )
        assert_readable(text, width, f"{command} {name}")


@pytest.mark.parametrize("width", WIDTHS)
def test_batch_output_fits_and_shows_full_paths_and_locations(
    batch_result: Any, width: int
) -> None:
    codes = [spec_exit_code(r) for r in batch_result.results]
    text = rendered(
        lambda c: c.print(batch_table(batch_result, codes)), width=width, terminal=False
    )
    assert_readable(text, width, "batch")
    flat = " ".join(text.split())
    for spec in SPECS:
        assert str(spec) in text.replace("\n", "") or str(spec) in flat
    bad = next(r for r in batch_result.results if r.error is not None)
    assert bad.error.message.startswith(f"{MALFORMED}:")  # file:line:col
    assert " ".join(bad.error.message.split()) in flat


@pytest.fixture(scope="module")
def simulations() -> list[Any]:
    out = []
    for spec in SPECS:
        loaded = load_spec(spec)
        if loaded.simulations:
            out.append(simulate_spec(prepare(loaded, str(spec))))
    assert out
    return out


@pytest.mark.parametrize("width", WIDTHS)
def test_simulate_output_fits(simulations: list[Any], width: int) -> None:
    for results in simulations:
        text = rendered(lambda c, r=results: render_simulations(r, c), width=width, terminal=True)
        assert_readable(text, width, f"simulate {results[0].model_name}")


# -- the check summary ----------------------------------------------------------------


def test_buck_check_summary_is_short_and_ends_with_the_numbers(batch_result: Any) -> None:
    report = check_report(batch_result, "buck.yaml")
    text = rendered(lambda c: render_check(report, c), width=80, terminal=False)
    lines = text.rstrip().splitlines()
    assert len(lines) <= 20, text
    assert lines[-1].startswith("next: the frozen bound 10.03 is the floor"), lines[-1]
    last = lines[-2]
    assert last.startswith("verdict: refuted"), last
    l2 = next(t for t in report["tests"] if t["name"] == "l2_gain")
    for needle in ("γ 0.01 impossible", "γ_min 22.1", "floor 21.96", "frozen ≥ 10.03"):
        assert needle in last, last
    # Printed bounds stay bounds: γ_min rounded up, the proven frozen bound down.
    bound = report["frozen"]["hinf"]["lower_bound"]
    assert 21.96 < l2["gamma_min"] <= 23.06 and 10.03 <= bound < 10.04  # refined (issue 19)
    assert "Vertex gains" not in text and "hypothes" not in text  # behind -v
    assert len(lines[-1]) <= 80 and len(lines[-2]) <= 80


def test_verbose_has_the_detail_and_quiet_only_the_verdict(batch_result: Any) -> None:
    report = check_report(batch_result, "buck.yaml")
    verbose = rendered(lambda c: render_check(report, c, verbose=True), width=80, terminal=False)
    assert "Vertex gains" in verbose and "Theorem 3.2" in verbose
    assert "B does not depend on θ" in verbose
    quiet = rendered(lambda c: render_check(report, c, quiet=True), width=80, terminal=False)
    assert quiet.strip() == str(verdict_line(report))


def test_marks_mean_pass_or_fail(batch_result: Any) -> None:
    """No ✗ for a hypothesis that only selects a branch; no ✓ grid under an uncertified test."""
    report = check_report(batch_result, "buck.yaml")
    verbose = rendered(lambda c: render_check(report, c, verbose=True), width=120, terminal=False)
    assert "✗" not in verbose  # nothing failed on buck's grid; hypotheses are yes / no facts
    facts = [line.split() for line in verbose.splitlines() if "B does not depend on θ" in line]
    facts = [words for words in facts if words[0] in ("yes", "no")]
    assert facts and all(words[0] == "no" for words in facts), facts
    for test in report["tests"]:
        row = rendered(lambda c, t=test: c.print(summary_table([t])), width=120, terminal=False)
        if test["status"] != "certified":
            assert "✓" not in row, row


def test_verdict_line_without_gamma_and_certified() -> None:
    report = {
        "verdict": "certified",
        "summary": "s",
        "tests": [{"name": "l2_gain", "status": "certified", "gamma": None, "gamma_min": 0.5}],
        "frozen": {"hinf": {"lower_bound": 0.25, "max_norm": 0.26}},
    }
    assert str(verdict_line(report)) == "verdict: certified · γ_min 0.5 · frozen ≥ 0.25"
    report["tests"][0]["gamma"] = 2.0
    assert "γ 2 certified" in str(verdict_line(report))
    report["tests"][0]["status"] = "conditions_infeasible"
    assert "γ 2 not excluded" in str(verdict_line(report))
    report["verdict"] = "conditions_infeasible"
    assert str(verdict_line(report)).startswith("verdict: conditions infeasible · ")


def test_the_verdict_line_tells_gamma_from_gamma_min() -> None:
    """Issue 13.4: γ = 0.50000001 is not printed as γ_min's 0.5."""
    report = {
        "verdict": "certified",
        "summary": "s",
        "tests": [
            {"name": "l2_gain", "status": "certified", "gamma": 0.50000001, "gamma_min": 0.5}
        ],
        "frozen": {"hinf": {"lower_bound": 0.4999999, "max_norm": 0.5}},
    }
    line = str(verdict_line(report))
    assert line == "verdict: certified · γ 0.50000001 certified · γ_min 0.5 · frozen ≥ 0.4999999"
    report["tests"][0].update(gamma=0.5)  # no γ asked: the test's γ is γ_min
    assert str(verdict_line(report)) == "verdict: certified · γ_min 0.5 · frozen ≥ 0.4999999"
    report["tests"][0].update(gamma=0.01, gamma_min=10.78)
    assert "γ 0.01 certified · γ_min ≤ 0.01 ·" in str(verdict_line(report))


# -- the command line: help, write targets, pipes, solvers, discovery, config ----------

BUCK = ROOT / "specs" / "buck.yaml"
MASS_SPRING = ROOT / "specs" / "mass_spring.yaml"


@pytest.fixture(autouse=True)
def wide_console(monkeypatch: pytest.MonkeyPatch) -> None:
    """Keep Rich from hard-wrapping messages, so substrings can be matched."""
    monkeypatch.setenv("COLUMNS", "1000")


COMMANDS = ("vertices", "design", "check", "cover", "schema", "batch", "simulate")


@pytest.mark.parametrize("command", ["", *COMMANDS])
def test_help_has_no_python_types_one_example_and_the_exit_codes(command: str) -> None:
    result = run(*([command] if command else []), "--help")
    assert result.exit_code == 0, result.output
    text = ANSI.sub("", result.stdout)
    for python in ("<bool>", "<list", "<int", "<float>", "<str>", "<path>", "range]", "[x>", "{"):
        assert python not in text, (python, text)
    assert text.count("Example:") == 1, text
    shown = flat(text)
    assert "Exit codes" in shown and "2 bad input or usage" in shown
    if command in ("", "check", "batch"):  # the others list their own (issue 23)
        for code in ("0 certified", "1 not certified", "3 inconclusive"):
            assert code in shown, (code, shown)


def test_root_help_offers_shell_completion() -> None:
    shown = flat(run("--help").stdout)
    assert "--install-completion" in shown and "--show-completion" in shown


def test_check_quiet_prints_the_verdict_line_only() -> None:
    result = run("check", MASS_SPRING, "-q")
    assert result.exit_code == 0, result.output
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("verdict: certified"), result.stdout


def test_check_default_is_a_summary_and_verbose_adds_the_detail() -> None:
    short = run("check", MASS_SPRING)
    assert short.exit_code == 0, short.output
    assert short.stdout.strip().splitlines()[-1].startswith("verdict: certified")
    assert "Vertex gains" not in short.stdout and "Theorem" not in short.stdout
    full = run("check", MASS_SPRING, "--verbose")
    assert full.exit_code == 0, full.output
    assert "Vertex gains" in full.stdout and "Theorem" in full.stdout
    assert full.stdout.strip().splitlines()[-1] == short.stdout.strip().splitlines()[-1]


def test_batch_json_is_on_stdout_and_json_file_writes_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    shutil.copy(MASS_SPRING, tmp_path / "ms.yaml")
    result = run("batch", "ms.yaml", "-j", 1, "--json", "--json-file", "s.json")
    assert result.exit_code == 0, result.output
    summary = strict_json(result.stdout)  # stdout is the JSON document, nothing else
    assert summary["exit_code"] == 0 and summary["specs"][0]["outcome"] == "certified"
    assert strict_json((tmp_path / "s.json").read_text(encoding="utf-8")) == summary
    short = run("batch", "ms.yaml", "-j", 1, "-o", "t.json")
    assert short.exit_code == 0, short.output
    assert strict_json((tmp_path / "t.json").read_text(encoding="utf-8"))["exit_code"] == 0
    assert "ms.yaml" in short.stdout  # the table, for people


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        (("check", MASS_SPRING, "-o", "/no/such/dir/x.json"), "-o /no/such/dir/x.json"),
        (("design", MASS_SPRING, "-o", "/no/such/dir/x.json"), "-o /no/such/dir/x.json"),
        (("simulate", BUCK, "--plot", "/no/such/x.png"), "--plot /no/such/x.png"),
        (("simulate", BUCK, "--csv", "/no/such/x.csv"), "--csv /no/such/x.csv"),
        (("simulate", BUCK, "-o", "/no/such/x.json"), "-o /no/such/x.json"),
        (("batch", MASS_SPRING, "--junit", "/no/such/j.xml"), "--junit /no/such/j.xml"),
        (("batch", MASS_SPRING, "--json-file", "/no/such/s.json"), "--json-file /no/such/s.json"),
    ],
)
def test_write_targets_are_checked_before_any_work(args: tuple[object, ...], flag: str) -> None:
    result = run(*args)
    message = assert_bad_input(result, flag, "does not exist")
    assert ".tmp" not in message


def test_output_target_that_is_a_folder_is_refused(tmp_path: Path) -> None:
    assert_bad_input(run("check", MASS_SPRING, "-o", tmp_path), str(tmp_path), "is a folder")


def test_broken_pipe_exits_quietly(tmp_path: Path) -> None:
    """The reader goes away before the report is written (as ``| head -c1`` does)."""
    env = {k: v for k, v in os.environ.items() if k != "LPVTOOL_DEBUG"}
    proc = subprocess.Popen(
        [*lpvtool_command(), "check", str(BUCK), "--json"],
        cwd=tmp_path,
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # no reader: every write to stdout is a broken pipe
    stderr = proc.stderr.read().decode()
    code = proc.wait(timeout=300)
    assert "Traceback" not in stderr and "BrokenPipe" not in stderr and "error" not in stderr
    assert code == 1, (code, stderr)  # the verdict's exit code (refuted), not "bad input"
    shell = subprocess.run(
        f"{' '.join(lpvtool_command())} check {BUCK} --json | head -c1",
        shell=True,
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert shell.stdout == "{" and "Traceback" not in shell.stderr, shell.stderr


def test_spec_discovery_walks_up_to_the_repository_root(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "pyproject.toml").write_text("[project]\nname = 'x'\n", encoding="utf-8")
    shutil.copy(MASS_SPRING, tmp_path / "lpvtool.yaml")
    deep = tmp_path / "a" / "b"
    deep.mkdir(parents=True)
    monkeypatch.chdir(deep)
    result = run("vertices", "--json")
    assert result.exit_code == 0, result.output
    assert Path(strict_json(result.stdout)["spec"]).resolve() == tmp_path / "lpvtool.yaml"


def test_spec_discovery_stops_at_the_repository_root(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    shutil.copy(MASS_SPRING, tmp_path / "lpvtool.yaml")  # above the root: never found
    repo = tmp_path / "repo"
    (repo / "sub").mkdir(parents=True)
    (repo / ".git").mkdir()
    monkeypatch.chdir(repo / "sub")
    assert_bad_input(run("vertices"), "no SPEC given", str(repo))


@pytest.mark.parametrize("where", ["lpvtool.toml", "pyproject.toml"])
def test_config_sets_defaults_and_flags_win(
    where: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    table = "grid = 3\nsolver = 'cvxopt'\n"
    text = table if where == "lpvtool.toml" else "[tool.lpvtool]\n" + table
    (tmp_path / where).write_text(text, encoding="utf-8")
    (tmp_path / ".git").mkdir()
    (tmp_path / "sub").mkdir()
    monkeypatch.chdir(tmp_path / "sub")
    from_config = strict_json(run("check", MASS_SPRING, "--json").stdout)
    grids = [t["grid"] for t in from_config["tests"] if t.get("grid")]
    assert grids and all(g["per_axis"] == 3 for g in grids)
    assert {t["solver"]["solver"] for t in from_config["tests"] if t.get("solver")} == {"cvxopt"}
    from_flag = strict_json(run("check", MASS_SPRING, "--json", "--grid", 2).stdout)
    assert all(t["grid"]["per_axis"] == 2 for t in from_flag["tests"] if t.get("grid"))


def test_config_with_an_unknown_key_is_bad_input(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "lpvtool.toml").write_text("gird = 3\n", encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    assert_bad_input(run("check", MASS_SPRING), "lpvtool.toml", "gird", "grid")


def test_config_excludes_apply_to_batch(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "lpvtool.toml").write_text("exclude = ['drafts/*']\n", encoding="utf-8")
    (tmp_path / "drafts").mkdir()
    (tmp_path / "drafts" / "broken.yaml").write_text("name: [\n", encoding="utf-8")
    shutil.copy(MASS_SPRING, tmp_path / "ms.yaml")
    monkeypatch.chdir(tmp_path)
    result = run("batch", ".", "-j", 1, "--json")
    assert result.exit_code == 0, result.output
    assert [Path(s["spec"]).name for s in strict_json(result.stdout)["specs"]] == ["ms.yaml"]


def test_several_spec_errors_are_reported_together(capsys: pytest.CaptureFixture[str]) -> None:
    """The CLI side of SpecErrors: one located line per error, exit 2."""
    import typer

    from lpvtool.cli.base import run_command
    from lpvtool.errors import SpecError, SpecErrors

    errors = [
        SpecError("first", file="s.yaml", path="model.A", line=3, column=5),
        SpecError("second", file="s.yaml", path="design.Q", line=9, column=2),
    ]

    def body() -> int:
        raise SpecErrors(errors)

    with pytest.raises(typer.Exit) as exit_info:
        run_command(body)
    assert exit_info.value.exit_code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines[:2] == ["error: s.yaml:3:5: model.A: first", "error: s.yaml:9:2: design.Q: second"]
    assert "2 errors" in lines[2]
    assert isinstance(SpecErrors(errors), SpecError)
    assert str(SpecErrors(errors)).splitlines()[1] == "s.yaml:9:2: design.Q: second"


def test_the_refusal_of_a_large_job_says_how_to_raise_the_limit() -> None:
    result = run("check", BUCK, "--max-lmis", 8)
    assert_bad_input(
        result, "error: --max-lmis:", "above the limit of 8", "raise the limit on LMIs to 9"
    )


def test_check_reports_its_stages_to_a_progress_callback() -> None:
    from lpvtool.cli.progress import work_line
    from lpvtool.pipeline.run import check_options, check_spec, prepare
    from lpvtool.spec import load_spec

    prepared = prepare(load_spec(MASS_SPRING), str(MASS_SPRING))
    events: list[Any] = []
    check_spec(prepared, check_options(prepared, grid=2), progress=events.append)
    stages = [e.message for e in events if e.kind == "stage"]
    assert any("vertex gains" in s for s in stages) and any("LMI" in s for s in stages)
    line, large = work_line(prepared, check_options(prepared, grid=11))
    assert "2 vertices" in line and "LMIs per test" in line and "11 points" in line
    assert not large


@pytest.mark.parametrize(
    ("options", "counted"),
    [
        ({}, "up to 8 LMIs per test (Bernstein"),  # the spec's elevation 5: 3 + 5
        ({"elevate": 1}, "up to 4 LMIs per test (Bernstein"),
        ({"conditions": "pairwise"}, "up to 3 LMIs per test (pairwise"),
    ],
    ids=["spec", "elevate-1", "pairwise"],
)
def test_the_cost_line_counts_the_conditions_the_run_will_use(
    options: dict[str, Any], counted: str
) -> None:
    """B varies (Bernstein by default): the line follows the spec and the overrides."""
    from lpvtool.cli.progress import work_line
    from lpvtool.pipeline.run import check_options, prepare, work_estimate
    from lpvtool.spec import load_spec

    path = ROOT / "tests" / "data" / "bernstein" / "issue13.yaml"
    prepared = prepare(load_spec(path), str(path))
    chosen = check_options(prepared, grid=0, **options)
    line, _ = work_line(prepared, chosen)
    assert counted in line
    assert work_estimate(prepared, chosen).n_lmis == int(counted.split()[2])


@pytest.mark.parametrize(
    "argv",
    [["--help"], ["check", "--help"], ["check", "{bad}"]],
    ids=["help", "check-help", "spec-error"],
)
def test_start_up_does_not_import_the_heavy_packages(argv: list[str], tmp_path: Path) -> None:
    """--help and a spec error never wait for picos, matplotlib or scipy.signal."""
    bad = tmp_path / "bad.yaml"
    bad.write_text(edit("A: [[0, 1],", "A: [[0, 1, 2],", BASE), encoding="utf-8")
    argv = [str(bad) if a == "{bad}" else a for a in argv]
    code = (
        "import sys\n"
        "from lpvtool.cli import app\n"
        "try:\n"
        f"    app({argv!r})\n"
        "except SystemExit as e:\n"
        "    code = e.code\n"
        "heavy = sorted(m for m in ('picos', 'matplotlib', 'scipy.signal') if m in sys.modules)\n"
        "print('HEAVY', heavy, code, file=sys.stderr)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False
    )
    assert "HEAVY [] " in proc.stderr, proc.stderr
    assert proc.stderr.strip().endswith("2" if argv[-1] == str(bad) else "0"), proc.stderr
