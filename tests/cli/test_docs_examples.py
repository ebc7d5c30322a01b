"""Every shell example of README.md and docs/*.md runs, so the documentation cannot drift.

An example is a line of a ```` ```sh ```` block that starts with ``lpvtool `` or
``.venv/bin/lpvtool ``; ``make``, ``pip``, ``source`` and other lines, and comments, are
not run. Each example runs once, in-process (typer's CliRunner on ``lpvtool.cli.app``),
from the repository root. It must exit 0, 1 or 3 (an answer), never 2 (bad usage or
input); a trailing ``# exit N`` states the code, and then exactly N is required. A
trailing ``# docs-test: skip (why)`` keeps an example out. Options that write files get
their paths moved into a temporary folder. docs/README.md, "Examples that run", is the
reader's version of these rules.
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass
from pathlib import Path

import pytest
from cli_helpers import run

ROOT = Path(__file__).resolve().parents[2]
PROGRAMS = ("lpvtool", ".venv/bin/lpvtool")
#: Options whose value is a file or folder the command writes.
WRITES = {"-o", "--output", "--plot", "--csv", "--junit", "--json-file", "--cache"}
ANSWERS = {0, 1, 3}  # certified, not certified, inconclusive; 2 is bad usage or input
SHELL_SYNTAX = {"|", ">", ">>", "<", "&&", "||", ";", "&"}


@dataclass(frozen=True)
class Example:
    """One documented command: where it is, its words, and what its comment says."""

    where: str
    args: tuple[str, ...]
    comment: str

    @property
    def expected(self) -> int | None:
        """The exit code the comment states (``# exit 1``), if it states one."""
        found = re.search(r"\bexit (\d)\b", self.comment)
        return int(found.group(1)) if found else None

    @property
    def skipped(self) -> bool:
        """Whether the comment keeps the example out of the test."""
        return "docs-test: skip" in self.comment


def documents() -> list[Path]:
    """README.md and every page under docs/, in a stable order."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _split_comment(line: str) -> tuple[list[str], str]:
    """The words of a shell line and its trailing comment (a ``#`` outside quotes)."""
    for match in re.finditer(r"\s#", line):
        head = line[: match.start()]
        try:
            words = shlex.split(head)
        except ValueError:  # the '#' is inside an open quote
            continue
        return words, line[match.end() :].strip()
    return shlex.split(line), ""


def shell_lines(path: Path) -> list[tuple[int, str]]:
    """(line number, logical line) of every ```sh block, continuations joined."""
    found: list[tuple[int, str]] = []
    fence: str | None = None
    pending, start = "", 0
    for number, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        stripped = raw.strip()
        if stripped.startswith("```"):
            fence = None if fence is not None else stripped[3:].strip()
            continue
        if fence != "sh":
            continue
        if not pending:
            start = number
        if stripped.endswith("\\"):
            pending += stripped[:-1] + " "
            continue
        found.append((start, pending + stripped))
        pending = ""
    return found


def examples() -> list[Example]:
    """Every lpvtool command of the documentation, in reading order."""
    found = []
    for path in documents():
        for number, line in shell_lines(path):
            if not line.startswith(tuple(p + " " for p in PROGRAMS)):
                continue
            words, comment = _split_comment(line)
            where = f"{path.relative_to(ROOT)}:{number}"
            found.append(Example(where, tuple(words[1:]), comment))
    return found


def in_tmp(args: tuple[str, ...], tmp: Path) -> list[str]:
    """The arguments, with every written path moved into ``tmp`` (same file name).

    A folder (a path that ends with ``/``, as ``export -o build/``) becomes ``tmp``.
    """
    out: list[str] = []
    moved = False
    for word in args:
        if moved:
            out.append(str(tmp) if word.endswith("/") else str(tmp / Path(word).name))
            moved = False
        elif word in WRITES:
            out.append(word)
            moved = True
        elif "=" in word and word.split("=", 1)[0] in WRITES:
            option, value = word.split("=", 1)
            out.append(f"{option}={tmp / Path(value).name}")
        else:
            out.append(word)
    return out


EXAMPLES = examples()


def test_the_documentation_has_examples_to_run() -> None:
    wheres = {e.where.split(":")[0] for e in EXAMPLES}
    assert "README.md" in wheres and "docs/tutorial.md" in wheres, wheres
    assert len(EXAMPLES) >= 10


@pytest.mark.parametrize("example", EXAMPLES, ids=[e.where for e in EXAMPLES])
def test_example_runs(example: Example, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    if example.skipped:
        pytest.skip(example.comment)
    syntax = SHELL_SYNTAX.intersection(example.args)
    assert not syntax, (
        f"{example.where}: {sorted(syntax)} needs a shell; rewrite the example, or mark it "
        "'# docs-test: skip (why)'"
    )
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("COLUMNS", "80")
    result = run(*in_tmp(example.args, tmp_path))
    shown = f"{example.where}: lpvtool {' '.join(example.args)}\n{result.output[-3000:]}"
    if example.expected is not None:
        assert result.exit_code == example.expected, shown
    else:
        assert result.exit_code in ANSWERS, shown
    if result.exit_code != 3:
        assert result.exception is None or isinstance(result.exception, SystemExit), shown


def test_written_paths_move_into_the_temporary_folder(tmp_path: Path) -> None:
    args = ("check", "x.yaml", "-o", "build/r.json", "--plot=build/p.png", "--grid", "0")
    assert in_tmp(args, tmp_path) == [
        "check",
        "x.yaml",
        "-o",
        str(tmp_path / "r.json"),
        f"--plot={tmp_path / 'p.png'}",
        "--grid",
        "0",
    ]
    assert in_tmp(("export", "x.yaml", "-o", "build/"), tmp_path)[-1] == str(tmp_path)


def test_comments_state_codes_and_skips() -> None:
    words, comment = _split_comment("lpvtool check 'a # b.yaml' --gamma 2   # exit 1")
    assert words == ["lpvtool", "check", "a # b.yaml", "--gamma", "2"]
    assert Example("x", tuple(words[1:]), comment).expected == 1
    skip = Example("x", (), _split_comment("lpvtool batch d  # docs-test: skip (Dask)")[1])
    assert skip.skipped and skip.expected is None
