"""The progress hook: which events the analysis sends, in which order, and how many.

A recording callback stands in for the terminal; nothing here depends on time.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest
from rich.console import Console
from typer.testing import CliRunner

from lpvtool.analysis import CheckOptions, run_check
from lpvtool.cli import app
from lpvtool.design import design_at_vertices
from lpvtool.pipeline.run import check_options, check_spec, prepare
from lpvtool.progress import ProgressEvent, notify
from lpvtool.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
MASS_SPRING = ROOT / "specs" / "mass_spring.yaml"


@pytest.fixture(scope="module")
def mass_spring() -> tuple[object, object]:
    prepared = prepare(load_spec(MASS_SPRING), str(MASS_SPRING))
    gains = design_at_vertices(prepared.model, prepared.spec.design)
    return prepared, gains


def _run(mass_spring: tuple[object, object], grid: int) -> tuple[list[ProgressEvent], object]:
    prepared, gains = mass_spring
    events: list[ProgressEvent] = []
    result = run_check(
        prepared.model,  # type: ignore[attr-defined]
        gains,  # type: ignore[arg-type]
        CheckOptions(grid=grid),
        progress=events.append,
    )
    return events, result


def test_run_check_sends_build_solve_verify_then_grid(mass_spring: tuple[object, object]) -> None:
    events, result = _run(mass_spring, grid=3)
    kinds = [e.kind for e in events]
    n_solved = len(result.tests) - 1  # every test but the central point is solved
    on_grid = [t.name for t in result.tests if t.role in ("closed_loop", "paper")]
    assert kinds == [
        "build",
        "build",
        *["solve"] * n_solved,
        "verify",
        "grid",
        "grid",
        "verify",
        *["grid"] * len(on_grid),
    ]
    solves = [e for e in events if e.kind == "solve"]
    assert [(e.index, e.total) for e in solves] == [(i, n_solved) for i in range(1, n_solved + 1)]
    assert [e.test for e in solves] == [t.name for t in result.tests[:-1]]
    checks = [e for e in events if e.kind == "grid" and e.total]
    assert [(e.index, e.total) for e in checks] == [
        (k, len(on_grid)) for k in range(1, len(on_grid) + 1)
    ]
    assert [e.test for e in checks] == on_grid
    q = len(mass_spring[0].model.parameter_names)  # type: ignore[attr-defined]
    assert f"({3**q:,} points)" in events[n_solved + 4].message  # 3 per axis


def test_no_grid_no_grid_events(mass_spring: tuple[object, object]) -> None:
    events, _ = _run(mass_spring, grid=0)
    assert "grid" not in {e.kind for e in events}
    assert [e.kind for e in events][-1] == "verify"  # the central point comes last


def test_check_spec_sends_its_stages_around_the_analysis() -> None:
    prepared = prepare(load_spec(MASS_SPRING), str(MASS_SPRING))
    events: list[ProgressEvent] = []
    check_spec(prepared, check_options(prepared, grid=0), progress=events.append)
    assert [e.kind for e in events[:2]] == ["stage", "stage"]
    assert "vertex gains" in events[0].message
    assert events[2].kind == "build"
    assert {e.kind for e in events[2:]} == {"build", "solve", "verify"}


def test_an_event_reads_as_one_line_and_checks_its_count() -> None:
    assert ProgressEvent("solve", "solving l2_gain", 3, 5, "l2_gain").text() == (
        "solving l2_gain (3/5)"
    )
    assert ProgressEvent("build", "building").text() == "building"
    with pytest.raises(ValueError, match="index"):
        ProgressEvent("grid", "grid check", 4, 3)
    notify(None, "stage", "nobody listens")  # no hook: nothing happens


def test_the_terminal_shows_the_events_and_a_pipe_gets_none() -> None:
    from lpvtool.cli.progress import stage_progress

    piped = Console(file=io.StringIO(), force_terminal=False)
    with stage_progress(console=piped) as hook:
        assert hook is None
    terminal = Console(file=io.StringIO(), force_terminal=True, width=80)
    with stage_progress(console=terminal) as hook:
        assert hook is not None
        hook(ProgressEvent("stage", "building and solving the LMI tests"))
        hook(ProgressEvent("solve", "solving l2_gain", 2, 4, "l2_gain"))
    with stage_progress(quiet=True, console=terminal) as hook:
        assert hook is None


def test_check_json_stdout_holds_only_the_report() -> None:
    result = CliRunner().invoke(app, ["check", str(MASS_SPRING), "--json", "--grid", "2"])
    assert result.exit_code in (0, 1, 3), result.output
    report = json.loads(result.stdout)
    assert report["tests"]
