"""Write docs/cli.md from every command's ``--help``, so the CLI reference cannot drift.

``python docs/gen_cli.py`` (or ``make docs``) rewrites the file; ``--check`` only compares
and exits 1 when the file is out of date (``tests/cli/test_docs.py`` runs the comparison).
The help is rendered in-process by typer's rich formatter at a fixed width and without
colour, so the text does not depend on the terminal it is generated in.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGET = ROOT / "docs" / "cli.md"
WIDTH = 100  # columns of the rendered help; a constant, so the file is reproducible

HEADER = """\
# CLI reference

Generated from each command's `--help` by `docs/gen_cli.py` (`make docs`); do not edit
by hand. `tests/cli/test_docs.py` fails when this file is out of date. The options, shared
behaviours (SPEC discovery, `--json`, `-o`, progress) and project defaults are explained
in [usage.md](usage.md).
"""


def _help(args: list[str]) -> str:
    import typer.rich_utils as rich_utils
    from typer.testing import CliRunner

    from lpvtool.cli import app

    saved = rich_utils.MAX_WIDTH, rich_utils.FORCE_TERMINAL, rich_utils.COLOR_SYSTEM
    rich_utils.MAX_WIDTH, rich_utils.FORCE_TERMINAL, rich_utils.COLOR_SYSTEM = (
        WIDTH,
        False,
        None,
    )
    try:
        result = CliRunner().invoke(app, [*args, "--help"], prog_name="lpvtool")
    finally:
        rich_utils.MAX_WIDTH, rich_utils.FORCE_TERMINAL, rich_utils.COLOR_SYSTEM = saved
    if result.exit_code != 0:
        raise RuntimeError(f"lpvtool {' '.join(args)} --help exited {result.exit_code}")
    lines = [line.rstrip() for line in result.stdout.splitlines()]
    while lines and not lines[0]:
        lines.pop(0)
    while lines and not lines[-1]:
        lines.pop()
    return "\n".join(lines)


def commands() -> list[str]:
    """The registered command names, in the order ``lpvtool --help`` lists them."""
    import typer

    from lpvtool.cli import app

    return list(typer.main.get_group(app).commands)


def render() -> str:
    """The whole of docs/cli.md."""
    parts = [HEADER, "## `lpvtool`\n", "```text\n" + _help([]) + "\n```\n"]
    for name in commands():
        parts.append(f"## `lpvtool {name}`\n")
        parts.append("```text\n" + _help([name]) + "\n```\n")
    return "\n".join(parts)


def main(argv: list[str]) -> int:
    """Write docs/cli.md, or with ``--check`` say whether it is up to date."""
    text = render()
    if "--check" in argv:
        current = TARGET.read_text(encoding="utf-8") if TARGET.exists() else ""
        if current != text:
            print("docs/cli.md is out of date: run `make docs`", file=sys.stderr)
            return 1
        return 0
    TARGET.write_text(text, encoding="utf-8")
    print(f"wrote {TARGET.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    raise SystemExit(main(sys.argv[1:]))
