"""The working precision of arb arithmetic (python-flint), without importing numpy or flint.

The CLI sets it around every command body, before a spec is read: a structural spec
error must come before numpy and the solvers are imported (tests/cli/test_startup.py),
and a spec refused before any work (an over-limit one) need not import flint either.
So when flint is not imported yet, :func:`working_precision` sets the precision as
flint is imported (an import hook on ``flint`` alone, removed when the block ends),
and restores flint's own setting when the block ends, as ``flint.ctx.workprec`` does.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["PREC", "working_precision"]

#: Bits of the arb balls of the verification (the precision of the intervals they replaced).
PREC = 170


@contextmanager
def working_precision() -> Iterator[None]:
    """Run arb arithmetic at :data:`PREC` bits at least (flint's setting restored after)."""
    if "flint" in sys.modules:
        import flint

        with flint.ctx.workprec(max(PREC, flint.ctx.prec)):
            yield
        return
    _HOOK.depth += 1
    if _HOOK.depth == 1:
        sys.meta_path.insert(0, _HOOK)
    try:
        yield
    finally:
        _HOOK.depth -= 1
        if _HOOK.depth == 0:  # the outermost deferred block: flint's own setting back
            if _HOOK in sys.meta_path:
                sys.meta_path.remove(_HOOK)
            if _HOOK.previous is not None and "flint" in sys.modules:
                sys.modules["flint"].ctx.prec = _HOOK.previous
            _HOOK.previous = None


class _OnImport:
    """A meta-path finder for ``flint`` alone: its loader sets the precision after loading.

    ``depth`` counts the :func:`working_precision` blocks entered before flint was
    imported; ``previous`` is flint's own precision, to restore when the last one ends.
    """

    def __init__(self) -> None:
        self.depth = 0
        self.previous: int | None = None

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> Any:
        if name != "flint":
            return None
        import importlib.util

        sys.meta_path.remove(self)  # the real finders find flint; this hook is done
        spec = importlib.util.find_spec("flint")
        if spec is None or spec.loader is None:
            return spec
        inner = spec.loader
        hook = self

        class _Loader:
            def create_module(self, spec: Any) -> Any:
                return inner.create_module(spec)

            def exec_module(self, module: Any) -> None:
                module.__spec__.loader = module.__loader__ = inner
                inner.exec_module(module)
                hook.previous = module.ctx.prec
                module.ctx.prec = max(PREC, module.ctx.prec)

        spec.loader = _Loader()  # type: ignore[assignment]  # a Loader by protocol
        return spec


_HOOK = _OnImport()
