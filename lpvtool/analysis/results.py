"""The results and options of ``check``: typed statuses, one :class:`TestResult` per test.

Built once, final, by :mod:`lpvtool.analysis.run`; :mod:`lpvtool.report.build` decides their
JSON shape.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from lpvtool.analysis.grid import FrozenAnalysis, FrozenHinf, FrozenRefutation, GridCheck
from lpvtool.analysis.refine_path import RefineBudget, Refinement
from lpvtool.analysis.witness import Witness
from lpvtool.errors import SDP_SOLVERS
from lpvtool.lmi.conic.solve import LmiResult, SolverOptions
from lpvtool.lmi.families import Family
from lpvtool.lmi.relaxations.conditions import ConditionKind, Hypothesis
from lpvtool.plant.cover import Covering
from lpvtool.plant.model import LPVModel
from lpvtool.plant.time import CONTINUOUS, TimeDomain
from lpvtool.spec.types import CONDITION_REQUESTS, ConditionRequest

__all__ = [
    "CENTRAL_NOTE",
    "CentralPoint",
    "CheckOptions",
    "CheckResult",
    "Conservatism",
    "Role",
    "TestResult",
    "TestStatus",
    "TruePlant",
    "Verdict",
]

Role = Literal["plant", "closed_loop", "paper", "central"]
#: The status of one test; docs/statuses.md, "What each status proves", says what each one proves.
TestStatus = Literal[
    "certified",
    "vertex_only",
    "conditions_infeasible",
    "refuted",
    "inconclusive",
    "not_applicable",
]
#: The verdict of ``check`` over the closed-loop tests (see :func:`verdict_of`).
Verdict = Literal["certified", "refuted", "conditions_infeasible", "inconclusive"]
CENTRAL_NOTE = (
    "concerns θ frozen at the centre of the box (α_1 = … = α_N); "
    "it says nothing about time-varying θ"
)


@dataclass(frozen=True)
class CheckOptions:
    """What ``check`` runs, validated on construction.

    Attributes
    ----------
    gamma
        γ to test in eq. (23); None tests only the smallest certified γ.
    Pi
        Π of eq. (22) (n×n, symmetric); None means the identity.
    solver
        Solver choice and tolerances; the solver is one of
        :data:`lpvtool.errors.SDP_SOLVERS`.
    grid
        Points per axis of the validation grid (0 turns it off, else ≥ 2).
    hinf_rtol
        Relative accuracy of the frozen H∞ norm on the grid.
    conditions
        The LMI conditions of the closed-loop tests (:func:`choose_conditions`): ``auto``
        is vertex where exact, else the Bernstein relaxation.
    elevate
        The Bernstein degree elevation: one integer for every parameter, one per
        parameter, or a mapping name → k (:func:`lpvtool.lmi.relaxations.conditions.elevation_for`).
    """

    gamma: float | None = None
    Pi: np.ndarray | None = None
    solver: SolverOptions = field(default_factory=SolverOptions)
    grid: int = 11
    hinf_rtol: float = 1e-6
    conditions: ConditionRequest = "auto"
    elevate: int | tuple[int, ...] | Mapping[str, int] = 0
    #: Adaptive refinement of γ_min (``conditions`` auto, Bernstein): when it stops
    #: (:mod:`lpvtool.analysis.refine`).
    refine: RefineBudget = field(default_factory=RefineBudget)
    #: The parameters whose declared rates are finite: a θ(t) that jumps in one of them is
    #: not admissible for the plant, so a switching witness that does refutes nothing.
    rate_limited: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.solver, SolverOptions) or self.solver.solver not in SDP_SOLVERS:
            found = self.solver.solver if isinstance(self.solver, SolverOptions) else self.solver
            raise ValueError(
                "CheckOptions.solver: expected SolverOptions(solver=NAME) with NAME a solver "
                f"that takes semidefinite cones ({', '.join(SDP_SOLVERS)}), found {found!r}"
            )
        if self.conditions not in CONDITION_REQUESTS:
            raise ValueError(
                f"CheckOptions.conditions: expected one of {', '.join(CONDITION_REQUESTS)}, "
                f"found {self.conditions!r}"
            )
        if self.gamma is not None and not (np.isfinite(self.gamma) and self.gamma > 0):
            raise ValueError(f"CheckOptions.gamma: expected a finite γ > 0, found {self.gamma!r}")
        if isinstance(self.grid, bool) or not isinstance(self.grid, int) or self.grid < 0:
            raise ValueError(f"CheckOptions.grid: expected an integer ≥ 0, found {self.grid!r}")
        if self.grid == 1:
            raise ValueError("CheckOptions.grid: expected 0 (off) or ≥ 2 points per axis, found 1")
        if not (0 < self.hinf_rtol < 1):
            raise ValueError(
                f"CheckOptions.hinf_rtol: expected 0 < rtol < 1, found {self.hinf_rtol}"
            )
        if self.Pi is not None:
            Pi = np.array(self.Pi, dtype=float)
            if Pi.ndim != 2 or Pi.shape[0] != Pi.shape[1] or not np.all(np.isfinite(Pi)):
                raise ValueError(
                    f"CheckOptions.Pi: expected a finite square matrix, found shape {Pi.shape}"
                )
            Pi.flags.writeable = False
            object.__setattr__(self, "Pi", Pi)


@dataclass(frozen=True)
class Conservatism:
    """γ_min certified against the frozen H∞ maximum, a lower bound on any γ."""

    gamma_frozen: float
    ratio: float
    note: str | None = None  # why a ratio below 1 is not a real measurement


@dataclass(frozen=True)
class CentralPoint:
    """Lemma 3.1 eq. (12), Theorem 3.2 eqs. (24)–(25): A_s = Σ A_cl,i and what followed."""

    A_s: np.ndarray
    eigenvalues: tuple[complex, ...]
    hurwitz: bool
    eq_24: dict[str, object] | None = None
    eq_25: dict[str, object] | None = None


@dataclass(frozen=True)
class TestResult:
    """One test: what was claimed (theorem, conditions, hypotheses) and what was found.

    Built once, final.  ``grid`` and ``grid_gamma_min`` are the checks of its
    certificates on the true closed loop; ``conservatism`` compares γ_min with the
    frozen H∞ bound; ``central`` holds the central-point data.
    """

    name: str
    theorem: str
    role: Role
    family: Family | None  # None: the central-point results (eqs. 12, 24, 25)
    conditions: ConditionKind
    proof: bool
    status: TestStatus
    message: str
    hypotheses: tuple[Hypothesis, ...] = ()
    coordinates: dict[str, object] = field(default_factory=dict)
    n_lmis: int = 0
    lmi: LmiResult | None = None
    gamma: float | None = None
    gamma_min: LmiResult | None = None
    meaning: str | None = None
    grid: GridCheck | None = None
    grid_gamma_min: GridCheck | None = None
    conservatism: Conservatism | None = None
    central: CentralPoint | None = None
    #: Bernstein conditions only: the degree and the elevation per parameter.
    degree: tuple[int, ...] = ()
    elevation: tuple[int, ...] = ()
    #: γ_min refined adaptively (:mod:`lpvtool.analysis.refine`): the path and the floor.
    refinement: Refinement | None = None
    #: the admissible θ(t) behind a refutation, or a measured one (analysis/witness.py)
    witness: Witness | None = None

    @property
    def worst_eigenvalue(self) -> float | None:
        """Largest eigenvalue over the verified LMIs (negative when they hold)."""
        if self.lmi is not None and self.lmi.verification is not None:
            return self.lmi.verification.worst_eigenvalue
        return None


@dataclass(frozen=True)
class CheckResult:
    """All tests of ``check`` and the overall verdict.

    ``domain`` is the time domain of the plant the tests hold for: continuous, the only
    one :func:`lpvtool.analysis.run_check` accepts today (it refuses any other).
    """

    tests: tuple[TestResult, ...]
    verdict: Verdict
    summary: str
    frozen: FrozenAnalysis | None = None
    frozen_hinf: FrozenHinf | None = None
    covering: Covering | None = None
    frozen_refutation: FrozenRefutation | None = None
    domain: TimeDomain = CONTINUOUS


@dataclass(frozen=True)
class TruePlant:
    """The plant in its own parameters θ, and how the controller computes ξ from θ.

    Used when the LMIs run on a covering (fictitious parameters): the grid then
    checks the certificates against this plant, not the covering.
    """

    model: LPVModel
    schedule: Callable[[np.ndarray], np.ndarray]
    covering: Covering
