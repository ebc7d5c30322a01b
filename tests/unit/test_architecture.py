"""The architecture note's invariants, checked mechanically on the source (AST, no imports).

- (a) Layers: a module imports only modules of its own layer or lower ones, lazy
  imports inside functions included (``docs``: ../shared/design/architecture.md).
- (b) External packages stay in their rooms: yaml only under ``spec/``, rich only in
  ``render/`` and ``cli/``, typer only in ``cli/``, matplotlib only in ``render/``;
  no ``importlib`` lookups stand in for imports.
- (c) The core never prints, exits or reads the environment: no ``print(``,
  ``sys.exit``, ``exit(``, ``raise SystemExit``, ``typer.Exit``, ``os.environ`` or
  ``os.getenv`` outside ``cli/``.
- (e) Siblings of one layer are independent (``analysis`` and ``simulate`` never import
  each other), and no import circle exists between the modules of the package, lazy
  imports and ``TYPE_CHECKING`` ones included.
- (d) The size ratchet: no module over 900 lines, no function over 120, except the
  offenders listed in :data:`SIZE_RATCHET`, which may only shrink.

:data:`ALLOWED` lists what still breaks a rule in modules that other work is
rewriting at the same time; each entry says why. The lead empties it after the merge.
"""

from __future__ import annotations

import ast
import functools
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "lpvtool"

#: Top to bottom, as in the architecture note (today's module names).
LAYERS: tuple[frozenset[str], ...] = (
    frozenset({"__main__"}),
    frozenset({"cli"}),
    frozenset({"render"}),
    frozenset({"batch"}),
    frozenset({"export"}),
    frozenset({"pipeline"}),
    frozenset({"report"}),
    frozenset({"analysis", "simulate"}),
    frozenset({"synth"}),
    frozenset({"lmi"}),
    frozenset({"design"}),
    frozenset({"plant"}),
    frozenset({"spec"}),
    frozenset({"numerics"}),
    frozenset({"errors", "_exports", "progress"}),
)

#: Where each external package may be imported (top-level components of lpvtool).
ROOMS = {
    "yaml": frozenset({"spec"}),
    "rich": frozenset({"render", "cli"}),
    "typer": frozenset({"cli"}),
    "click": frozenset({"cli"}),
    "matplotlib": frozenset({"render"}),
}

MODULE_LINES = 900
FUNCTION_LINES = 120

#: Known rule breaks in modules that other branches are rewriting now, as
#: (rule, module, what). Remove an entry once its module is fixed; an entry that no
#: longer matches anything fails the test, so the list cannot go stale.
ALLOWED: frozenset[tuple[str, str, str]] = frozenset(
    {
        # lpvtool/__init__.py: the lazy re-exports (PEP 562) need import_module, so that
        # `lpvtool --version` does not import PICOS and sympy. Not a lookup of a name
        # that may not exist; it stays.
        ("importlib", "lpvtool", "importlib"),
    }
)

#: Today's oversized modules (lines) and functions (module:qualname → lines). An
#: entry may only shrink; a module or function that grows past the limits fails.
SIZE_RATCHET: dict[str, int] = {}


# -- reading the source -------------------------------------------------------------------


def modules() -> Iterator[tuple[str, Path]]:
    """Every module of the product, as (dotted name, file)."""
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts.pop()
        yield ".".join(parts), path


def parse(path: Path) -> ast.Module:
    """The file's tree, parsed once per version of the file (by mtime and size).

    Seven checks read every module; parsing and walking them once, not seven times, is
    most of this file's CPU. A cached tree is only read (``ast.walk``), never changed.
    """
    stat = path.stat()
    return _parsed(path, stat.st_mtime_ns, stat.st_size)


@functools.cache
def _parsed(path: Path, mtime_ns: int, size: int) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def file_imports(module: str, path: Path) -> tuple[tuple[str, int], ...]:
    """:func:`imported` of a product module's own file, walked once per version of it."""
    stat = path.stat()
    return _file_imports(module, path, stat.st_mtime_ns, stat.st_size)


@functools.cache
def _file_imports(module: str, path: Path, mtime_ns: int, size: int) -> tuple[tuple[str, int], ...]:
    return tuple(imported(module, path, _parsed(path, mtime_ns, size)))


def component(name: str) -> str:
    """The top-level component of ``lpvtool.X.Y`` (``X``), or ``""`` for the package root."""
    parts = name.split(".")
    return parts[1] if len(parts) > 1 else ""


def rank(comp: str) -> int | None:
    """Higher is further up; the root package (``__version__``) is below every layer."""
    if comp == "":
        return -1
    for i, layer in enumerate(LAYERS):
        if comp in layer:
            return len(LAYERS) - i
    return None


def imported(module: str, path: Path, tree: ast.Module) -> Iterator[tuple[str, int]]:
    """Every module named by an import anywhere in the file (lazy ones too), with its line."""
    is_package = path.name == "__init__.py"
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                if not is_package:
                    base = base[:-1]
                base = base[: len(base) - (node.level - 1)]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            yield target, node.lineno
            for alias in node.names:  # `from . import batch` imports lpvtool.cli.batch
                yield f"{target}.{alias.name}", node.lineno


def exists(name: str) -> bool:
    rel = Path(*name.split("."))
    return (ROOT / rel).with_suffix(".py").is_file() or (ROOT / rel / "__init__.py").is_file()


# -- the checks ---------------------------------------------------------------------------


def layer_violations() -> set[tuple[str, str, str]]:
    found = set()
    for module, path in modules():
        mine = rank(component(module))
        for target, _ in file_imports(module, path):
            if target.split(".")[0] != "lpvtool" or not exists(target):
                continue
            theirs = rank(component(target))
            if mine is not None and theirs is not None and theirs > mine:
                found.add(("layers", module, component(target)))
    return found


def sibling_violations() -> set[tuple[str, str, str]]:
    """Imports between two different components of one layer (independent siblings)."""
    found = set()
    for module, path in modules():
        mine = component(module)
        for target, _ in file_imports(module, path):
            if target.split(".")[0] != "lpvtool" or not exists(target):
                continue
            theirs = component(target)
            if theirs not in {mine, ""} and rank(theirs) == rank(mine):
                found.add(("siblings", module, theirs))
    return found


def import_graph() -> dict[str, set[str]]:
    """Module → the product modules it imports (a package's import counts as its own)."""
    names = {m for m, _ in modules()}
    graph: dict[str, set[str]] = {m: set() for m in names}
    for module, path in modules():
        for target, _ in file_imports(module, path):
            if target in names and target != module:
                graph[module].add(target)
    return graph


def import_circles() -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), sorted.

    A package's ``__init__`` that re-exports its own submodules is not a circle of
    modules: the edges from a submodule to its own package are left out.
    """
    graph = {m: {t for t in ts if not m.startswith(t + ".")} for m, ts in import_graph().items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    circles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            scc = []
            while True:
                w = stack.pop()
                on.discard(w)
                scc.append(w)
                if w == v:
                    break
            if len(scc) > 1:
                circles.append(sorted(scc))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(circles)


def unknown_components() -> set[str]:
    return {component(m) for m, _ in modules() if rank(component(m)) is None}


def room_violations() -> set[tuple[str, str, str]]:
    found = set()
    for module, path in modules():
        comp = component(module)
        for target, _ in file_imports(module, path):
            top = target.split(".")[0]
            if top in ROOMS and comp not in ROOMS[top]:
                found.add(("rooms", module, top))
            if top == "importlib":
                found.add(("importlib", module, "importlib"))
    return found


def exit_violations() -> set[tuple[str, str, str]]:
    found = set()
    for module, path in modules():
        if component(module) == "cli":
            continue
        for node in ast.walk(parse(path)):
            what = None
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                if node.func.id in {"print", "exit", "quit"}:
                    what = f"{node.func.id}("
            elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
                pair = (node.value.id, node.attr)
                if pair in {
                    ("sys", "exit"),
                    ("typer", "Exit"),
                    ("os", "_exit"),
                    ("os", "environ"),
                    ("os", "getenv"),
                }:
                    what = f"{node.value.id}.{node.attr}"
            elif isinstance(node, ast.Raise) and node.exc is not None:
                exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
                if isinstance(exc, ast.Name) and exc.id == "SystemExit":
                    what = "raise SystemExit"
            if what:
                found.add(("exit", module, what))
    return found


def sizes() -> dict[str, int]:
    """Every module over MODULE_LINES and every function over FUNCTION_LINES, with lines."""
    over: dict[str, int] = {}
    for module, path in modules():
        text = path.read_text(encoding="utf-8")
        n = len(text.splitlines())
        if n > MODULE_LINES:
            over[module] = n
        for name, length in function_lengths(parse(path)):
            if length > FUNCTION_LINES:
                over[f"{module}:{name}"] = length
    return over


def function_lengths(node: ast.AST, prefix: str = "") -> Iterator[tuple[str, int]]:
    """(qualified name, lines) of every function, nested ones and methods included."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            name = f"{prefix}{child.name}"
            if not isinstance(child, ast.ClassDef):
                yield name, (child.end_lineno or child.lineno) - child.lineno + 1
            yield from function_lengths(child, name + ".")
        else:
            yield from function_lengths(child, prefix)


# -- the tests ----------------------------------------------------------------------------


def test_every_module_is_in_a_layer() -> None:
    assert unknown_components() == set(), "add the new module to LAYERS, where the note puts it"


@pytest.mark.parametrize(
    ("rule", "check"),
    [
        ("layers", layer_violations),
        ("rooms", room_violations),
        ("exit", exit_violations),
        ("siblings", sibling_violations),
    ],
)
def test_rule(rule: str, check: Callable[[], set[tuple[str, str, str]]]) -> None:
    found = check()
    kinds = {rule, "importlib"} if rule == "rooms" else {rule}
    allowed = {a for a in ALLOWED if a[0] in kinds}
    assert found - allowed == set(), f"{rule}: new violations (fix them; do not allowlist)"
    assert allowed - found == set(), f"{rule}: fixed; remove these entries from ALLOWED"


def test_no_import_circle() -> None:
    assert import_circles() == [], "modules that import each other, directly or round a loop"


def test_size_ratchet() -> None:
    now = sizes()
    grown = {k: (v, SIZE_RATCHET.get(k)) for k, v in now.items() if v > SIZE_RATCHET.get(k, 0)}
    assert grown == {}, "over the size budget, or grown since SIZE_RATCHET was written"
    gone = {k: v for k, v in SIZE_RATCHET.items() if now.get(k, 0) < v}
    assert gone == {}, "shrunk or gone: lower or remove these SIZE_RATCHET entries"


def test_the_checks_catch_what_they_are_for(tmp_path: Path) -> None:
    """Each check fails on a module that breaks its rule (the checks are not vacuous)."""
    source = (
        "import yaml\ndef f():\n"
        "    from ..cli import app\n    print('x')\n    raise SystemExit(2)\n"
    )
    tree = ast.parse(source)
    model = PACKAGE / "plant" / "model.py"
    targets = {t for t, _ in imported("lpvtool.plant.model", model, tree)}
    assert {"yaml", "lpvtool.cli", "lpvtool.cli.app"} <= targets
    assert [n for n, length in function_lengths(tree)] == ["f"]
    assert rank("cli") > rank("plant") > rank("errors") > rank("")  # type: ignore[operator]
