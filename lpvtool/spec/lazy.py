"""Read-only mappings and sequences built on first use: the spec's sympy views (issue 22).

When the exact layer (python-flint) holds every value of a spec, the loader reads the
spec without sympy; the sympy forms that some commands still use (``Spec.matrices``,
an ``LPVModel``'s symbols) are then built only when first asked for, by the loader's
sympy reading of the same text. A command that never asks (``check`` on a spec whose
entries the exact layer holds) never imports sympy.

The keys (and, for matrices, the shapes) are known up front, so iterating, ``len``,
``in`` and a shape cost nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

__all__ = ["LazyMapping", "LazyMatrices", "LazySymbols", "NotExact", "shape_of"]


class NotExact(Exception):
    """A value beyond the exact layer (no longer raised by the loader, which holds every value)."""


class LazyMapping(Mapping[str, Any]):
    """A mapping with known keys whose values are built, all at once, on first access."""

    def __init__(self, keys: Sequence[str], build: Callable[[], Mapping[str, Any]]) -> None:
        self._keys = tuple(keys)
        self._build: Callable[[], Mapping[str, Any]] | None = build
        self._values: dict[str, Any] | None = None
        #: The exact values (Fractions) of a view of the constants, when the loader has them.
        self.exact: dict[str, Any] | None = None

    @property
    def built(self) -> bool:
        """Whether the values have been built."""
        return self._values is not None

    def _data(self) -> dict[str, Any]:
        if self._values is None:
            assert self._build is not None
            values = dict(self._build())
            self._values = {k: values[k] for k in self._keys}
            self._build = None
        return self._values

    def __getitem__(self, key: str) -> Any:
        if key not in self._keys:
            raise KeyError(key)
        return self._data()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._keys)

    def __len__(self) -> int:
        return len(self._keys)

    def __contains__(self, key: object) -> bool:
        return key in self._keys

    def __reduce__(self) -> tuple[Any, ...]:
        return (dict, (dict(self._data()),))  # pickled as what it stands for (built)

    def __repr__(self) -> str:
        state = "built" if self.built else "not built"
        return f"{type(self).__name__}({list(self._keys)}, {state})"


class LazyMatrices(LazyMapping):
    """A :class:`LazyMapping` of matrices whose shapes are known before they are built."""

    def __init__(
        self, shapes: Mapping[str, tuple[int, int]], build: Callable[[], Mapping[str, Any]]
    ) -> None:
        super().__init__(tuple(shapes), build)
        self.shapes = dict(shapes)


def shape_of(matrices: Mapping[str, Any], name: str) -> tuple[int, int]:
    """The shape of ``matrices[name]``, without building a lazy mapping."""
    if isinstance(matrices, LazyMatrices):
        return matrices.shapes[name]
    rows, cols = matrices[name].shape
    return int(rows), int(cols)


class LazySymbols(Sequence[Any]):
    """The parameters' sympy symbols (``Symbol(name, real=True)``), made on first access."""

    def __init__(self, names: Sequence[str]) -> None:
        self.names = tuple(names)
        self._symbols: tuple[Any, ...] | None = None

    def _data(self) -> tuple[Any, ...]:
        if self._symbols is None:
            import sympy

            self._symbols = tuple(sympy.Symbol(n, real=True) for n in self.names)
        return self._symbols

    def __getitem__(self, index: Any) -> Any:
        return self._data()[index]

    def __iter__(self) -> Iterator[Any]:
        return iter(self._data())

    def __len__(self) -> int:
        return len(self.names)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, LazySymbols):
            return self.names == other.names
        if isinstance(other, tuple):
            return self._data() == other
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self.names)

    def __reduce__(self) -> tuple[Any, ...]:
        return (tuple, (self._data(),))

    def __repr__(self) -> str:
        return f"LazySymbols({list(self.names)})"
