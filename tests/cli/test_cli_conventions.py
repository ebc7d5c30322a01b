"""Help and flag conventions shared by every command (issue 23, section 4)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from lpvtool.cli import app

ROOT = Path(__file__).resolve().parents[2]
MASS_SPRING = str(ROOT / "specs" / "mass_spring.yaml")
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def _help(*command: str) -> str:
    result = CliRunner().invoke(app, [*command, "--help"], env={"COLUMNS": "250"})
    assert result.exit_code == 0, result.output
    return " ".join(ANSI.sub("", result.output).replace("│", " ").split())


CHECK_CODES = "3 inconclusive (the LMI conditions are infeasible"


@pytest.mark.parametrize("command", ["vertices", "design", "cover", "schema", "simulate"])
def test_each_command_lists_its_own_exit_codes(command: str) -> None:
    text = _help(command)
    assert "Exit codes: 0" in text
    assert CHECK_CODES not in text and "0 certified" not in text


def test_check_keeps_its_exit_codes() -> None:
    assert CHECK_CODES in _help("check")


def test_design_says_it_exits_1_when_no_gain_exists() -> None:
    assert "1 a synthesis proved that no gain exists" in _help("design")


@pytest.mark.parametrize(
    ("flag", "metavar"),
    [
        ("--conditions", "KIND"),
        ("--lyapunov", "common|affine|multiaffine"),
        ("--rates", "S,S,..."),
    ],
)
def test_choice_options_show_their_values_not_text(flag: str, metavar: str) -> None:
    text = _help("check")
    assert f"{flag} {metavar}" in text
    assert f"{flag} TEXT" not in text


def test_batch_writes_its_summary_with_output_and_keeps_json_file_hidden(
    tmp_path: Path,
) -> None:
    text = _help("batch")
    assert "--output" in text and "-o" in text and "--json-file" not in text
    out = tmp_path / "s.json"
    result = CliRunner().invoke(app, ["batch", MASS_SPRING, "-j", "1", "--output", str(out)])
    assert result.exit_code == 0, result.output
    assert json.loads(out.read_text())
    old = tmp_path / "old.json"
    result = CliRunner().invoke(app, ["batch", MASS_SPRING, "-j", "1", "--json-file", str(old)])
    assert result.exit_code == 0 and json.loads(old.read_text())
    assert "--json-file is deprecated" in result.stderr
    both = CliRunner().invoke(
        app, ["batch", MASS_SPRING, "-j", "1", "-o", str(out), "--json-file", str(old)]
    )
    assert both.exit_code == 2
