"""What a simulation returns: solver statistics, metrics, trajectories, the scenario's result."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from lpvtool.plant.time import CONTINUOUS, TimeDomain
from lpvtool.simulate.checks import GoalCheck, InputRange
from lpvtool.spec.scenarios import AlphaVariant, Scenario, Scheduling

__all__ = ["DisturbanceGain", "Metrics", "SimulationResult", "SolverStats", "Trajectory"]


@dataclass(frozen=True)
class SolverStats:
    """What ``solve_ivp`` reported, summed over the integration segments."""

    method: str
    nfev: int
    njev: int
    nlu: int
    status: int
    message: str
    segments: int
    steps: int

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class Metrics:
    """Performance figures of one trajectory.

    Attributes
    ----------
    peak_abs_u
        max |u_k(t)| per input.
    settling_time
        Per state: the time after which x_j stays within 2 % of max_t |x_j(t) − x_j(t_end)|
        of its final value x_j(t_end), with an absolute floor
        (:func:`lpvtool.simulate.metrics.settling_band`).
    settling_time_reference
        Per state (tracking only): the same band around x_d,j; None if x_j does not
        end inside it.
    overshoot
        Per state, in percent of |x_j(t_end) − x_j(0)| beyond the final value; None for
        a state that ends inside the settling band around where it started (no step).
    steady_state_error
        x(t_end) − x_d (tracking) or x(t_end) (regulation).
    time_outside_box
        Total time with θ(t) outside the parameter box.
    """

    peak_abs_u: tuple[float, ...]
    settling_time: tuple[float | None, ...]
    settling_time_reference: tuple[float | None, ...] | None
    overshoot: tuple[float | None, ...]
    steady_state_error: tuple[float, ...]
    time_outside_box: float

    def as_dict(self, states: Sequence[str], inputs: Sequence[str]) -> dict[str, Any]:
        """JSON-ready form keyed by signal names."""
        out: dict[str, Any] = {
            "peak_abs_u": dict(zip(inputs, self.peak_abs_u, strict=True)),
            "settling_time": dict(zip(states, self.settling_time, strict=True)),
            "settling_band": "2 % of max |x(t) - x(t_end)| around x(t_end)",
            "overshoot_percent": dict(zip(states, self.overshoot, strict=True)),
            "steady_state_error": dict(zip(states, self.steady_state_error, strict=True)),
            "time_outside_box": self.time_outside_box,
        }
        if self.settling_time_reference is not None:
            out["settling_time_reference"] = dict(
                zip(states, self.settling_time_reference, strict=True)
            )
        return out


@dataclass(frozen=True)
class DisturbanceGain:
    """The measured ‖z‖₂/‖w‖₂ of one run with a disturbance.

    Attributes
    ----------
    ratio
        ‖z‖₂/‖w‖₂ over [0, t_end] (None when ‖w‖₂ = 0 there).
    z_l2, w_l2
        ‖z‖₂ and ‖w‖₂ over [0, t_end].
    from_rest
        Whether x(0) = 0 (and the controller's states start at 0): only then does a
        certified γ bound the ratio.
    quadrature
        How the norms were computed.
    """

    ratio: float | None
    z_l2: float
    w_l2: float
    from_rest: bool
    quadrature: str

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return dict(self.__dict__)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One integrated run (one scheduling mode) of a scenario.

    Attributes
    ----------
    scheduling
        ``measured``, ``estimated`` or ``nearest``.
    alpha_variant
        ``raw`` or ``normalised`` for ``estimated``; None otherwise.
    t
        Output times (M,). A time where θ jumps appears twice (left and right limit).
    x, u
        States (M, n) and applied inputs (M, m), after saturation.
    theta
        θ(t) as given (not clipped), (M, q).
    alpha
        The α the controller used, (M, N).
    alpha_estimate
        eq. (28) as written, 1 − ‖x_i − x‖, (M, N) for ``estimated``/``nearest``; else None.
    controller_states
        ξ_i (tracking1), x_o (tracking3) and the vertex loops (estimated/nearest), (M, n_z).
    box_intervals
        Intervals [a, b] where θ(t) is outside the parameter box.
    crossing_times
        The times where θ(t) crosses a box bound (solve_ivp events and, if the
        integrator stepped over a short excursion, the θ(t) scan).
    stopped
        None when the run reached t_final; else why it stopped early.
    stats
        The solver's statistics.
    metrics
        :class:`Metrics`.
    notes, warnings
        What the reader should know; warnings are also shown by the CLI.
    u_d
        The desired input u_d of LPV control 2 (eq. 34), (M, m); None for the others.
    goal
        Whether x reached its target (:func:`~lpvtool.simulate.checks.goal_check`).
    input_range
        u against the spec's ``input_bounds``; None without bounds.
    ud_inexact
        Whether 0 = A x_d + B u_d had no exact solution somewhere (tracking2).
    gain
        The measured ‖z‖₂/‖w‖₂ of a scenario with a disturbance ``w``; None without.
    """

    scheduling: Scheduling
    alpha_variant: AlphaVariant | None
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    theta: np.ndarray
    alpha: np.ndarray
    alpha_estimate: np.ndarray | None
    controller_states: np.ndarray
    box_intervals: tuple[tuple[float, float], ...]
    crossing_times: tuple[float, ...]
    stopped: str | None
    stats: SolverStats
    metrics: Metrics
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    u_d: np.ndarray | None = None
    goal: GoalCheck | None = None
    input_range: InputRange | None = None
    ud_inexact: bool = False
    gain: DisturbanceGain | None = None

    @property
    def flags(self) -> tuple[str, ...]:
        """Short tags of what went wrong: stopped, goal, u-range, box, u_d."""
        out = []
        if self.stopped is not None:
            out.append("stopped")
        if self.goal is not None and self.goal.met is False:
            out.append("goal")
        if self.input_range is not None and any(self.input_range.left):
            out.append("u-range")
        if self.box_intervals:
            out.append("box")
        if self.ud_inexact:
            out.append("u_d")
        return tuple(out)

    @property
    def t_end(self) -> float:
        """The last time reached."""
        return float(self.t[-1])

    @property
    def label(self) -> str:
        """Legend label of this run."""
        if self.scheduling == "measured":
            return "measured α(θ), eq. (8)"
        if self.scheduling == "estimated":
            return f"estimated α, eq. (28) ({self.alpha_variant})"
        return "nearest vertex, eq. (29)"


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """A scenario and its runs (one per scheduling mode).

    Attributes
    ----------
    scenario
        The scenario.
    model_name
        The plant's name.
    states, inputs, parameters
        Signal names from the spec.
    vertex_labels
        Eq. (8) vertex labels, e.g. ``vertex 2 (E=40, R=0.1)``.
    bounds
        (lower, upper) of the parameter box, each (q,).
    runs
        One :class:`Trajectory` per scheduling mode, in ``scheduling`` order.
    notes, warnings
        Scenario-wide notes (controller design, conventions) and warnings.
    domain
        The simulated plant's time domain (continuous: t in seconds, an ODE).
    hold
        The sample time Ts over which u is held (a discrete plant, or sampled data);
        None: u is a continuous function of the state.
    """

    scenario: Scenario
    model_name: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    parameters: tuple[str, ...]
    vertex_labels: tuple[str, ...]
    bounds: tuple[np.ndarray, np.ndarray]
    runs: tuple[Trajectory, ...]
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    domain: TimeDomain = CONTINUOUS
    hold: float | None = None

    @property
    def all_warnings(self) -> tuple[str, ...]:
        """Scenario warnings, then the runs', labelled by mode unless every run has it."""
        modes: dict[str, list[str]] = {}
        for run in self.runs:
            for w in run.warnings:
                modes.setdefault(w, []).append(run.scheduling)
        out = list(self.warnings)
        for w, which in modes.items():
            shared = len(which) == len(self.runs)
            out.append(w if shared else f"[{', '.join(which)}] {w}")
        return tuple(out)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (numbers only; no time series)."""
        sc = self.scenario
        timing: dict[str, Any] = {}
        if self.hold is not None:  # only held runs say so: continuous reports are unchanged
            timing["time"] = {
                "plant": self.domain.describe(),
                "input": f"held over Ts = {self.hold:g} s (zero-order hold)",
                "sample_time": self.hold,
            }
        return {
            **timing,
            "name": sc.name,
            "description": sc.description,
            "settings": sc.settings(),
            "notes": list(self.notes),
            "warnings": list(self.warnings),
            "runs": [
                {
                    "scheduling": r.scheduling,
                    "alpha": r.alpha_variant,
                    "t_end": r.t_end,
                    "completed": r.stopped is None,
                    "stopped": r.stopped,
                    "box": {
                        "left_box": bool(r.box_intervals),
                        "intervals": [list(iv) for iv in r.box_intervals],
                        "crossing_times": list(r.crossing_times),
                        "time_outside": r.metrics.time_outside_box,
                        "covered_by_certificate": not r.box_intervals,
                    },
                    "metrics": r.metrics.as_dict(self.states, self.inputs),
                    "solver": r.stats.as_dict(),
                    "samples": int(r.t.size),
                    "goal": r.goal.as_dict(self.states) if r.goal else None,
                    "input_range": (r.input_range.as_dict(self.inputs) if r.input_range else None),
                    "flags": list(r.flags),
                    **({"disturbance": r.gain.as_dict()} if r.gain is not None else {}),
                    "notes": list(r.notes),
                    "warnings": list(r.warnings),
                }
                for r in self.runs
            ],
        }
