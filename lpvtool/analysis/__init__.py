"""Run the LMI tests of the paper on a designed LPV controller → :class:`CheckResult`.

:mod:`~lpvtool.analysis.results` holds the typed results and options,
:mod:`~lpvtool.analysis.run` the stages of :func:`run_check` (see its docstring).

The stages (:mod:`~lpvtool.analysis.run`, which imports the solvers) are re-exported
lazily (PEP 562): :class:`TruePlant` and the results need none of them.
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING

from lpvtool._exports import lazy_exports

if TYPE_CHECKING:  # the names for type checkers; at run time each loads on first use
    from lpvtool.analysis.results import *  # noqa: F403
    from lpvtool.analysis.run import *  # noqa: F403


def _submodules() -> tuple[ModuleType, ...]:
    import lpvtool.analysis.results
    import lpvtool.analysis.run

    return (lpvtool.analysis.results, lpvtool.analysis.run)


#: The ``__all__`` of each submodule, imported on first use (:mod:`lpvtool._exports`).
__getattr__ = lazy_exports(__name__, _submodules)
