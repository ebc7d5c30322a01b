"""Run the LMI tests of the paper on a designed LPV controller → :class:`CheckResult`.

:mod:`~lpvtool.analysis.results` holds the typed results and options,
:mod:`~lpvtool.analysis.run` the stages of :func:`run_check` (see its docstring).
"""

from __future__ import annotations

from types import ModuleType

from .._exports import lazy_exports


def _submodules() -> tuple[ModuleType, ...]:
    import lpvtool.analysis.results
    import lpvtool.analysis.run

    return (lpvtool.analysis.results, lpvtool.analysis.run)


#: The ``__all__`` of each submodule, imported on first use (:mod:`lpvtool._exports`).
__getattr__ = lazy_exports(__name__, _submodules)
