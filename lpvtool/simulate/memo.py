"""What a simulation compiles from a model, kept for the model's lifetime.

The plant's A(θ), B(θ) functions and the denominators of its entries depend on the
model only, not on the scenario or the scheduling mode; compiling them once per model
(rather than per scenario and per run) takes their cost out of every run after the
first. Entries are dropped when the model is garbage-collected.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable, Hashable
from typing import Any, TypeVar

__all__ = ["per_model"]

T = TypeVar("T")

_STORE: dict[int, dict[Hashable, Any]] = {}


def per_model(model: object, key: Hashable, build: Callable[[], T]) -> T:
    """``build()`` for this model and key, computed on the first call only."""
    ident = id(model)
    store = _STORE.get(ident)
    if store is None:
        store = _STORE[ident] = {}
        weakref.finalize(model, _STORE.pop, ident, None)
    if key not in store:
        store[key] = build()
    return store[key]
