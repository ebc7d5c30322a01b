"""Run the LMI tests of the paper on a designed LPV controller → :class:`CheckResult`.

:mod:`~lpvtool.analysis.results` holds the typed results and options,
:mod:`~lpvtool.analysis.run` the stages of :func:`run_check` (see its docstring).

The stages (:mod:`~lpvtool.analysis.run`, which imports the solvers) are re-exported
lazily (PEP 562): :class:`TruePlant` and the results need none of them.
"""

from typing import TYPE_CHECKING, Any

from ..lmi.data import closed_loop_enclosures
from .results import (
    CENTRAL_NOTE,
    LQ_MEANING,
    CentralPoint,
    CheckOptions,
    CheckResult,
    Conservatism,
    Role,
    TestFamily,
    TestResult,
    TestStatus,
    TruePlant,
    Verdict,
)

if TYPE_CHECKING:
    from .run import closed_loop_data, run_check, verdict_of

_RUN = ("closed_loop_data", "run_check", "verdict_of")

__all__ = [
    "CENTRAL_NOTE",
    "LQ_MEANING",
    "CentralPoint",
    "CheckOptions",
    "CheckResult",
    "Conservatism",
    "Role",
    "TestFamily",
    "TestResult",
    "TestStatus",
    "TruePlant",
    "Verdict",
    "closed_loop_data",
    "closed_loop_enclosures",
    "run_check",
    "verdict_of",
]


def __getattr__(name: str) -> Any:
    if name in _RUN:
        from . import run

        return getattr(run, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
