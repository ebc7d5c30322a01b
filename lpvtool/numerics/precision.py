"""The working precision of arb arithmetic (python-flint), without importing numpy.

The CLI sets it around every command body, before a spec is read: a structural spec
error must come before numpy and the solvers are imported (tests/cli/test_startup.py).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["PREC", "working_precision"]

#: Bits of the arb balls of the verification (the precision of the intervals they replaced).
PREC = 170


@contextmanager
def working_precision() -> Iterator[None]:
    """Run arb arithmetic at :data:`PREC` bits at least (flint's setting restored after)."""
    import flint

    with flint.ctx.workprec(max(PREC, flint.ctx.prec)):
        yield
