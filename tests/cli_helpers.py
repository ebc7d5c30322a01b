"""What the command-line tests share: the in-process runner, its readers and a small spec.

Used by tests/cli/test_cli.py and tests/cli/test_human_output.py, and by
tests/unit/test_spec.py for ``where`` (imported as ``cli_helpers``, like ``peers_cvxpy``).
Each CLI test file keeps its own autouse fixture that widens the console, so the width
is set where it is relied on.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path
from typing import Any

from typer.testing import CliRunner, Result

from lpvtool.cli import app

# A self-contained copy of specs/mass_spring.yaml for the bad-input tests, so that
# line and column numbers do not move when the shipped spec is edited.
BASE = """\
name: ms
constants: {m: 2, b: 0.5}
parameters:
  theta: [1, 3]
states: [z, z_dot]
inputs: [u]
model:
  A: [[0, 1], ["-theta/m", "-b/m"]]
  B: [[0], ["1/m"]]
design:
  method: place
  poles: [-1, -1]
"""

ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def run(*args: object) -> Result:
    """Invoke the CLI in-process; every argument is turned into a string."""
    return CliRunner().invoke(app, [str(a) for a in args])


def flat(text: str) -> str:
    """Drop ANSI escapes and collapse whitespace (Rich may wrap long lines)."""
    return " ".join(ANSI.sub("", text).split())


def _no_constant(name: str) -> Any:
    raise AssertionError(f"non-standard JSON constant {name} in the report")


def strict_json(text: str) -> Any:
    """Parse JSON, refusing NaN, Infinity and -Infinity."""
    return json.loads(text, parse_constant=_no_constant)


def edit(old: str, new: str, text: str = BASE) -> str:
    """``text`` with its one occurrence of ``old`` replaced by ``new``."""
    assert text.count(old) == 1, f"{old!r} must occur exactly once"
    return text.replace(old, new)


def where(text: str, needle: str, after: str = "") -> tuple[int, int]:
    """1-based (line, column) of the first ``needle`` in ``text`` (after ``after``)."""
    index = text.index(needle, text.index(after) + len(after) if after else 0)
    line = text.count("\n", 0, index) + 1
    column = index - (text.rfind("\n", 0, index) + 1) + 1
    return line, column


def leftovers(folder: Path, keep: set[str]) -> list[str]:
    """Files in ``folder`` other than ``keep`` (e.g. temporary files of an atomic write)."""
    return sorted(p.name for p in folder.iterdir() if p.name not in keep)


def assert_bad_input(result: Result, *needles: str) -> str:
    """Exit 2, nothing on stdout, one ``error:`` message on stderr containing every needle."""
    message = flat(result.stderr)
    assert result.exit_code == 2, (result.exit_code, result.output, result.exception)
    assert isinstance(result.exception, SystemExit), repr(result.exception)
    assert "Traceback" not in result.output
    assert result.stdout == ""
    assert message.startswith("error:"), message
    count = message.count("error:")  # one error, or several listed then counted (like ruff)
    assert count == 1 or f"error: {count - 1} errors" in message, message
    for needle in needles:
        assert needle in message, f"{needle!r} not in {message!r}"
    return message


def lpvtool_command() -> list[str]:
    """The installed console script, or ``python -m lpvtool.cli`` where there is none."""
    script = Path(sys.executable).with_name("lpvtool")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "lpvtool.cli"]
