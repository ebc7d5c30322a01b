"""The YAML of a spec composed by libyaml gives PyYAML's own node tree, or is not used.

:func:`lpvtool.spec.compose.compose_yaml` composes with libyaml (ten times faster on a
large spec) where it can: the tree must be the Python composer's, node for node, with
the same tags, values, styles and marks (line, column, index, and the text the marks
point into, which the messages' columns inside a quoted entry read).
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from lpvtool.spec.compose import _compose_libyaml, compose_yaml

ROOT = Path(__file__).resolve().parents[2]


def _signature(node: yaml.Node | None) -> list[tuple[object, ...]]:
    out: list[tuple[object, ...]] = []
    stack = [node] if node is not None else []
    seen: set[int] = set()
    while stack:
        n = stack.pop()
        if id(n) in seen:
            out.append(("alias",))
            continue
        seen.add(id(n))
        marks = tuple(
            (m.name, m.index, m.line, m.column, m.pointer, m.buffer)
            for m in (n.start_mark, n.end_mark)
        )
        value = n.value if isinstance(n.value, str) else None
        out.append((type(n).__name__, n.tag, value, getattr(n, "style", None), marks))
        if isinstance(n, yaml.MappingNode):
            stack.extend(part for pair in reversed(n.value) for part in reversed(pair))
        elif isinstance(n, yaml.SequenceNode):
            stack.extend(reversed(n.value))
    return out


_TEXTS = [
    "# θ ∈ [0, 1], é\nname: x\nmodel:\n  A: [[0, 1], [\"-1 - θ/2\", 'p*2']]\n",
    "a:\n  - 1\n  - {b: [2, 3], c: ~}\nd: |\n  two\n  lines\n",
    "",
    "# only a comment\n",
    "a: &x [1, {c: 2}]\nb: *x\n",  # an alias: the anchored node, shared
]
_SHIPPED = sorted((ROOT / "specs").glob("*.yaml")) + sorted((ROOT / "docs").rglob("*.yaml"))


@pytest.mark.parametrize("text", _TEXTS + [p.read_text(encoding="utf-8") for p in _SHIPPED])
def test_libyaml_gives_the_python_composers_tree(text: str) -> None:
    fast = _compose_libyaml(text)
    if yaml.__with_libyaml__:
        assert fast is not False
    if fast is not False:
        assert _signature(fast) == _signature(yaml.compose(text, Loader=yaml.SafeLoader))


@pytest.mark.parametrize(
    "text",
    [
        "a: " + "[" * 100 + "]" * 100 + "\n",  # deeper than the fast path goes
        "a: [1, 2\n",  # an error: PyYAML's message, not libyaml's
        "a: 'bell \x07'\n",  # a character PyYAML's reader refuses
    ],
)
def test_the_python_composer_decides_the_rest(text: str) -> None:
    assert _compose_libyaml(text) is False


def test_an_error_keeps_pyyamls_words() -> None:
    with pytest.raises(Exception) as fast:
        compose_yaml("a: [1, 2\n", file="x.yaml")
    with pytest.raises(yaml.MarkedYAMLError) as slow:
        yaml.compose("a: [1, 2\n", Loader=yaml.SafeLoader)
    assert str(slow.value.problem) in str(fast.value)
