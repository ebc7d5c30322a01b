"""The documentation against the code: spec keys, the CLI reference, links, the README's size.

Each check fails with what to do: name the key in docs/spec.md, run ``make docs``, fix the
link. The shell examples are run by tests/cli/test_docs_examples.py.
"""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path
from typing import Any

from cli_helpers import run

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)")


def _schema_keys(node: Any, found: set[str]) -> set[str]:
    """Every property name the JSON Schema defines, at any depth."""
    if isinstance(node, dict):
        for key, value in node.get("properties", {}).items():
            found.add(key)
            _schema_keys(value, found)
        for key, value in node.items():
            if key != "properties":
                _schema_keys(value, found)
    elif isinstance(node, list):
        for value in node:
            _schema_keys(value, found)
    return found


def _prose_and_code(text: str) -> tuple[list[str], list[str]]:
    """The lines outside fenced blocks, and the text of fenced blocks and code spans."""
    prose, code, fenced = [], [], False
    for line in text.splitlines():
        if line.strip().startswith("```"):
            fenced = not fenced
        elif fenced:
            code.append(line)
        else:
            prose.append(line)
            code.extend(re.findall(r"`([^`]+)`", line))
    return prose, code


def test_every_key_of_the_schema_is_named_in_the_spec_reference() -> None:
    result = run("schema")
    assert result.exit_code == 0, result.output
    keys = _schema_keys(json.loads(result.stdout), set())
    assert {"name", "parameters", "model", "design", "analysis", "region"} <= keys
    _, code = _prose_and_code((ROOT / "docs" / "spec.md").read_text(encoding="utf-8"))
    named = set(re.findall(r"[A-Za-z_][A-Za-z_0-9]*", " ".join(code)))
    missing = sorted(keys - named)
    assert not missing, f"docs/spec.md does not name these schema keys (in code): {missing}"


def test_the_cli_reference_is_up_to_date() -> None:
    spec = importlib.util.spec_from_file_location("gen_cli", ROOT / "docs" / "gen_cli.py")
    assert spec is not None and spec.loader is not None
    gen_cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen_cli)
    current = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    assert current == gen_cli.render(), "docs/cli.md is out of date: run `make docs`"
    for name in gen_cli.commands():
        assert f"## `lpvtool {name}`" in current


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    """The anchors of a page's headings (repeats get -1, -2, … as on GitHub)."""
    prose, _ = _prose_and_code(path.read_text(encoding="utf-8"))
    seen: dict[str, int] = {}
    found = set()
    for line in prose:
        heading = re.match(r"#{1,6} (.+)", line)
        if heading:
            base = slug(heading.group(1))
            count = seen.get(base, 0)
            seen[base] = count + 1
            found.add(base if count == 0 else f"{base}-{count}")
    return found


def test_every_relative_link_and_anchor_exists() -> None:
    broken = []
    for page in PAGES:
        prose, _ = _prose_and_code(page.read_text(encoding="utf-8"))
        for target in LINK.findall("\n".join(prose)):
            if re.match(r"[a-z]+:", target):  # http:, https:, mailto:
                continue
            file_part, _, anchor = target.partition("#")
            linked = (page.parent / file_part).resolve() if file_part else page
            where = f"{page.relative_to(ROOT)} → {target}"
            if not linked.exists():
                broken.append(f"{where}: no such file")
            elif anchor and (linked.suffix != ".md" or anchor not in anchors(linked)):
                broken.append(f"{where}: no such heading")
    assert not broken, "\n".join(broken)


def test_the_anchor_rule_matches_github() -> None:
    assert slug("Fictitious parameters (Remark 2.1.1)") == "fictitious-parameters-remark-211"
    assert slug("Grid validation and frozen θ") == "grid-validation-and-frozen-θ"
    assert (
        slug("The Bernstein relaxation (`--conditions bernstein`, `--elevate k`)")
        == "the-bernstein-relaxation---conditions-bernstein---elevate-k"
    )


def test_the_readme_is_short_and_opens_with_the_two_commands() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    lines = text.splitlines()
    assert len(lines) <= 300, f"README.md has {len(lines)} lines; move detail to docs/"
    assert lines[0] == "# lpvtool"
    opening = "\n".join(lines[1:6])
    assert "```sh\nmake demo" in opening and "make test" in opening
    for section in ("## Architecture", "## Development", "**Dependencies.**"):
        assert section in text
    assert "Repeats that stay" not in text  # docs/architecture.md keeps them
    assert "(docs/README.md)" in text
