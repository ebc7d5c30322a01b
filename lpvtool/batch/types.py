"""The batch's data: options, one spec's job and result, the whole batch's result.

Every outcome is one :data:`lpvtool.errors.Outcome`, every failure one
:data:`lpvtool.errors.FailureKind`; both are defined there, once.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, Literal

from lpvtool.errors import (
    SDP_SOLVERS,
    Classified,
    FailureKind,
    Outcome,
    UsageError,
    classify,
    require_positive,
)

__all__ = [
    "BATCH_VERSION",
    "NO_SCENARIOS",
    "BatchOptions",
    "BatchResult",
    "FailureKind",
    "JobFunction",
    "Outcome",
    "SpecFailure",
    "SpecJob",
    "SpecResult",
    "count_outcomes",
]

#: Bumped whenever a key of the JSON summary or of a cache entry changes meaning.
BATCH_VERSION = 1

NO_SCENARIOS = "no simulations: section; nothing to simulate"


@dataclass(frozen=True)
class BatchOptions:
    """What runs for every spec.

    Parameters
    ----------
    gamma
        The L2 bound γ to test, overriding each spec's ``analysis.gamma``
        (``lpvtool check --gamma``); None keeps the spec's own.
    solver
        The solver name, one of :data:`lpvtool.errors.SDP_SOLVERS` (``--solver``).
    grid
        Points per axis of the validation grid (``--grid``; 0 turns it off, else ≥ 2).
    scale
        Rescale states and time before solving (``--no-scale`` sets False).
    cover
        Cover non-multi-affine terms with fictitious parameters (``--cover``).
    simulate
        Also run the spec's scenarios (``lpvtool.simulate``; see :func:`run_spec`).
    timeout
        Seconds one spec may run before its worker is stopped; None: no limit.
    """

    gamma: float | None = None
    solver: str = "clarabel"
    grid: int = 11
    scale: bool = True
    cover: bool = False
    simulate: bool = False
    timeout: float | None = None

    def __post_init__(self) -> None:
        require_positive(self.gamma, what="the γ to test", option="gamma")
        if self.solver not in SDP_SOLVERS:
            raise UsageError(
                f"the solver must take semidefinite cones ({', '.join(SDP_SOLVERS)}), "
                f"got {self.solver!r}",
                option="solver",
            )
        if self.grid < 0 or self.grid == 1:  # refused here, not by every job's CheckOptions
            raise UsageError(
                f"the validation grid must have 0 (off) or ≥ 2 points per axis, got {self.grid}",
                option="grid",
            )
        require_positive(self.timeout, what="the timeout of one spec (seconds)", option="timeout")

    def result_fields(self) -> dict[str, Any]:
        """The options that can change a spec's result (the cache key's part).

        ``timeout`` is not among them: it decides whether a result arrives, not
        what it says, and only complete results are cached.
        """
        return {
            "gamma": self.gamma,
            "solver": self.solver,
            "grid": self.grid,
            "scale": self.scale,
            "cover": self.cover,
            "simulate": self.simulate,
        }


@dataclass(frozen=True)
class SpecJob:
    """One spec to run: its path as reported, its bytes and their sha256.

    ``read_error`` is set (and ``data`` is None) when the file could not be
    read; the batch then reports it without running anything.
    """

    path: str
    data: bytes | None
    sha256: str | None
    read_error: str | None = None


@dataclass(frozen=True)
class SpecFailure:
    """Why a spec has no (complete) result.

    Parameters
    ----------
    kind
        One of :data:`FailureKind` (see the module docstring).
    message
        The message ``lpvtool check`` would print, or what happened to the worker.
    detail
        A traceback, for internal errors only.
    """

    kind: FailureKind
    message: str
    detail: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"kind": self.kind, "message": self.message, "detail": self.detail}

    @classmethod
    def of(cls, exc: BaseException) -> SpecFailure:
        """The failure of an exception, as :func:`lpvtool.errors.classify` sorts it.

        The message is what ``lpvtool check`` prints for it (label included,
        except for bad input, whose message already says where).
        """
        c: Classified = classify(exc)
        message = c.message if c.kind == "bad_input" else f"{c.label} {c.message}"
        return cls(c.kind, message, c.detail)


@dataclass(frozen=True)
class SpecResult:
    """What one spec gave.

    Parameters
    ----------
    spec
        The spec's path, as given to ``lpvtool check`` (PATH joined with the
        path found under it).
    sha256
        The sha256 of the file's bytes (None when it could not be read).
    outcome
        The verdict of ``check``, or ``error`` (``refuted`` when a synthesis proved
        that no gain exists: ``error`` then holds the proof).
    report
        The report of ``lpvtool check SPEC --json``, or None when there is none.
    error
        Why the outcome is ``error`` (or the proof of a ``refuted`` synthesis); None
        otherwise.
    simulation
        The simulation report, with ``--simulate`` (see :func:`run_spec`).
    notes
        Remarks that are not errors ("cached: …", "simulation not available …").
    cached
        True when the result came from the cache and nothing ran.
    seconds
        Wall time in the worker (the timeout, for a timeout; 0 when cached).
    """

    spec: str
    sha256: str | None
    outcome: Outcome
    report: dict[str, Any] | None = None
    error: SpecFailure | None = None
    simulation: dict[str, Any] | None = None
    notes: tuple[str, ...] = ()
    cached: bool = False
    seconds: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form, as in the ``specs`` list of :func:`batch_summary`."""
        return {
            "spec": self.spec,
            "name": self.report.get("name") if self.report else None,
            "sha256": self.sha256,
            "outcome": self.outcome,
            "verdict": self.report.get("verdict") if self.report else None,
            "cached": self.cached,
            "seconds": round(self.seconds, 4),
            "notes": list(self.notes),
            "error": self.error.as_dict() if self.error else None,
            "report": self.report,
            "simulation": self.simulation,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SpecResult:
        """Inverse of :meth:`as_dict` (used by the cache)."""
        err = d.get("error")
        return cls(
            spec=d["spec"],
            sha256=d.get("sha256"),
            outcome=d["outcome"],
            report=d.get("report"),
            error=SpecFailure(err["kind"], err["message"], err.get("detail")) if err else None,
            simulation=d.get("simulation"),
            notes=tuple(d.get("notes", ())),
            cached=bool(d.get("cached", False)),
            seconds=float(d.get("seconds", 0.0)),
        )


@dataclass(frozen=True)
class BatchResult:
    """All results, sorted by spec path, and how they were obtained.

    Parameters
    ----------
    results
        One :class:`SpecResult` per spec, sorted by ``spec``.
    seconds
        Wall time of the whole batch.
    backend
        ``local`` (the process pool) or ``dask``.
    workers
        The number of worker processes (local) or of tasks in flight (Dask).
    """

    results: tuple[SpecResult, ...]
    seconds: float
    backend: Literal["local", "dask"] = "local"
    workers: int = 1
    counts: dict[str, int] = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "counts", count_outcomes(self.results))


def count_outcomes(results: Iterable[SpecResult]) -> dict[str, int]:
    """Count results by outcome, and the cached ones.

    Parameters
    ----------
    results
        Any results.

    Returns
    -------
    dict
        ``certified``, ``refuted``, ``conditions_infeasible``, ``inconclusive``, ``error``,
        ``cached``
        and ``total``.
    """
    counts = dict.fromkeys(
        ("certified", "refuted", "conditions_infeasible", "inconclusive", "error"), 0
    )
    cached = total = 0
    for r in results:
        counts[r.outcome] += 1
        cached += r.cached
        total += 1
    return {**counts, "cached": cached, "total": total}


#: What runs in a worker for one spec: :func:`lpvtool.batch.job.run_job`, or a
#: stand-in that a test passes to :func:`lpvtool.batch.run_batch` (one that hangs,
#: or kills its worker). It must be a module-level function, so that it pickles.
JobFunction = Callable[[SpecJob, BatchOptions], SpecResult]
