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
- ``infeasible``: a ``method: synthesis`` spec whose synthesis found no gains;
- ``timeout``: the spec ran longer than the timeout and its worker was stopped;
- ``worker_died``: the worker process ended without a result (segfault,
  ``os._exit``, killed by the kernel for memory).
"""

from __future__ import annotations

from .cache import CACHE_VERSION, SpecCache
from .discover import find_specs, read_jobs
from .job import run_job, run_spec
from .junit import batch_summary, junit_xml
from .pool import run_batch
from .types import (
    BATCH_VERSION,
    NO_SCENARIOS,
    BatchOptions,
    BatchResult,
    FailureKind,
    JobFunction,
    Outcome,
    SpecFailure,
    SpecJob,
    SpecResult,
    count_outcomes,
)

__all__ = [
    "BATCH_VERSION",
    "CACHE_VERSION",
    "NO_SCENARIOS",
    "BatchOptions",
    "BatchResult",
    "FailureKind",
    "JobFunction",
    "Outcome",
    "SpecCache",
    "SpecFailure",
    "SpecJob",
    "SpecResult",
    "batch_summary",
    "count_outcomes",
    "find_specs",
    "junit_xml",
    "read_jobs",
    "run_batch",
    "run_job",
    "run_spec",
]
