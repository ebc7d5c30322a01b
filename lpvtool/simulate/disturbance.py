"""The disturbance w(t) of a scenario in the simulated loop, and its measured ‖z‖₂/‖w‖₂.

A scenario's ``w`` (:mod:`lpvtool.spec.disturbance`) enters the plant of eq. (5)/(23):

    ẋ = A(θ)x + B(θ)u + Bw(θ)w,   z = C(θ)x + D(θ)u + Dw(θ)w

(x[k+1] = … for a discrete plant). Bw(θ(t))w(t) depends on t only, so it is one more
t-only vector in the right-hand side: the affine fast path ds/dt = M s + b of
:class:`~lpvtool.simulate.dynamics.Dynamics` adds it to b, the sampled-data generator
to its constant column, the difference equation to each step. Without ``w`` nothing
is added (the fast path is unchanged).

After a run, :func:`measure_gain` evaluates z(t) on its samples and reports
‖z‖₂/‖w‖₂ over [0, t_end] (the trapezoid rule on the samples; sums over k for a discrete
plant). For x(0) = 0, causality gives ∫₀ᵀ‖z‖² ≤ γ²∫₀ᵀ‖w‖² whenever γ bounds the L2 gain
of the loop that ran; :func:`compare_gain` says what a measured ratio above a certified γ
means: a bug, if the run met the certificate's hypotheses.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from lpvtool.simulate.results import DisturbanceGain, Trajectory
from lpvtool.spec.scenarios import ParameterSignals, Scenario

if TYPE_CHECKING:
    from lpvtool.simulate.dynamics import Dynamics

__all__ = [
    "DisturbanceGain",
    "along",
    "compare_gain",
    "unmet_hypotheses",
    "disturbance_vector",
    "jump_times",
    "measure_gain",
]

#: A measured ratio above the certified γ by more than this fraction is called a bug
#: (below it, the trapezoid rule on the run's samples and the integrator's tolerances
#: could account for the excess).
GAIN_SLACK = 1e-2


def jump_times(scenario: Scenario, t_final: float) -> list[float]:
    """Where θ(t) or w(t) may jump in (0, t_final): the integration restarts there."""
    times = set(scenario.signals.switch_times(t_final))
    if scenario.w is not None:
        times.update(scenario.w.switch_times(t_final))
    return sorted(times)


def along(dyn: Dynamics, names: tuple[str, ...], theta: np.ndarray) -> list[np.ndarray]:
    """Matrices of the simulated plant at θ (M, q), each (M, r, c).

    ``plant: true``: the plant model at θ as given; ``polytopic``: Σα_i (·)_i with α of
    eq. (8) at θ clipped to the box (at ξ(θ) for a controller scheduled on ξ), as
    :func:`lpvtool.simulate.sampled.plant_along` forms A and B.
    """
    if dyn.scenario.plant == "true":
        return [dyn.plant.evaluate(n, theta, check_box=False) for n in names]
    alpha = dyn.model.polytope.alpha(dyn.xi(np.clip(theta, dyn.lower, dyn.upper)))
    return [np.einsum("Mi,ijk->Mjk", alpha, dyn.vertex_plant.at_vertices(n)) for n in names]


def disturbance_vector(dyn: Dynamics, t: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Bw(θ(t)) w(t) at many times t (M,), θ(t) given (M, q): shape (M, n)."""
    w = dyn.scenario.w
    if w is None:
        return np.zeros((t.size, dyn.n))
    (Bw,) = along(dyn, ("Bw",), theta)
    return np.einsum("Mij,Mj->Mi", Bw, w.on(t))


def measure_gain(
    dyn: Dynamics,
    t: np.ndarray,
    S: np.ndarray,
    u: np.ndarray,
    theta: np.ndarray,
    *,
    discrete: bool,
) -> DisturbanceGain | None:
    """‖z‖₂/‖w‖₂ of a run: its times t, states S = [x, controller states], u and θ(t).

    None without ``w``. ``discrete``: sums over the samples k instead of the trapezoid.
    """
    w_sig: ParameterSignals | None = dyn.scenario.w
    if w_sig is None:
        return None
    t = np.asarray(t, dtype=float)
    x = S[:, : dyn.n]
    with np.errstate(all="ignore"):
        w = w_sig.on(t)
        C, D, Dw = along(dyn, ("C", "D", "Dw"), theta)
        z = (
            np.einsum("Mij,Mj->Mi", C, x)
            + np.einsum("Mij,Mj->Mi", D, u)
            + np.einsum("Mij,Mj->Mi", Dw, w)
        )
    zz, ww = np.sum(z**2, axis=1), np.sum(w**2, axis=1)
    if discrete:
        z2, w2, how = float(np.sum(zz)), float(np.sum(ww)), "sums over the samples k"
    else:
        z2 = float(np.trapezoid(zz, t))
        w2 = float(np.trapezoid(ww, t))
        how = f"trapezoid rule on the run's {t.size} samples"
    rest = not np.any(S[0])  # x(0) = 0 and the controller's states start at 0
    ratio = float(np.sqrt(z2 / w2)) if w2 > 0 and np.isfinite(z2) else None
    return DisturbanceGain(ratio, float(np.sqrt(z2)), float(np.sqrt(w2)), bool(rest), how)


def unmet_hypotheses(scenario: Scenario, traj: Trajectory, *, held: bool) -> list[str]:
    """What keeps a certified γ (Theorem 3.2, arbitrary θ(t) in the box) from bounding the run.

    The certificate is about the true plant with measured α (eq. 8) and u = −K(α)x, from
    x(0) = 0, for θ(t) in the box, in continuous time without saturation.
    """
    out = []
    if not traj.gain or not traj.gain.from_rest:
        out.append("x(0) ≠ 0 (the initial state's response adds to z)")
    if scenario.controller != "regulation":
        out.append(f"controller {scenario.controller} is not the certified u = −K(α)x")
    if traj.scheduling != "measured":
        out.append(f"α is {traj.scheduling}, not the measured α of eq. (8)")
    if scenario.plant != "true":
        out.append("plant: polytopic is not the certified plant")
    if scenario.saturation is not None:
        out.append("u saturates")
    if traj.box_intervals:
        out.append("θ(t) leaves the box")
    if held:
        out.append("u is held between samples (sampled data)")
    if traj.stopped is not None:
        out.append("the run stopped early")
    return out


def compare_gain(
    gain: DisturbanceGain, gamma: float, *, what: str, unmet: Sequence[str] = ()
) -> tuple[str, bool]:
    """A sentence comparing the measured ratio with a certified γ, and whether it is a bug.

    ``what`` names the certificate (e.g. ``l2_gain (Theorem 3.2)``); ``unmet`` the
    hypotheses the run does not meet (:func:`unmet_hypotheses`). A ratio above
    γ(1 + :data:`GAIN_SLACK`) from a run that meets them all contradicts the certificate:
    a BUG, said loudly. Otherwise nothing is contradicted, and the sentence says why.
    """
    if gain.ratio is None:
        return f"‖w‖₂ = 0 on the run: nothing to compare with γ = {gamma:.6g}", False
    r = gain.ratio
    head = f"measured ‖z‖₂/‖w‖₂ = {r:.6g}"
    if r <= gamma:
        return f"{head} ≤ γ = {gamma:.6g} certified by {what}: consistent", False
    if unmet:
        return (
            f"{head} > γ = {gamma:.6g} certified by {what}, which does not bound this run: "
            + "; ".join(unmet),
            False,
        )
    if r <= gamma * (1 + GAIN_SLACK):
        return (
            f"{head} is within {GAIN_SLACK:.0%} above γ = {gamma:.6g} certified by {what}: "
            "within the accuracy of the quadrature on the run's samples; a smaller rtol, "
            "atol or more samples tell",
            False,
        )
    return (
        f"BUG: {head} exceeds γ = {gamma:.6g} certified by {what} by {r / gamma - 1:.2%}, "
        "from x(0) = 0 on the certified loop (true plant, measured α, θ(t) in the box, no "
        "saturation): the certificate or the simulation is wrong; please report it with "
        "this spec",
        True,
    )
