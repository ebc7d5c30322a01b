"""Lazy re-exports of a package's public names (PEP 562), written once for every package.

Each submodule's ``__all__`` is the one list of its public names; a package re-exports
the ``__all__`` of the submodules it names, importing them on first use, so that
importing the package itself imports none of them.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from types import ModuleType
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(
    package: str, submodules: Callable[[], Sequence[ModuleType]]
) -> Callable[[str], Any]:
    """A package's ``__getattr__``: the names of its submodules' ``__all__``, and ``__all__``.

    Parameters
    ----------
    package
        The package's ``__name__``, for the message of an unknown name.
    submodules
        Imports the submodules whose names the package re-exports and returns them.
        It imports them statically, by absolute name (``import lpvtool.batch.types``),
        so that the layer checks read those imports and no ``from . import`` asks the
        package for a name while it loads.

    Returns
    -------
    callable
        The module-level ``__getattr__`` of the package.
    """

    @functools.cache
    def public() -> dict[str, ModuleType]:
        return {name: module for module in submodules() for name in module.__all__}

    def __getattr__(name: str) -> Any:
        if name == "__all__":
            return sorted(public())
        if name in public():
            return getattr(public()[name], name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__
