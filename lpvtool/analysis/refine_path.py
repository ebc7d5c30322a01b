"""The refinement path, its budget and its report: what every refined test shares.

The refinement itself is in :mod:`lpvtool.analysis.refine` (γ_min of eq. (23)) and
:mod:`lpvtool.analysis.refine_feasible` (the feasibility tests (11), (22)); this module
holds their common types, the assembly of a set of cells into coefficient LMIs with one
common Q, and the grid's answer to "does one Q exist at all" (the floor of (11)).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from lpvtool.analysis.refine_cells import CellForms
from lpvtool.lmi.conic.solve import LmiResult
from lpvtool.lmi.data import EnclosedPairs, as_interval
from lpvtool.lmi.families import BRL, Family, LoopData
from lpvtool.lmi.relaxations.bernstein import ClosedLoopForms
from lpvtool.lmi.relaxations.subdivide import Cell, cell_loop

__all__ = [
    "BISECTION_WEIGHT",
    "DEFAULT_CPU_SECONDS",
    "DEFAULT_MAX_LMIS",
    "DEFAULT_TOLERANCE",
    "FLOOR_NOTE",
    "GRID_Q_NOTE",
    "NO_GRID_Q_NOTE",
    "STOP_TEXT",
    "GridCommonQ",
    "RefineBudget",
    "RefineStep",
    "Refinement",
    "StopReason",
]

#: What the floor is, in every report that shows it.
FLOOR_NOTE = (
    "common-Q floor: (23) with one Q at the validation grid's points only, minimised; "
    "a necessary condition (no common Q proves less), not a proof"
)
#: Refinement stops once proven / floor ≤ 1 + this.
DEFAULT_TOLERANCE = 0.02
#: Most coefficient LMIs a refined test may use.
DEFAULT_MAX_LMIS = 400
#: CPU seconds (time.process_time) refinement may spend on one test.
DEFAULT_CPU_SECONDS = 6.0

StopReason = Literal[
    "tolerance",
    "target",
    "floor_above_target",
    "max_lmis",
    "cpu",
    "stalled",
    "not_certified",
    "certified",
    "no_common_q",
]

#: What each stop means, for the report.
STOP_TEXT: dict[str, str] = {
    "tolerance": "proven / floor ≤ 1 + tolerance",
    "target": "the requested γ is certified",
    "floor_above_target": "the common-Q floor is above the requested γ",
    "max_lmis": "the LMI budget ended",
    "cpu": "the CPU-time budget ended",
    "stalled": "no refinement of the binding cells lowered γ by 0.1 %",
    "not_certified": "today's conditions certify no γ to start from",
    "certified": "the refined conditions are feasible: the test is certified",
    "no_common_q": "no common Q exists on the validation grid, so refinement cannot help",
}

Pairs = Mapping[tuple[int, int], LoopData]


@dataclass(frozen=True)
class RefineBudget:
    """When refinement stops: proven / floor ≤ 1 + ``tolerance``, or a budget ends.

    ``max_lmis``: coefficient LMIs per test; ``cpu_seconds``: CPU time
    (``time.process_time``) per test, which only stops refinement early (tests that
    must be reproducible set a small ``max_lmis`` instead).
    """

    tolerance: float = DEFAULT_TOLERANCE
    max_lmis: int = DEFAULT_MAX_LMIS
    cpu_seconds: float = DEFAULT_CPU_SECONDS

    def __post_init__(self) -> None:
        if not (np.isfinite(self.tolerance) and self.tolerance >= 0):
            raise ValueError(f"tolerance: expected a number ≥ 0, found {self.tolerance!r}")
        if self.max_lmis < 1 or not self.cpu_seconds >= 0:
            raise ValueError("refinement budget: expected max_lmis ≥ 1 and cpu_seconds ≥ 0")


@dataclass(frozen=True)
class RefineStep:
    """One step of the path: the cells after it, their LMIs and the proven γ.

    A feasibility test (11), (22) has no γ: its steps carry the status and the margin.
    """

    action: str
    cells: tuple[Cell, ...]
    n_lmis: int
    gamma: float | None
    status: str = "certified"
    margin: float | None = None

    def as_dict(self, lower: Sequence[float], upper: Sequence[float]) -> dict[str, object]:
        """JSON-ready form (cells in θ)."""
        out: dict[str, object] = {
            "action": self.action,
            "cells": [c.as_dict(lower, upper) for c in self.cells],
            "lmis": self.n_lmis,
        }
        if self.gamma is not None:
            out["gamma"] = self.gamma
        else:
            out["status"], out["margin"] = self.status, self.margin
        return out


@dataclass(frozen=True)
class Refinement:
    """The refined γ_min: the best verified certificate on the path, and the path.

    ``result`` is the certificate of the last step (the start's when no step helped);
    ``terms``, ``data`` (floats) and ``enclosure`` (intervals) are its LMIs, for the
    checks that follow.  ``floor`` is the common-Q floor on the grid, if computed; for
    the feasibility tests (11), (22) (a ``family`` without γ) ``grid_q`` says
    whether one Q exists on the grid at all (:mod:`lpvtool.analysis.refine_feasible`).
    """

    result: LmiResult
    terms: tuple[tuple[tuple[int, int], ...], ...]
    data: Pairs
    enclosure: Pairs
    path: tuple[RefineStep, ...]
    stopped: StopReason
    floor: float | None
    cpu_seconds: float
    lower: tuple[float, ...] = ()
    upper: tuple[float, ...] = ()
    family: Family = BRL
    grid_q: GridCommonQ | None = None
    #: The Bernstein degree per parameter before elevation (each cell adds its own).
    base_degree: tuple[int, ...] = ()
    #: The cells are cells of the plant's own θ, each with its own box of ξ (a covering).
    covering: bool = False

    @property
    def cells(self) -> tuple[Cell, ...]:
        """The final cells (those of the last step)."""
        return self.path[-1].cells if self.path else ()

    @property
    def n_lmis(self) -> int:
        """Coefficient LMIs of the final conditions."""
        return len(self.terms)

    def as_dict(self) -> dict[str, object]:
        """JSON-ready: the path (cells in θ), why it stopped, the floor, the CPU time."""
        out: dict[str, object] = {
            "stopped": self.stopped,
            "stopped_because": STOP_TEXT[self.stopped],
            "common_q_floor": self.floor,
            "floor_note": FLOOR_NOTE,
            "lmis": self.n_lmis,
            "cells": len(self.cells),
            "cells_of": (
                "θ, each with its own interval box of the fictitious parameters (covering "
                "by subdivision)"
                if self.covering
                else "the parameter box"
            ),
            "path": [s.as_dict(self.lower, self.upper) for s in self.path],
        }
        if not self.family.has_gamma or self.grid_q is not None:
            grid_q = self.grid_q.as_dict() if self.grid_q is not None else {}
            out["common_q_on_grid"] = grid_q.get("common_q_on_grid")
            out["common_q_message"] = grid_q.get("message")
            if not self.family.has_gamma:
                out["floor_note"] = grid_q.get("floor_note", out["floor_note"])
            elif self.grid_q is not None and self.grid_q.exists is False:
                out["common_q_note"] = grid_q["floor_note"]
        return out


@dataclass(frozen=True)
class _Assembled:
    terms: tuple[tuple[tuple[int, int], ...], ...]
    data: Pairs
    enclosure: Pairs
    owner: tuple[int, ...]  # the cell of each LMI


#: Per cell: its enclosed data (as float64 Intervals, converted once) and its floats.
_CellCache = dict[Cell, tuple[tuple[LoopData, ...], tuple[LoopData, ...]]]


def _enclosed(d: LoopData) -> LoopData:
    """The same enclosures as float64 Intervals (what every verification converts to)."""
    fields = (as_interval(getattr(d, f)) for f in LoopData.FIELDS)
    return LoopData(*fields)  # type: ignore[arg-type]  # Intervals: what term_intervals takes


def _assemble(
    forms: ClosedLoopForms | CellForms, cells: Sequence[Cell], cache: _CellCache | None = None
) -> _Assembled:
    """All cells' coefficient LMIs, keyed (k, k), one common Q (float data = midpoints).

    ``forms`` is the box's, or a model's own cells' (:mod:`lpvtool.analysis.refine_cells`).
    """
    iv: dict[tuple[int, int], LoopData] = {}
    fl: dict[tuple[int, int], LoopData] = {}
    owner: list[int] = []
    cache = {} if cache is None else cache
    for i, cell in enumerate(cells):
        if cell not in cache:
            loop = forms.loop(cell) if isinstance(forms, CellForms) else cell_loop(forms, cell)
            cache[cell] = (tuple(_enclosed(d) for d in loop.data), loop.to_float().data)
        enclosed, flt = cache[cell]
        for d_iv, d_fl in zip(enclosed, flt, strict=True):
            k = len(owner)
            iv[(k, k)], fl[(k, k)] = d_iv, d_fl
            owner.append(i)
    terms = tuple(((k, k),) for k in range(len(owner)))
    return _Assembled(terms, fl, EnclosedPairs(iv), tuple(owner))


#: Bisection's score is weighted by this against elevation's: on a cell of width h a
#: bisection's gain compounds in its children (the Bernstein hull converges as O(h²) under
#: subdivision, only as O(1/k) under elevation by k: Prautzsch, Boehm and Paluszny 2002,
#: ch. 6), which a one-step comparison per LMI does not see.
BISECTION_WEIGHT = 2.0


#: What the grid's common Q is, in every report that shows it.
GRID_Q_NOTE = (
    "common-Q floor: (11) with one Q at the validation grid's points only; a necessary "
    "condition of every common-Q certificate, not a proof"
)
#: What its absence proves, and what it does not.
NO_GRID_Q_NOTE = (
    "no common Q satisfies (11) at the validation grid's points (the solver's proof of "
    "infeasibility, checked on the grid's float64 data): no certificate with one constant "
    "Q exists for this closed loop, whatever the refinement. This refutes the common-Q "
    "class of certificates, not the stability of the closed loop (a parameter-dependent "
    "P under rate bounds may still prove it)"
)


@dataclass(frozen=True)
class GridCommonQ:
    """Whether one Q satisfies (11) at every grid point, and its Q if found.

    ``exists``: True, False (proven on the grid's float data), or None (the solver
    decided neither).
    """

    exists: bool | None
    Q: np.ndarray | None
    message: str

    def as_dict(self) -> dict[str, object]:
        """JSON-ready: the answer and what it means."""
        note = NO_GRID_Q_NOTE if self.exists is False else GRID_Q_NOTE
        return {"common_q_on_grid": self.exists, "floor_note": note, "message": self.message}
