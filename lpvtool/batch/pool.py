"""Run specs contained and in parallel: a process pool of our own, or a Dask cluster.

The local pool manages its worker processes itself, so that a spec that hangs
can be stopped and one that kills its worker is reported. This module never
prints and never decides an exit code; :mod:`lpvtool.cli.batch` does both.

A timeout counts from the moment a worker starts a spec (the worker says so),
so a slow start of a fresh worker is not charged to the spec; a worker that does
not even start a spec within :data:`START_GRACE` seconds beyond the timeout is
stopped as timed out.
"""

from __future__ import annotations

import os
import signal
import sys
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import replace
from multiprocessing import connection as mp_connection
from typing import Any, Literal

from lpvtool.batch.cache import SpecCache
from lpvtool.batch.job import execute, run_job
from lpvtool.batch.types import (
    BatchOptions,
    BatchResult,
    JobFunction,
    SpecFailure,
    SpecJob,
    SpecResult,
)
from lpvtool.errors import UsageError

__all__ = ["START_GRACE", "run_batch"]

#: Seconds a fresh worker may take to start a spec, on top of the timeout.
START_GRACE = 120.0

# Imported once by the forkserver so that every worker it forks starts warm.
_PRELOAD = (
    "lpvtool.batch",
    "lpvtool.spec",
    "lpvtool.plant.model",
    "lpvtool.design",
    "lpvtool.lmi.conic.solve",
    "lpvtool.lmi.conic.clarabel",
    "lpvtool.analysis",
    "lpvtool.report.build",
)

Task = tuple[int, SpecJob]
Done = Callable[[int, SpecResult], None]


# ---------------------------------------------------------------- local pool


def _worker_main(conn: Any) -> None:
    """Loop of one pooled worker: receive a task, say it started, send its result."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and stops us
    try:
        os.dup2(2, 1)  # stray prints go to stderr, never into the CLI's stdout
    except OSError:
        pass
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        index, job, options, function, cwd = task
        try:
            # Forked from the forkserver, a worker starts in the folder where that
            # server started; run in the batch's own folder, as `lpvtool check` would.
            os.chdir(cwd)
        except OSError:
            pass
        conn.send(("started", index, None))
        conn.send(("done", index, execute(function, job, options)))


def _context() -> Any:
    import multiprocessing as mp

    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        # The forkserver imports the heavy modules once; workers forked from it
        # start warm, and a worker replaced after a timeout costs no imports.
        ctx.set_forkserver_preload(list(_PRELOAD))
        return ctx
    return mp.get_context("spawn")


class _Slot:
    """One pooled worker process and the task it is running (internal bookkeeping)."""

    def __init__(self, ctx: Any) -> None:
        parent, child = ctx.Pipe()
        self.conn = parent
        self.process = ctx.Process(target=_worker_main, args=(child,), daemon=True)
        self.process.start()
        child.close()
        self.index: int | None = None
        self.sent = 0.0
        self.started: float | None = None

    def send(self, index: int, job: SpecJob, options: BatchOptions, function: JobFunction) -> None:
        self.index = index
        self.sent = time.monotonic()
        self.started = None
        self.conn.send((index, job, options, function, os.getcwd()))

    def deadline(self, timeout: float) -> float:
        """When the running task times out: from its start, or from sending plus a grace."""
        if self.started is not None:
            return self.started + timeout
        return self.sent + timeout + START_GRACE

    def receive(self) -> SpecResult | None:
        """The result once it is there; None if not yet, or if the pipe is closed."""
        try:
            while self.conn.poll():
                kind, _, result = self.conn.recv()
                if kind == "started":
                    self.started = time.monotonic()
                    continue
                return result
        except (EOFError, OSError):
            pass
        return None

    def stop(self) -> int | None:
        """Terminate, then kill, the process; return its exit code."""
        proc = self.process
        if proc.is_alive():
            proc.terminate()
            proc.join(2)
        if proc.is_alive():
            proc.kill()
        proc.join(5)
        self.conn.close()
        return proc.exitcode

    def close(self) -> None:
        """Ask an idle worker to exit, and make sure it does."""
        try:
            self.conn.send(None)
        except OSError:
            pass
        self.process.join(2)
        self.stop()


def _died_message(code: int | None) -> str:
    if code is None:
        return "worker died (its exit code is unknown); the worker was stopped"
    if code < 0:
        try:
            return f"worker died with exit code {code} ({signal.Signals(-code).name})"
        except ValueError:
            pass
    return f"worker died with exit code {code}"


def _timeout_message(timeout: float) -> str:
    return f"timed out after {timeout:g} s; the worker was stopped"


def _failed(job: SpecJob, failure: SpecFailure, seconds: float) -> SpecResult:
    return SpecResult(job.path, job.sha256, "error", error=failure, seconds=seconds)


def _run_local(
    tasks: Sequence[Task],
    options: BatchOptions,
    function: JobFunction,
    workers: int,
    done: Done,
) -> None:
    ctx = _context()
    pending = deque(tasks)
    by_index = dict(tasks)
    slots: list[_Slot] = []
    timeout = options.timeout
    try:
        while pending or any(s.index is not None for s in slots):
            idle = [s for s in slots if s.index is None]
            while pending:
                if idle:
                    slot = idle.pop()
                elif len(slots) < workers:
                    slot = _Slot(ctx)
                    slots.append(slot)
                else:
                    break
                i, job = pending.popleft()
                try:
                    slot.send(i, job, options, function)
                except OSError:
                    slot.index = i  # its death is noticed below
            busy = [s for s in slots if s.index is not None]
            wait_for = None
            if timeout is not None:
                now = time.monotonic()
                wait_for = max(0.0, min(s.deadline(timeout) for s in busy) - now)
            objects = [s.conn for s in busy] + [s.process.sentinel for s in busy]
            ready = set(mp_connection.wait(objects, timeout=wait_for))
            for slot in busy:
                index = slot.index
                assert index is not None
                job = by_index[index]
                if slot.conn in ready or slot.process.sentinel in ready:
                    result = slot.receive()
                    if result is not None:
                        slot.index = None
                        done(index, result)
                        continue
                    if slot.process.is_alive() and not slot.conn.closed:
                        if slot.conn in ready and slot.process.sentinel not in ready:
                            continue  # only the "started" message: still running
                    code = slot.stop()
                    slots.remove(slot)
                    elapsed = time.monotonic() - slot.sent
                    failure = SpecFailure("worker_died", _died_message(code))
                    done(index, _failed(job, failure, elapsed))
                elif timeout is not None and time.monotonic() >= slot.deadline(timeout):
                    slot.stop()
                    slots.remove(slot)
                    failure = SpecFailure("timeout", _timeout_message(timeout))
                    done(index, _failed(job, failure, timeout))
    finally:
        for slot in slots:
            if slot.index is None:
                slot.close()
            else:
                slot.stop()


# ---------------------------------------------------------------------- Dask


def _run_dask(
    tasks: Sequence[Task],
    options: BatchOptions,
    function: JobFunction,
    address: str,
    limit: int | None,
    done: Done,
) -> int:
    try:
        from distributed import Client
        from distributed import wait as dask_wait
    except ImportError:
        raise UsageError(
            "running on a Dask cluster needs Dask's distributed scheduler, the optional "
            "dask extra, which `make install` does not install: install it into the Python "
            f"that runs lpvtool with {sys.executable} -m pip install 'dask[distributed]>=2024.1' "
            "(from a checkout: make install-dask)",
            option="dask",
        ) from None
    try:
        # Connect timeout: Dask's distributed.comm.timeouts.connect (30 s by default).
        client = Client(address, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise UsageError(
            f"cannot connect to the Dask scheduler at {address}: {exc}", option="dask"
        ) from None
    try:
        if limit is None:
            limit = max(1, sum(client.nthreads().values()))
        pending = deque(tasks)
        by_index = dict(tasks)
        in_flight: dict[Any, tuple[int, float]] = {}
        timeout = options.timeout
        token = os.urandom(6).hex()
        while pending or in_flight:
            # At most `limit` tasks are submitted, so each one starts (nearly) at
            # once and a timeout counted from submission is close to one counted
            # from its start.
            while pending and len(in_flight) < limit:
                i, job = pending.popleft()
                future = client.submit(
                    execute, function, job, options, key=f"lpvtool-batch-{token}-{i}", pure=False
                )
                in_flight[future] = (i, time.monotonic())
            wait_for = None
            if timeout is not None:
                first = min(t for _, t in in_flight.values())
                wait_for = max(0.0, first + timeout - time.monotonic())
            try:
                with client.as_current():
                    finished = set(
                        dask_wait(
                            list(in_flight), timeout=wait_for, return_when="FIRST_COMPLETED"
                        ).done
                    )
            except TimeoutError:
                finished = set()
            now = time.monotonic()
            for future, (i, started) in list(in_flight.items()):
                job = by_index[i]
                if future in finished or future.done():
                    del in_flight[future]
                    done(i, _dask_result(future, job, now - started))
                elif timeout is not None and now - started >= timeout:
                    del in_flight[future]
                    future.cancel()
                    failure = SpecFailure(
                        "timeout",
                        f"timed out after {timeout:g} s; the Dask task was cancelled "
                        "(a task already running keeps its worker thread until it returns)",
                    )
                    done(i, _failed(job, failure, timeout))
        return limit
    finally:
        client.close()


def _dask_result(future: Any, job: SpecJob, elapsed: float) -> SpecResult:
    try:
        return future.result()
    except Exception as exc:  # infrastructure only: execute contains every spec error
        name = type(exc).__name__
        if name == "KilledWorker":
            failure = SpecFailure(
                "worker_died",
                f"worker died: the task killed every Dask worker that ran it ({exc})",
            )
        else:
            failure = SpecFailure("internal", f"Dask could not run the task: {name}: {exc}")
        return _failed(job, failure, elapsed)


# -------------------------------------------------------------------- batch


def run_batch(
    jobs: Sequence[SpecJob],
    options: BatchOptions,
    *,
    workers: int | None = None,
    dask: str | None = None,
    cache: SpecCache | None = None,
    on_result: Callable[[SpecResult], None] | None = None,
    job: JobFunction = run_job,
) -> BatchResult:
    """Run every spec; no spec can stop the others.

    Parameters
    ----------
    jobs
        The specs, e.g. ``read_jobs(find_specs(paths))``.
    options
        What runs for each spec, and the per-spec timeout.
    workers
        Worker processes of the local pool (default: the usable cores); with
        ``dask``, the most tasks in flight (default: the cluster's threads).
    dask
        A Dask scheduler address (``tcp://host:8786``); None runs locally.
    cache
        Where to look up and store results; None: no cache.
    on_result
        Called in this process with each result as it arrives (for progress).
    job
        What a worker runs for one spec: :func:`lpvtool.batch.run_job` (design,
        check and, with ``options.simulate``, simulate). Tests pass stand-ins
        that hang or kill their worker; it must be a module-level function.

    Returns
    -------
    BatchResult
        Results sorted by spec path; independent of ``workers`` and backend
        apart from times.

    Raises
    ------
    UsageError
        If ``workers`` < 1, or Dask is requested but missing or unreachable.

    Notes
    -----
    The local pool forks its workers from a multiprocessing forkserver (spawn
    where there is none), so, as with any multiprocessing code, a script that
    calls this must guard its entry point with ``if __name__ == "__main__":``.
    An exception raised in this process while it runs (``KeyboardInterrupt``, or
    one a signal handler raises) stops every worker before it propagates.
    """
    if workers is not None and workers < 1:
        raise UsageError(
            f"the number of workers must be at least 1, got {workers}", option="workers"
        )
    start = time.perf_counter()
    results: dict[int, SpecResult] = {}

    def done(index: int, result: SpecResult) -> None:
        if cache is not None and not result.cached:
            try:
                cache.store(jobs[index], options, result)
            except OSError as exc:
                note = f"cache entry not written: {exc}"
                result = replace(result, notes=(*result.notes, note))
        results[index] = result
        if on_result is not None:
            on_result(result)

    tasks: list[Task] = []
    for i, spec_job in enumerate(jobs):
        if spec_job.data is None:
            done(i, run_job(spec_job, options))  # a read error: nothing to run
            continue
        hit = cache.lookup(spec_job, options) if cache is not None else None
        if hit is not None:
            done(i, hit)
            continue
        tasks.append((i, spec_job))

    if dask is not None:
        used = _run_dask(tasks, options, job, dask, workers, done) if tasks else workers or 1
        backend: Literal["local", "dask"] = "dask"
    else:
        used = workers or _cpu_count()
        if tasks:
            _run_local(tasks, options, job, min(used, len(tasks)), done)
        backend = "local"
    ordered = tuple(sorted(results.values(), key=lambda r: r.spec))
    return BatchResult(ordered, time.perf_counter() - start, backend, used)


def _cpu_count() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)
