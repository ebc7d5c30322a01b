"""Replaying a refutation's witness: the closed loop along a piecewise-constant θ(t).

:mod:`lpvtool.analysis.witness` names the θ(t) (and w(t)) behind a refutation; this module
integrates the closed loop along it with ``solve_ivp`` (an independent numerical
integration, not the matrix exponentials the witness was found with) and measures what the
report claims:

- the **growth rate** of ‖x(t)‖ (1/s) for an instability, frozen or switching: the slope
  log(‖x(t_end)‖/‖x(0)‖)/t_end, from the dominant eigenvector of the frozen loop or of the
  monodromy matrix (its real part); for a discrete plant the difference equation
  x[k+1] = A_cl(θ[k]) x[k] is run step by step instead (:func:`replay_growth_discrete`),
  and the slope is per second of k·Ts;
- the **amplification** ‖z‖/‖w‖ for an L2 refutation: w(t) = v cos(ω t) from x(0) = 0, the
  RMS of z and w over whole periods once the transient has decayed (for ω = 0, their values
  at t_end).

The inputs are plain arrays: A_cl (and B_w, C_cl, D_w) at each piece's θ, so this module
knows nothing of reports or specs.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.integrate import solve_ivp

__all__ = ["ReplayRun", "replay_growth", "replay_growth_discrete", "replay_l2"]

#: How far a replay integrates an instability: until ‖x‖ has grown by about e^GROWTH_SPAN.
GROWTH_SPAN = 12.0
#: The longest replay, in periods of a switching θ(t).
MAX_PERIODS = 400


@dataclass(frozen=True)
class ReplayRun:
    """The replayed trajectory and the measured number.

    ``t`` and ``x_norm`` (‖x(t)‖) always; ``w_norm``/``z_norm`` for an L2 replay;
    ``measured`` is the growth rate (1/s) or the amplification ‖z‖/‖w‖; ``switches`` the
    times θ jumps (switching only).
    """

    t: np.ndarray
    x_norm: np.ndarray
    measured: float
    w_norm: np.ndarray | None = None
    z_norm: np.ndarray | None = None
    switches: tuple[float, ...] = ()


#: A piece's closed loop: a constant A_cl, or A_cl(s) along a ramp, s ∈ [0, 1].
PieceMatrix = np.ndarray | Callable[[float], np.ndarray]


def _integrate(
    A: PieceMatrix, x0: np.ndarray, t0: float, t1: float, samples: int
) -> tuple[np.ndarray, np.ndarray]:
    if callable(A):
        ramp, span = A, t1 - t0

        def at(t: float) -> np.ndarray:
            return ramp(min(1.0, max(0.0, (t - t0) / span)))
    else:
        const = A

        def at(t: float) -> np.ndarray:
            return const

    sol = solve_ivp(
        lambda t, x: at(t) @ x,
        (t0, t1),
        x0,
        method="Radau",
        jac=lambda t, _x: at(t),
        rtol=1e-10,
        atol=1e-14 * max(1.0, float(np.linalg.norm(x0))),
        t_eval=np.linspace(t0, t1, samples),
    )
    if not sol.success:
        raise RuntimeError(f"the replay's integration failed: {sol.message}")
    return sol.t, sol.y


def replay_growth(
    matrices: Sequence[PieceMatrix], durations: Sequence[float], *, predicted: float
) -> ReplayRun:
    """Integrate ẋ = A_k x along the pieces (one frozen piece, or a periodic θ(t)).

    ``predicted`` (1/s, > 0) sets the horizon: about :data:`GROWTH_SPAN`/``predicted``
    seconds, and whole periods of a periodic θ(t). Each piece's state is renormalised (the
    growth accumulated in log form), so a fast growth cannot overflow. x(0) is the dominant
    eigenvector of the frozen loop or of Φ; with ramps (A_cl(s) callables) it is the
    all-ones vector, and the first quarter of the periods is left out of the measurement.
    """
    mats: list[PieceMatrix] = [m if callable(m) else np.asarray(m, dtype=float) for m in matrices]
    ramps = any(callable(m) for m in mats)
    n = (mats[0](0.0) if callable(mats[0]) else mats[0]).shape[0]
    if ramps:
        v = np.ones(n, dtype=complex)
        T = float(sum(durations))
        durs = [float(d) for d in durations]
        periods = int(
            min(MAX_PERIODS, max(8, np.ceil(1.5 * GROWTH_SPAN / max(predicted * T, 1e-300))))
        )
    elif len(mats) == 1:
        assert not callable(mats[0])
        lam, vec = np.linalg.eig(mats[0])
        v = vec[:, int(np.argmax(lam.real))]
        durs = [GROWTH_SPAN / max(predicted, 1e-300) / 20]
        periods = 20
    else:
        phi = np.eye(n)
        for m, d in zip(mats, durations, strict=True):
            assert not callable(m)
            phi = scipy.linalg.expm(m * d) @ phi
        lam, vec = np.linalg.eig(phi)
        v = vec[:, int(np.argmax(np.abs(lam)))]
        T = float(sum(durations))
        durs = [float(d) for d in durations]
        periods = int(min(MAX_PERIODS, max(4, np.ceil(GROWTH_SPAN / max(predicted * T, 1e-300)))))
    x = np.real(v) if np.linalg.norm(np.real(v)) > 1e-8 else np.imag(v)
    x = x / np.linalg.norm(x)
    ts, logs, switches = [0.0], [0.0], []
    t, log_scale = 0.0, 0.0
    for _ in range(periods):
        for m, d in zip(mats, durs, strict=True):
            tt, xx = _integrate(m, x, t, t + d, 60)
            norms = np.linalg.norm(xx, axis=0)
            ts.extend(tt[1:])
            logs.extend(log_scale + np.log(np.maximum(norms[1:], 1e-300)))
            t, x = t + d, xx[:, -1]
            scale = float(np.linalg.norm(x))
            log_scale += np.log(scale)
            x = x / scale
            switches.append(t)
    t_arr, log_arr = np.array(ts), np.array(logs)
    measured = float(log_arr[-1] / t_arr[-1])
    if ramps:  # leave the first quarter out: x(0) is not the dominant direction
        k = int(np.searchsorted(t_arr, switches[len(switches) // 4 - 1]))
        measured = float((log_arr[-1] - log_arr[k]) / (t_arr[-1] - t_arr[k]))
    return ReplayRun(
        t_arr,
        np.exp(np.minimum(log_arr, 700.0)),
        measured,
        switches=tuple(switches[:-1]) if len(mats) > 1 else (),
    )


#: The longest discrete replay, in steps.
MAX_STEPS = 1_000_000


def replay_growth_discrete(
    matrices: Sequence[np.ndarray],
    steps: Sequence[int] | None,
    *,
    predicted: float,
    sample_time: float,
) -> ReplayRun:
    """Run x[k+1] = A_j x[k] along the pieces, each held for its ``steps`` (None: one frozen).

    ``predicted`` (1/s, > 0) sets the horizon, about :data:`GROWTH_SPAN`/``predicted``
    seconds of k·Ts, in whole periods of a periodic θ[k]. x[0] is the dominant eigenvector
    of the frozen loop or of Φ = Π A_j^(k_j); the state is renormalised at every step (the
    growth kept in log form). The measured rate is log(‖x[K]‖/‖x[0]‖)/(K·Ts).
    """
    mats = [np.asarray(m, dtype=float) for m in matrices]
    n = mats[0].shape[0]
    Ts = float(sample_time)
    horizon = GROWTH_SPAN / max(predicted * Ts, 1e-300)  # in steps
    if steps is None:
        counts = [int(min(MAX_STEPS, max(20, np.ceil(horizon))))]
        lam, vec = np.linalg.eig(mats[0])
        v = vec[:, int(np.argmax(np.abs(lam)))]
        periods = 1
    else:
        counts = [max(1, int(k)) for k in steps]
        phi = np.eye(n)
        for m, k in zip(mats, counts, strict=True):
            phi = np.linalg.matrix_power(m, k) @ phi
        lam, vec = np.linalg.eig(phi)
        v = vec[:, int(np.argmax(np.abs(lam)))]
        period = sum(counts)
        periods = int(min(MAX_PERIODS, max(4, np.ceil(horizon / period))))
        periods = max(1, min(periods, MAX_STEPS // period))
    x = np.real(v) if np.linalg.norm(np.real(v)) > 1e-8 else np.imag(v)
    x = x / np.linalg.norm(x)
    ts, logs, switches = [0.0], [0.0], []
    k_total, log_scale = 0, 0.0
    for _ in range(periods):
        for m, k in zip(mats, counts, strict=True):
            for _step in range(k):
                x = m @ x
                scale = float(np.linalg.norm(x))
                if not scale > 0:
                    raise RuntimeError("the replayed state vanished (a deadbeat step)")
                log_scale += np.log(scale)
                x = x / scale
                k_total += 1
                ts.append(k_total * Ts)
                logs.append(log_scale)
            switches.append(k_total * Ts)
    t_arr, log_arr = np.array(ts), np.array(logs)
    return ReplayRun(
        t_arr,
        np.exp(np.minimum(log_arr, 700.0)),
        float(log_arr[-1] / t_arr[-1]),
        switches=tuple(switches[:-1]) if len(mats) > 1 else (),
    )


def replay_l2(
    A: np.ndarray,
    Bw: np.ndarray,
    C: np.ndarray,
    Dw: np.ndarray,
    *,
    omega: float,
    direction: Sequence[float],
) -> ReplayRun:
    """Integrate ẋ = A x + B_w w, z = C x + D_w w with w = v cos(ω t), from x(0) = 0.

    The horizon is the transient (about 25 time constants of the slowest mode) and then
    20 periods (ω > 0), whose RMS ‖z‖/‖w‖ is the measured amplification; for ω = 0 it is
    ‖z(t_end)‖/‖v‖.
    """
    A, Bw, C, Dw = (np.asarray(m, dtype=float) for m in (A, Bw, C, Dw))
    v = np.asarray(direction, dtype=float)
    slow = float(np.min(np.abs(np.linalg.eigvals(A).real)))
    settle = 25.0 / max(slow, 1e-12)
    periods = 20
    span = 2 * np.pi / omega * periods if omega > 0 else 0.0
    t_end = settle + span

    def w(t: np.ndarray | float) -> np.ndarray:
        return np.outer(v, np.cos(omega * np.atleast_1d(t)))

    sol = solve_ivp(
        lambda t, x: A @ x + Bw @ w(t)[:, 0],
        (0.0, t_end),
        np.zeros(A.shape[0]),
        method="Radau",
        jac=lambda _t, _x: A,
        rtol=1e-10,
        atol=1e-14,
        dense_output=True,
    )
    if not sol.success:
        raise RuntimeError(f"the replay's integration failed: {sol.message}")
    t = np.concatenate([np.linspace(0.0, settle, 400), np.linspace(settle, t_end, 4000)[1:]])
    x = sol.sol(t)
    ww = w(t)
    z = C @ x + Dw @ ww
    z_norm, w_norm = np.linalg.norm(z, axis=0), np.linalg.norm(ww, axis=0)
    if omega > 0:
        last = t >= settle
        measured = float(np.sqrt(np.mean(z_norm[last] ** 2) / np.mean(w_norm[last] ** 2)))
    else:
        measured = float(z_norm[-1] / np.linalg.norm(v))
    return ReplayRun(t, np.linalg.norm(x, axis=0), measured, w_norm=w_norm, z_norm=z_norm)
