"""The check output of a spec with rate bounds fits 80 columns and stays short.

Issue 23, section 4: the rate-bounded table was cut at 80 columns (``certi…``,
``stat…``), and the default output grew from 16 to about 40 lines with each test's
theorem paragraph shown without ``-v``. The shipped specs declare no rate bounds, so
this file adds one (the mass-spring of specs/, with |dθ/dt| ≤ 0.5).
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import pytest
from rich.console import Console
from typer.testing import CliRunner

from lpvtool.cli import app
from lpvtool.render.tables import render_check

ROOT = Path(__file__).resolve().parents[2]
RATED = (ROOT / "specs" / "mass_spring.yaml").read_text().replace(
    "theta: [1, 3]", "theta: {range: [1, 3], rate: 0.5}"
) + "\nanalysis:\n  gamma: 5\n"


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    spec = tmp_path_factory.mktemp("rates") / "ms_rate.yaml"
    spec.write_text(RATED)
    result = CliRunner().invoke(app, ["check", str(spec), "--json"])
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    assert out["rate_bounded"]["tests"], "the spec must run rate-bounded tests"
    return out


def _render(report: dict[str, Any], width: int, verbose: bool) -> str:
    console = Console(file=io.StringIO(), width=width, record=True, color_system=None)
    render_check(report, console, verbose=verbose)
    return console.export_text(styles=False)


@pytest.mark.parametrize("width", (80, 120))
@pytest.mark.parametrize("verbose", (False, True))
def test_the_check_output_with_rate_bounds_fits(
    report: dict[str, Any], width: int, verbose: bool
) -> None:
    text = _render(report, width, verbose)
    for number, line in enumerate(text.splitlines(), 1):
        assert "…" not in line, f"width {width}, line {number}: {line!r}"
        assert len(line) <= width, f"width {width}, line {number} is {len(line)} long"
    assert "certified" in text and "rate_bounded" in text


def test_the_default_output_keeps_the_theorem_paragraphs_for_verbose(
    report: dict[str, Any],
) -> None:
    short = _render(report, 80, False)
    long = _render(report, 80, True)
    assert "Gahinet" not in short and "Gahinet" in long
    assert len(short.splitlines()) <= 30, short
