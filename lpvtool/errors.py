"""Errors raised by the lpvtool core.

Every message says what was expected, what was found and, where it helps, what
to try. :func:`classify` sorts any exception into a :data:`FailureKind`, once, for
both the CLI (which maps kinds to exit codes) and ``lpvtool batch`` (which
reports them per spec). :data:`Outcome` is the one vocabulary of what a run gave.
"""

from __future__ import annotations

import math
import traceback
from dataclasses import dataclass
from typing import Literal

__all__ = [
    "Classified",
    "DesignError",
    "FailureKind",
    "LpvError",
    "ModelError",
    "Outcome",
    "SDP_SOLVERS",
    "SolverError",
    "SpecError",
    "SynthesisInfeasible",
    "UnsupportedDomain",
    "UsageError",
    "classify",
    "require_positive",
]

#: What one run of ``check`` gave: its verdict, or ``error`` (see :data:`FailureKind`).
Outcome = Literal["certified", "refuted", "conditions_infeasible", "inconclusive", "error"]

#: Why a run has no result: ``bad_input`` (a malformed spec, an impossible design,
#: an unknown solver, a file that cannot be read), ``solver_failure`` (a solver could
#: not be run), ``internal`` (an unexpected exception: a bug), ``infeasible`` (a
#: synthesis proved that no gain exists: an answer about the plant, exit 1 like
#: "refuted"), ``no_solution`` (the synthesis LMIs, sufficient conditions, found no
#: gains: that disproves nothing, exit 3),
#: ``timeout`` and ``worker_died`` (``lpvtool batch`` only: the run was stopped, or its
#: process died).
FailureKind = Literal[
    "bad_input",
    "solver_failure",
    "internal",
    "infeasible",
    "no_solution",
    "timeout",
    "worker_died",
]


class LpvError(Exception):
    """Base class of every error lpvtool raises on purpose."""


class UsageError(LpvError):
    """The options ask for something that cannot be done.

    Parameters
    ----------
    message
        What was expected and what was found, in the core's words (no flag names).
    option
        The option concerned (``gamma``, ``timeout``, ``grid``, ``workers``,
        ``dask``), so that the CLI can name its flag; None when there is none.
    """

    def __init__(self, message: str, *, option: str | None = None) -> None:
        self.option = option
        super().__init__(message)


class SpecError(LpvError):
    """A plant spec is malformed.

    Parameters
    ----------
    message
        What was expected and what was found.
    file
        The spec file, when known.
    path
        The key path inside the spec, e.g. ``model.A[1][0]``.
    line, column
        1-based position in the YAML text, when YAML gives it.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        path: str | None = None,
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.message = message
        self.file = file
        self.path = path
        self.line = line
        self.column = column
        super().__init__(self.format())

    def format(self) -> str:
        """Render as ``file:line:column: path: message``."""
        where = []
        if self.file:
            loc = self.file
            if self.line is not None:
                loc += f":{self.line}"
                if self.column is not None:
                    loc += f":{self.column}"
            where.append(loc)
        if self.path:
            where.append(self.path)
        prefix = ": ".join(where)
        return f"{prefix}: {self.message}" if prefix else self.message


class ModelError(LpvError):
    """The model cannot be built or evaluated (e.g. θ outside the box)."""


class UnsupportedDomain(ModelError):
    """A part of lpvtool that handles one time domain was handed a plant of another.

    The message names the part and the domain, e.g. ``the frozen H∞ norm handles
    continuous-time plants; this plant is discrete (Ts = 0.001 s)``.
    """


class DesignError(LpvError):
    """A vertex gain cannot be designed (uncontrollable vertex, failed CARE, ...)."""


class SolverError(LpvError):
    """A solver could not be run at all (missing, crashed)."""


class SynthesisInfeasible(DesignError):
    """A synthesis found no gains; the message says why (an answer, not a usage error).

    ``proven`` is True when the reason is a proof (an uncontrollable vertex mode outside
    the requested region), False when it is the solver's word or the end of a local search.
    """

    def __init__(self, message: str, *, proven: bool = False) -> None:
        self.proven = proven
        super().__init__(message)


@dataclass(frozen=True)
class Classified:
    """An exception sorted into a :data:`FailureKind`.

    Parameters
    ----------
    kind
        ``bad_input``, ``solver_failure`` or ``internal``.
    label
        How a person is told: ``error:``, ``solver failure:`` or ``internal error:``.
    message
        The exception's message (for internal errors: its type, message and
        "Nothing was certified.").
    detail
        The traceback, for internal errors only.
    """

    kind: FailureKind
    label: str
    message: str
    detail: str | None = None


def classify(exc: BaseException) -> Classified:
    """Sort an exception the way every command reports it; the one classification.

    Parameters
    ----------
    exc
        Any exception raised while running a command.

    Returns
    -------
    Classified
        ``solver_failure`` for :class:`SolverError`; ``infeasible`` for
        :class:`SynthesisInfeasible`; ``bad_input`` for every other
        :class:`LpvError` and for :class:`OSError`; ``internal`` (a bug, nothing
        certified) for anything else.
    """
    if isinstance(exc, SolverError):
        return Classified("solver_failure", "solver failure:", str(exc))
    if isinstance(exc, SynthesisInfeasible):
        if exc.proven:
            return Classified("infeasible", "synthesis infeasible:", str(exc))
        return Classified("no_solution", "no gains found:", str(exc))
    if isinstance(exc, (LpvError, OSError)):
        return Classified("bad_input", "error:", str(exc))
    return Classified(
        "internal",
        "internal error:",
        f"{type(exc).__name__}: {exc}. Nothing was certified.",
        "".join(traceback.format_exception(exc)),
    )


#: The solvers lpvtool can run its LMIs on, each taking semidefinite cones: Clarabel
#: through lpvtool's own bridge (the default; no PICOS needed to name it), then the PICOS
#: solvers that can. Whether one is installed is checked when it is used.
SDP_SOLVERS: tuple[str, ...] = ("clarabel", "cvxopt", "mosek", "mskfsn", "qics", "smcp")


def require_positive(value: float | None, *, what: str, option: str) -> None:
    """Raise :class:`UsageError` unless ``value`` is None or a finite positive number.

    Parameters
    ----------
    value
        The number to check (γ, a timeout in seconds, ...).
    what
        What it is, in words: ``the γ to test``.
    option
        The option's name, for :attr:`UsageError.option`.
    """
    if value is not None and not (math.isfinite(value) and value > 0):
        raise UsageError(f"{what} must be a positive number, got {value}", option=option)


class SpecErrors(SpecError):
    """Several independent errors of one spec, reported at once (as ruff does).

    The first error's message, file, path, line and column are this error's own, so
    that code that reads one :class:`SpecError` still reads the first one.

    Parameters
    ----------
    errors
        The located errors, in file order; nested :class:`SpecErrors` are flattened.

    Attributes
    ----------
    errors
        Every error, each rendered one per line by ``str()``.
    """

    errors: tuple[SpecError, ...]

    def __init__(self, errors: list[SpecError] | tuple[SpecError, ...]) -> None:
        flat: list[SpecError] = []
        for error in errors:
            flat.extend(error.errors if isinstance(error, SpecErrors) else (error,))
        if not flat:
            raise ValueError("SpecErrors: expected at least one error, found none")
        first = flat[0]
        self.errors = tuple(flat)
        super().__init__(
            first.message, file=first.file, path=first.path, line=first.line, column=first.column
        )
        self.args = (self.format(),)

    def format(self) -> str:
        """Render every error as ``file:line:column: path: message``, one per line."""
        return "\n".join(SpecError.format(error) for error in self.errors)

    def __str__(self) -> str:
        return self.format()


def raise_spec_errors(errors: list[SpecError] | tuple[SpecError, ...]) -> None:
    """Raise nothing for no errors, the error itself for one, :class:`SpecErrors` for more."""
    if len(errors) == 1:
        raise errors[0]
    if errors:
        raise SpecErrors(errors)


__all__ += ["SpecErrors", "raise_spec_errors"]
