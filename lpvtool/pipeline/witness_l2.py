"""The replay of a frozen L2 witness as an ordinary scenario with a disturbance w(t).

A ``frozen_l2`` witness (:mod:`lpvtool.analysis.witness`) is θ(t) ≡ θ* and
w(t) = v cos(ω* t) from x(0) = 0. :func:`replay_l2_scenario` writes it as the scenario a
user would write under ``simulations:`` (:func:`l2_scenario_data`: ``parameters`` constant,
``w`` one expression per disturbance channel, regulation, measured α, the true plant),
reads it with the spec's own scenario reader and runs it through
:func:`lpvtool.simulate.simulate`, the same disturbance path as every scenario's w(t)
(:mod:`lpvtool.simulate.disturbance`), with the report's own gains. The measurement is the
one :func:`lpvtool.simulate.witness.replay_l2` makes: the RMS ratio ‖z‖/‖w‖ over 20 whole
periods after about 25 time constants of the slowest mode, or ‖z(t_end)‖/‖v‖ for ω = 0.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from lpvtool.analysis.witness import Witness
from lpvtool.design.results import GainResult, VertexGains
from lpvtool.errors import UsageError
from lpvtool.pipeline.run import Prepared
from lpvtool.simulate.witness import ReplayRun

__all__ = ["l2_scenario_data", "replay_l2_scenario"]

#: Output points per period of w in the measured window (uniform: the trapezoid rule is
#: then exact for the steady state's harmonics below 32 ω).
POINTS_PER_PERIOD = 64
#: Periods in the measured window.
PERIODS = 20
#: Most output samples a replay scenario may ask for (the scenario reader's own bound).
MAX_POINTS = 1_000_000


def _horizon(
    A_cl: np.ndarray, omega: float, sample_time: float | None = None
) -> tuple[float, float, int | None]:
    """(settle, t_final, samples): the transient, then whole periods on a uniform grid.

    The slowest decay rate is min |Re λ| (1/s), or −log ρ / Ts for a discrete plant.
    """
    lam = np.linalg.eigvals(A_cl)
    if sample_time is None:
        slow = float(np.min(np.abs(lam.real)))
    else:
        slow = -float(np.log(max(float(np.max(np.abs(lam))), 1e-300))) / sample_time
    settle = 25.0 / max(slow, 1e-12)
    if omega <= 0:
        return settle, settle, None
    period = 2 * math.pi / omega
    settle = math.ceil(settle / period) * period  # the window starts on a grid point
    t_final = settle + PERIODS * period
    samples = round(t_final / period) * POINTS_PER_PERIOD + 1
    if samples > MAX_POINTS:
        raise UsageError(
            f"the L2 witness at ω = {omega:g} rad/s needs {samples} samples to resolve "
            f"{PERIODS} periods after a transient of {settle:.3g} s; too many for a scenario"
        )
    return settle, t_final, samples


def l2_scenario_data(
    w: Witness, disturbances: tuple[str, ...], *, t_final: float, samples: int | None
) -> dict[str, Any]:
    """The witness as a scenario mapping (what a user writes under ``simulations:``)."""
    assert w.direction is not None
    omega = float(w.omega or 0.0)
    theta = {k: float(v) for k, v in w.pieces[0].theta.items()}
    signals = {}
    for name, v in zip(disturbances, w.direction, strict=True):
        if v == 0:
            continue
        signals[name] = repr(float(v)) if omega == 0 else f"{float(v)!r}*cos({omega!r}*t)"
    data: dict[str, Any] = {
        "t_final": t_final,
        "parameters": theta,
        "w": signals or {disturbances[0]: "0"},
        "controller": "regulation",
        "scheduling": "measured",
        "plant": "true",
        "method": "Radau",
        "rtol": 1e-10,
        "atol": 1e-14,
    }
    if samples is not None:
        data["samples"] = samples
    return data


def _gains(prepared: Prepared, K: np.ndarray) -> VertexGains:
    """The report's K_i as vertex gains (their closed-loop poles at the controller's vertices)."""
    model = prepared.model
    Av, Bv = model.at_vertices("A"), model.at_vertices("B")
    return VertexGains(
        method="report",
        gains=tuple(
            GainResult(K[i], None, None, tuple(np.linalg.eigvals(Av[i] - Bv[i] @ K[i])))
            for i in range(K.shape[0])
        ),
    )


def replay_l2_scenario(
    prepared: Prepared, K: np.ndarray, name: str, w: Witness, A_cl: np.ndarray
) -> tuple[ReplayRun, dict[str, Any]]:
    """Run the witness as a scenario: the measured amplification, and the scenario's data.

    Raises
    ------
    UsageError
        When the run stops early, or the horizon needs more samples than a scenario allows.
    """
    from lpvtool.simulate import CoveringSchedule, simulate
    from lpvtool.spec.scenarios import read_scenarios

    assert w.direction is not None
    spec = prepared.spec
    omega = float(w.omega or 0.0)
    plant = prepared.truth.model if prepared.truth is not None else prepared.model
    Ts = None if plant.domain.is_continuous else plant.domain.sample_time
    settle, t_final, samples = _horizon(A_cl, omega, Ts)
    data = l2_scenario_data(w, spec.disturbances, t_final=t_final, samples=samples)
    (scenario,) = read_scenarios(
        {f"witness_{name}": data},
        file=f"the witness of {name}",
        locations={},
        constants={},
        parameters=tuple(plant.parameter_names),
        states=tuple(plant.states),
        inputs=tuple(plant.inputs),
        n_vertices=None,
        disturbances=spec.disturbances,
    )
    covering = None
    if prepared.truth is not None:
        covering = CoveringSchedule(
            plant=prepared.truth.model,
            schedule=prepared.truth.schedule,
            coordinates=tuple(prepared.truth.covering.coordinates),
        )
    result = simulate(
        prepared.model, _gains(prepared, K), scenario, design=spec.design, covering=covering
    )
    run = result.runs[0]
    if run.stopped is not None:
        raise UsageError(f"the replay of the witness of {name} stopped early: {run.stopped}")
    t, x, u = run.t, run.x, run.u
    assert scenario.w is not None
    ww = scenario.w.on(t)
    th = np.array([float(w.pieces[0].theta[n]) for n in plant.parameter_names])
    C, D, Dw = (plant.evaluate(m, th, check_box=False) for m in ("C", "D", "Dw"))
    z = x @ C.T + u @ D.T + ww @ Dw.T
    z_norm, w_norm = np.linalg.norm(z, axis=1), np.linalg.norm(ww, axis=1)
    if omega > 0:
        last = t >= settle * (1 - 1e-12)
        ratio = np.trapezoid(z_norm[last] ** 2, t[last]) / np.trapezoid(w_norm[last] ** 2, t[last])
        measured = float(np.sqrt(ratio))
    else:
        measured = float(z_norm[-1] / np.linalg.norm(w.direction))
    replay = ReplayRun(t, np.linalg.norm(x, axis=1), measured, w_norm=w_norm, z_norm=z_norm)
    return replay, data
