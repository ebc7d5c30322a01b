"""Closed-loop simulation of the paper's Section 4: a model, gains and a typed scenario.

:func:`simulate` receives the model the controller is designed on, its vertex gains and
one :class:`~lpvtool.spec.scenarios.Scenario` (``Spec.simulations``), never a spec or
YAML; :func:`lpvtool.pipeline.simulate.simulate_spec` runs a spec's scenarios after
:func:`lpvtool.pipeline.run.prepare`, so declared ``scheduling:`` variables and ``--cover``
reach the controller exactly as in ``check``.

Scheduling (where α comes from):

``measured``
    α(θ(t)) of eq. (8), with θ clipped to the box where it leaves it (α(ξ(θ(t))) over
    the covering's box when the controller is scheduled on ξ).
``estimated``
    Proposition 3.3, eq. (28): α_i = 1 − ‖x_i − x‖₂, x_i the states of the vertex
    LTI closed loops (the same controller at vertex i) run alongside the plant from
    the same initial state. ``alpha: raw`` uses the formula as written (Σα ≠ 1,
    α may be negative); ``alpha: normalised`` clips at 0 and scales to Σα = 1,
    falling back to the nearest vertex when every α_i clips to 0.
``nearest``
    eq. (29): the one-hot α of the vertex with the smallest 1 − α_i, held with a
    hysteresis (:data:`~lpvtool.simulate.dynamics.NEAREST_HYSTERESIS`): each switch
    is a terminal event of the integration, so the integrator never chatters on it.

Time (where u comes from between samples): a continuous plant with continuous control is
an ODE (:mod:`~lpvtool.simulate.run`); a discrete plant (``model.domain``) runs as its
difference equation, and ``sampled=SampledData(Ts)`` holds u over each sample on the
continuous plant (:mod:`~lpvtool.simulate.sampled`).

The modules: :mod:`~lpvtool.simulate.run` (mode loop, segment integration),
:mod:`~lpvtool.simulate.sampled` (discrete and sampled-data runs),
:mod:`~lpvtool.simulate.findings` (poles, box exits, goal checks and notes of any run),
:mod:`~lpvtool.simulate.memo` (what is compiled once per model),
:mod:`~lpvtool.simulate.closed_loop` (the controllers of eqs. 9–10 and 33–36),
:mod:`~lpvtool.simulate.dynamics` (right-hand side, Jacobian, caches),
:mod:`~lpvtool.simulate.events` (box exits, poles of the plant),
:mod:`~lpvtool.simulate.metrics`, :mod:`~lpvtool.simulate.checks` (does a run reach its
target, does u stay in ``input_bounds``), :mod:`~lpvtool.simulate.compare` (which runs
one figure overlays) and :mod:`~lpvtool.simulate.results`. JSON and CSV
are built by :mod:`lpvtool.report.build`. This package is pure: it neither prints nor writes.
"""

from lpvtool.design.augment import AugmentedOptions, AugmentedVertices, augmented_model_vertices
from lpvtool.simulate.checks import GoalCheck, InputRange
from lpvtool.simulate.compare import Overlay, overlays, paper_label
from lpvtool.simulate.results import Metrics, SimulationResult, SolverStats, Trajectory
from lpvtool.simulate.run import MAX_EVALUATIONS, CoveringSchedule, RunBudget, simulate
from lpvtool.simulate.sampled import SampledData
from lpvtool.spec.scenarios import (
    SCENARIO_KEYS,
    ParameterSignals,
    Scenario,
    SolverSettings,
)

__all__ = [
    "MAX_EVALUATIONS",
    "SCENARIO_KEYS",
    "STEP_FUNCTIONS",  # noqa: F822 (sympy's, built on first use: see __getattr__)
    "AugmentedOptions",
    "AugmentedVertices",
    "CoveringSchedule",
    "GoalCheck",
    "InputRange",
    "Metrics",
    "Overlay",
    "ParameterSignals",
    "RunBudget",
    "SampledData",
    "Scenario",
    "SimulationResult",
    "SolverSettings",
    "SolverStats",
    "Trajectory",
    "augmented_model_vertices",
    "overlays",
    "paper_label",
    "simulate",
]


def __getattr__(name: str) -> object:
    # STEP_FUNCTIONS is sympy's table (PEP 562): a simulation does not import sympy.
    if name == "STEP_FUNCTIONS":
        from lpvtool.spec import scenarios

        return scenarios.STEP_FUNCTIONS
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
