"""Project defaults and spec discovery, found by walking up to the repository root.

Like ruff and pytest, lpvtool looks from the current folder upwards, and stops at the
repository root: the first folder holding ``.git`` or ``pyproject.toml``. Without one,
only the current folder is searched.

Defaults come from ``lpvtool.toml`` (top-level keys) or from the ``[tool.lpvtool]``
table of ``pyproject.toml``, whichever is nearer (``lpvtool.toml`` first in the same
folder). Keys: ``solver`` (a name), ``grid`` (points per axis, ≥ 0) and ``exclude``
(globs for ``batch``). Precedence: a flag on the command line, then the config file,
then the built-in default.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lpvtool.errors import UsageError

__all__ = ["Config", "find_spec", "load_config", "repository_root", "search_folders"]

_KEYS = ("solver", "grid", "exclude")


@dataclass(frozen=True)
class Config:
    """Defaults from a project file; None where the file does not set them.

    Parameters
    ----------
    solver
        The default ``--solver``.
    grid
        The default ``--grid``.
    exclude
        Globs ``batch`` always skips (added to ``--exclude``).
    source
        The file they came from (None: no file).
    """

    solver: str | None = None
    grid: int | None = None
    exclude: tuple[str, ...] = field(default_factory=tuple)
    source: Path | None = None


def repository_root(start: Path) -> Path | None:
    """The nearest folder at or above ``start`` that holds ``.git`` or ``pyproject.toml``."""
    for folder in (start, *start.parents):
        if (folder / ".git").exists() or (folder / "pyproject.toml").is_file():
            return folder
    return None


def search_folders(start: Path | None = None) -> Iterator[Path]:
    """``start`` (default: the current folder), then its parents up to the repository root."""
    here = (start or Path.cwd()).resolve()
    root = repository_root(here)
    yield here
    if root is None:
        return
    for folder in here.parents:
        if not folder.is_relative_to(root):
            return
        yield folder


def find_spec(spec: Path | None, cwd: Path | None = None) -> Path:
    """The SPEC argument, else ``lpvtool.yaml`` or a folder's only ``*.yaml``, walking up.

    Raises
    ------
    UsageError
        No spec found up to the repository root, or several in the nearest folder
        that has any (they are listed).
    """
    if spec is not None:
        return spec
    searched = []
    for here in search_folders(cwd):
        searched.append(here)
        default = here / "lpvtool.yaml"
        if default.is_file():
            return _shown(default, cwd)
        found = sorted(p for p in here.iterdir() if p.suffix in (".yaml", ".yml") and p.is_file())
        if len(found) == 1:
            return _shown(found[0], cwd)
        if found:
            names = "\n  ".join(str(_shown(p, cwd)) for p in found)
            raise UsageError(
                f"no SPEC given and {len(found)} specs in {here}; choose one:\n  {names}"
            )
    where = str(searched[0]) if len(searched) == 1 else f"{searched[0]} up to {searched[-1]}"
    raise UsageError(
        f"no SPEC given and no lpvtool.yaml or *.yaml in {where}; "
        "pass a spec file, e.g. `lpvtool check specs/buck.yaml`"
    )


def _shown(path: Path, cwd: Path | None) -> Path:
    """``path`` relative to the current folder when it is below it (shorter messages)."""
    here = (cwd or Path.cwd()).resolve()
    try:
        return path.relative_to(here)
    except ValueError:
        return path


def _table(path: Path) -> dict[str, Any] | None:
    """The lpvtool settings of one file, or None when it has none."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise UsageError(f"{path}: cannot read the lpvtool settings: {exc}") from exc
    if path.name == "pyproject.toml":
        tool = data.get("tool", {})
        table = tool.get("lpvtool") if isinstance(tool, dict) else None
        return table if isinstance(table, dict) else None
    return data


def load_config(start: Path | None = None) -> Config:
    """The nearest ``lpvtool.toml`` or ``[tool.lpvtool]``, validated; empty when none.

    Raises
    ------
    UsageError
        An unknown key, or a value of the wrong kind, naming the file.
    """
    for folder in search_folders(start):
        for name in ("lpvtool.toml", "pyproject.toml"):
            path = folder / name
            if not path.is_file():
                continue
            table = _table(path)
            if table is not None:
                return _validated(table, path)
    return Config()


def _validated(table: dict[str, Any], path: Path) -> Config:
    unknown = sorted(set(table) - set(_KEYS))
    if unknown:
        raise UsageError(
            f"{path}: unknown lpvtool setting {', '.join(unknown)} (known: {', '.join(_KEYS)})"
        )
    solver, grid, exclude = table.get("solver"), table.get("grid"), table.get("exclude", [])
    if solver is not None and not isinstance(solver, str):
        raise UsageError(f"{path}: solver must be a solver name, found {solver!r}")
    if grid is not None and (isinstance(grid, bool) or not isinstance(grid, int) or grid < 0):
        raise UsageError(f"{path}: grid must be a whole number ≥ 0, found {grid!r}")
    if isinstance(exclude, str):
        exclude = [exclude]
    if not (isinstance(exclude, list) and all(isinstance(g, str) for g in exclude)):
        raise UsageError(f"{path}: exclude must be a list of globs, found {exclude!r}")
    return Config(solver=solver, grid=grid, exclude=tuple(exclude), source=path)
