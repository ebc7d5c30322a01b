"""Help and flag conventions shared by every command (issue 23, section 4)."""

from __future__ import annotations

import re

import pytest
from typer.testing import CliRunner

from lpvtool.cli import app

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
