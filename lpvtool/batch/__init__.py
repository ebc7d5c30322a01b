"""Run ``design`` + ``check`` on folders of plant specs, contained, in parallel, cached.

The engine of ``lpvtool batch``, in one module per concern:

- :mod:`~lpvtool.batch.types`: options, one spec's job and result, the batch's result;
- :mod:`~lpvtool.batch.discover`: finding spec files, reading each one once;
- :mod:`~lpvtool.batch.job`: what a worker runs for one spec;
- :mod:`~lpvtool.batch.cache`: reports of unchanged specs, re-checked on every use;
- :mod:`~lpvtool.batch.pool`: the local process pool, Dask, and :func:`run_batch`;
- :mod:`~lpvtool.batch.junit`: the JUnit XML document and the JSON summary.

It never prints and never decides an exit code; :mod:`lpvtool.cli.batch` does both.

Outcomes of one spec: ``certified``, ``refuted``, ``conditions_infeasible``, ``inconclusive`` (the
verdict of ``check``), or ``error`` with a :class:`SpecFailure` whose kind is one
of :data:`lpvtool.errors.FailureKind`:

- ``bad_input``: a malformed spec, an impossible design, an unknown solver;
- ``solver_failure``: a solver could not be run;
- ``internal``: an unexpected exception, a bug;
- ``infeasible``: a ``method: synthesis`` spec whose synthesis is proven impossible;
- ``no_solution``: a ``method: synthesis`` spec whose synthesis LMIs found no gains;
- ``timeout``: the spec ran longer than the timeout and its worker was stopped;
- ``worker_died``: the worker process ended without a result (segfault,
  ``os._exit``, killed by the kernel for memory).
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING

from lpvtool._exports import lazy_exports

if TYPE_CHECKING:  # the names for type checkers; at run time each loads on first use
    from lpvtool.batch.cache import *  # noqa: F403
    from lpvtool.batch.discover import *  # noqa: F403
    from lpvtool.batch.job import *  # noqa: F403
    from lpvtool.batch.junit import *  # noqa: F403
    from lpvtool.batch.pool import *  # noqa: F403
    from lpvtool.batch.types import *  # noqa: F403


def _submodules() -> tuple[ModuleType, ...]:
    import lpvtool.batch.cache
    import lpvtool.batch.discover
    import lpvtool.batch.job
    import lpvtool.batch.junit
    import lpvtool.batch.pool
    import lpvtool.batch.types

    return (
        lpvtool.batch.cache,
        lpvtool.batch.discover,
        lpvtool.batch.job,
        lpvtool.batch.junit,
        lpvtool.batch.pool,
        lpvtool.batch.types,
    )


#: The ``__all__`` of each submodule, imported on first use (:mod:`lpvtool._exports`).
__getattr__ = lazy_exports(__name__, _submodules)
