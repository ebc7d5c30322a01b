"""Reading a spec file and composing its YAML: bytes, text, node tree, and positions.

The YAML text is composed with PyYAML's *safe* machinery (``yaml.compose`` with
``yaml.SafeLoader``, or libyaml's ``CSafeLoader`` where that gives the same tree), so
that every value keeps its line and column. This module
turns PyYAML's own errors into located :class:`~lpvtool.errors.SpecError` and holds
the small text helpers that every section reader uses in its messages.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Literal

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from lpvtool.errors import SpecError

__all__ = [
    "TAG",
    "TOO_DEEP",
    "compose_yaml",
    "decode_spec",
    "describe",
    "inner_position",
    "join_path",
    "plural",
    "read_spec_bytes",
    "shape_text",
    "there_are",
    "yaml_error",
]

#: The prefix of PyYAML's standard tags (``tag:yaml.org,2002:str``, ...).
TAG = "tag:yaml.org,2002:"

TOO_DEEP = "invalid YAML: the lists and mappings are nested too deeply to read"


def read_spec_bytes(path: str | Path) -> bytes:
    """The bytes of a spec file; a file that cannot be read is a located :class:`SpecError`."""
    file = str(path)
    try:
        return Path(path).read_bytes()
    except FileNotFoundError:
        raise SpecError("spec file not found; expected a YAML file here", file=file) from None
    except IsADirectoryError:
        raise SpecError("expected a YAML spec file, found a directory", file=file) from None
    except OSError as exc:
        raise SpecError(f"cannot read the spec file: {exc.strerror}", file=file) from None


def decode_spec(data: bytes, *, file: str) -> str:
    """A spec file's bytes as text: UTF-8, universal newlines (as ``read_text`` gives)."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError(
            f"the spec is not UTF-8 text ({exc.reason} at byte {exc.start})", file=file
        ) from None
    return text.replace("\r\n", "\n").replace("\r", "\n")


def compose_yaml(text: str, *, file: str) -> Node | None:
    """Compose YAML text into its node tree (None for an empty document), safely.

    Raises
    ------
    SpecError
        For malformed YAML, located where PyYAML found the problem.
    """
    fast = _compose_libyaml(text) if len(text) > LIBYAML_ABOVE else False
    if fast is not False:
        return fast
    try:
        return yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        raise yaml_error(exc, file) from None
    except yaml.YAMLError as exc:
        raise SpecError(f"invalid YAML: {exc}", file=file) from None
    except RecursionError:
        raise SpecError(TOO_DEEP, file=file) from None


#: libyaml composes only texts longer than this (characters): a spec of ordinary size is
#: read by PyYAML's Python composer, the reference, in milliseconds; libyaml is the
#: fast path for the large (machine-written) specs whose scanning dominated their refusal.
#: libyaml accepts a tab as a separator (``a:\t1``) where the Python composer refuses
#: it: above this size such a text is read (with the values written), below it refused.
LIBYAML_ABOVE = 16_000

#: Above this depth of nested lists and mappings the tree is composed again by PyYAML's
#: Python composer, which decides (by its recursion limit) what is nested too deeply.
_FAST_DEPTH = 64


def _compose_libyaml(text: str) -> Node | None | Literal[False]:
    """The same node tree as ``yaml.compose(text, Loader=yaml.SafeLoader)``, by libyaml.

    PyYAML's Python scanner takes most of the time of reading a large spec (0.3 s of CPU
    for a 47 KB, 120-state one; libyaml 0.03 s). libyaml's nodes differ from the Python
    composer's in two ways, both undone here: a plain scalar's style is ``''`` (Python:
    None), and a mark has no ``buffer`` (the text) or ``pointer`` (its index, which
    counts characters as the Python reader's does), which :func:`inner_position` reads.
    False — compose with the Python composer — without libyaml, for text with a
    character PyYAML's reader refuses (libyaml does not check) or a byte-order mark, for
    any error (so that every message is PyYAML's own) and for a tree nested deeper than
    :data:`_FAST_DEPTH`. An alias is the anchored node itself in both trees, visited once.
    """
    loader = getattr(yaml, "CSafeLoader", None)
    if loader is None or "\ufeff" in text or _NON_PRINTABLE.search(text):
        return False
    try:
        root = yaml.compose(text, Loader=loader)
    except (yaml.YAMLError, RecursionError, ValueError):
        return False
    if root is None:
        return None
    buffer = text + "\0"
    stack: list[tuple[Node, int]] = [(root, 0)]
    seen: set[int] = set()
    while stack:
        node, depth = stack.pop()
        if depth > _FAST_DEPTH:  # counted through aliases too: never below the text's depth
            return False
        if id(node) in seen:  # an alias: the anchored node itself, already done
            continue
        seen.add(id(node))
        for name in ("start_mark", "end_mark"):
            m = getattr(node, name)
            setattr(node, name, yaml.Mark(m.name, m.index, m.line, m.column, buffer, m.index))
        if isinstance(node, ScalarNode):
            if node.style == "":
                node.style = None
        elif isinstance(node, MappingNode):
            stack.extend((part, depth + 1) for pair in node.value for part in pair)
        elif isinstance(node, SequenceNode):
            stack.extend((item, depth + 1) for item in node.value)
    return root


#: The characters PyYAML's reader refuses in a text (``yaml.reader.Reader``).
_NON_PRINTABLE = yaml.reader.Reader.NON_PRINTABLE


def yaml_error(exc: yaml.MarkedYAMLError, file: str) -> SpecError:
    """PyYAML's error as a :class:`SpecError` at the mark where PyYAML found it.

    The message adds the likely cause where PyYAML's own words hide it: the line and
    column where an unclosed bracket or quote opened, and indentation for a block
    mapping or list that does not line up.
    """
    mark = exc.problem_mark or exc.context_mark
    problem = exc.problem or "malformed YAML"
    context = f" ({exc.context})" if exc.context else ""
    return SpecError(
        f"invalid YAML: {problem}{context}{_yaml_hint(exc)}",
        file=file,
        line=mark.line + 1 if mark else None,
        column=mark.column + 1 if mark else None,
    )


#: PyYAML's context → (what opened, what closes it) for collections and scalars that
#: run on until the error.
_OPENERS = {
    "while parsing a flow sequence": ("'['", "a ']' or a ','"),
    "while parsing a flow mapping": ("'{'", "a '}' or a ','"),
    "while scanning a quoted scalar": ("quote", "the closing quote"),
}


def _yaml_hint(exc: yaml.MarkedYAMLError) -> str:
    """'; the '[' opened at line 3, column 6 is not closed ...', or the indentation hint."""
    problem = exc.problem or ""
    opened = exc.context_mark
    if exc.context in _OPENERS and opened is not None:
        what, closer = _OPENERS[exc.context]
        return (
            f"; the {what} opened at line {opened.line + 1}, column {opened.column + 1} is "
            f"not closed ({closer} is missing)"
        )
    if "'\\t'" in problem or "\t" in problem:
        return "; YAML indents with spaces only: replace the tab by spaces"
    block = (exc.context or "").startswith("while parsing a block")
    if (
        block
        or "mapping values are not allowed" in problem
        or exc.context == ("while scanning a simple key")
    ):
        found = exc.problem_mark
        where = ""
        if block and opened is not None and found is not None:
            kind = (exc.context or "").split()[-1]  # mapping or sequence
            where = (
                f": line {found.line + 1} starts in column {found.column + 1}, but the "
                f"{kind} begun at line {opened.line + 1} has its items in "
                f"column {opened.column + 1}"
            )
        return (
            f"; the indentation is the likely cause{where} (the keys of one mapping, and the "
            "'-' items of one list, start in the same column; a nested value starts further "
            "right than its key)"
        )
    return ""


def describe(node: Node) -> str:
    """Say what a YAML node is, for 'found ...' in messages."""
    if isinstance(node, MappingNode):
        return "a mapping"
    if isinstance(node, SequenceNode):
        return "a list"
    tag = node.tag[len(TAG) :] if node.tag.startswith(TAG) else node.tag
    value = str(node.value)
    if tag == "null":
        return "an empty value (null)"
    if tag == "str":
        return f"the string {value!r}"
    if tag == "bool":
        return f"the boolean {value}"
    if tag in ("int", "float"):
        return f"the number {value}"
    return f"a {tag} value {value!r}"


def plural(k: int, noun: str, plural: str | None = None) -> str:
    """'1 row', '2 rows', '3 entries' (with the irregular ``plural``)."""
    return f"{k} {noun}" if k == 1 else f"{k} {plural or noun + 's'}"


def there_are(k: int, noun: str, names: Sequence[str]) -> str:
    """'there are 2 states (v_c, i_L)'."""
    return f"there {'is' if k == 1 else 'are'} {plural(k, noun)} ({', '.join(names)})"


def shape_text(rows: int, cols: int) -> str:
    """'2×3'."""
    return f"{rows}×{cols}"


def join_path(path: str, key: str) -> str:
    """The key path of ``key`` under ``path`` (``key`` itself at the top level)."""
    return f"{path}.{key}" if path else key


def inner_position(node: ScalarNode, column: int) -> tuple[int, int]:
    """Best-effort (line, column) in the YAML file of character ``column`` of a scalar.

    Exact for one-line plain scalars, and for quoted ones without escapes; the
    scalar's start otherwise.
    """
    start, end = node.start_mark, node.end_mark
    line, col = start.line + 1, start.column + 1
    if start.line != end.line:
        return line, col
    if node.style is None:
        return line, col + column - 1
    if node.style in ("'", '"') and start.buffer is not None:
        raw = start.buffer[start.pointer : end.pointer]
        if raw == f"{node.style}{node.value}{node.style}":
            return line, col + column
    return line, col
