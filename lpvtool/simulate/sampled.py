"""Runs whose input is held between samples: a discrete plant, or sampled data.

``discrete``
    The plant is discrete (``model.domain`` has a sample time Ts):
    x[k+1] = A(θ[k])x[k] + B(θ[k])u[k] + E_pz z[k], z[k+1] = F z[k] + G x[k] + h,
    u[k] = Σ α_i(θ[k]) (−K_i x[k] + L_i z[k] + d_i) + u_d[k], θ[k] = θ(k·Ts) of the
    scenario's θ(t). The controller's equilibrium is the discrete one,
    x_d = A x_d + B u_d (least squares, as 0 = A x_d + B u_d in continuous time).
``sampled data``
    The continuous plant ẋ = A(θ(t))x + B(θ(t))u with the controller run at t_k = k·Ts
    on the sampled x(t_k), θ(t_k), its u held by a zero-order hold on [t_k, t_k+1):
    what runs on a processor. A continuous controller (the spec's continuous gains) keeps
    its own states integrating between samples; a discrete one (a discretised spec's
    gains) updates them at the samples only.

Between samples the held-input plant is linear in w = [x; z; u; 1] with a generator
𝒢(t) that depends on t only. Its transition over each piece is the fourth-order Magnus
expansion at the two Gauss points, Ω = h/2 (𝒢₁ + 𝒢₂) + √3/12 h² [𝒢₂, 𝒢₁], Φ = exp Ω
(Blanes, Casas, Oteo and Ros, *Phys. Rep.* 470, 2009, eq. 253), computed for every piece
at once; each sample interval is halved until the transition over it agrees with the one
over its halves to the scenario's rtol/atol. The state then marches through these
matrices, one small product per piece. Pieces end where θ(t) jumps (a ``step``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from lpvtool.errors import ModelError, UnsupportedDomain, UsageError
from lpvtool.plant.model import LPVModel
from lpvtool.simulate.disturbance import disturbance_vector, jump_times, measure_gain
from lpvtool.simulate.dynamics import Dynamics, Singular
from lpvtool.simulate.metrics import trajectory_metrics
from lpvtool.simulate.results import SolverStats, Trajectory
from lpvtool.spec.scenarios import Scenario, Scheduling

if TYPE_CHECKING:
    from collections.abc import Sequence

    from lpvtool.simulate.events import Denominator

__all__ = ["MAX_SUBSTEPS", "HeldRun", "SampledData", "batched_expm", "held_run"]

#: The most Magnus pieces one sample interval is cut into before the run says so.
MAX_SUBSTEPS = 4096
#: A sampled-data run shows at least this many output points (intersample ripple).
MIN_POINTS = 1000
_C = math.sqrt(3.0) / 6.0


@dataclass(frozen=True, eq=False)
class SampledData:
    """Sampled-data simulation: the controller at t_k = k·Ts, u held (zero-order hold).

    Attributes
    ----------
    sample_time
        Ts in seconds (finite, > 0).
    plant
        The continuous plant the held u drives. None: the controller's own model, which
        must then be continuous (the spec's continuous gains, held). The seam for a
        discretised spec: its discrete model carries the gains, this the continuous plant.
    """

    sample_time: float
    plant: LPVModel | None = None

    def __post_init__(self) -> None:
        Ts = self.sample_time
        if isinstance(Ts, bool) or not (isinstance(Ts, float | int) and math.isfinite(Ts)):
            raise UsageError(f"the sample time must be a number, got {Ts!r}", option="sample_time")
        if Ts <= 0:
            raise UsageError(f"the sample time must be > 0 s, got {Ts:g}", option="sample_time")
        if self.plant is not None and not self.plant.domain.is_continuous:
            raise UnsupportedDomain(
                "sampled data: the plant that the held input drives must be continuous; "
                f"this one is {self.plant.domain.describe()}"
            )


@dataclass(frozen=True)
class HeldRun:
    """How a held-input run is made: its sample time and which side is discrete."""

    sample_time: float
    plant_discrete: bool  # the plant is a difference equation
    controller_discrete: bool  # z updates at samples (else it integrates)

    @property
    def method(self) -> str:
        """The solver name shown in the stats."""
        if self.plant_discrete:
            return "difference equation"
        return "zero-order hold, Magnus 4 (Gauss points)"


def batched_expm(omega: np.ndarray) -> np.ndarray:
    """Exp of every matrix of a stack (M, r, r): Taylor degree 12 after scaling to norm ≤ ½.

    The truncation error is below ½¹³/13! ≈ 2e-14 of the scaled norm; each of the s
    squarings (2^s ≥ 2‖Ω‖) adds round-off of the order of the product's.
    """
    M, r, _ = omega.shape
    norm = np.abs(omega).sum(axis=2).max(axis=1)  # ∞-norm
    s = np.maximum(0, np.ceil(np.log2(np.maximum(norm, 1e-300) / 0.5))).astype(int)
    X = omega / np.ldexp(1.0, s)[:, None, None]
    eye = np.broadcast_to(np.eye(r), (M, r, r))
    E = eye + X / 12.0
    for k in range(11, 0, -1):  # Horner: I + X/1 (I + X/2 (... (I + X/12)))
        E = eye + (X @ E) / k
    for i in range(int(s.max(initial=0))):
        mask = s > i
        E[mask] = E[mask] @ E[mask]
    return E


@dataclass
class _Plan:
    """Where the state marches: sample times, their pieces and the piece transitions."""

    samples: np.ndarray  # t_k, the controller's instants (K + 1,)
    piece_of: list[list[int]] = field(default_factory=list)  # interval k → its pieces
    ends: np.ndarray = field(default_factory=lambda: np.empty(0))  # end time of each piece
    phi: np.ndarray = field(default_factory=lambda: np.empty((0, 0, 0)))
    refined_out: int = 0  # intervals that reached MAX_SUBSTEPS
    discrete: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)  # A_k, B_k
    discrete_stop: str | None = None  # why the difference equation ends before t_end
    disturb: np.ndarray | None = None  # Bw_k w_k of a discrete plant (K, n); None: w ≡ 0


class _Generator:
    """𝒢(t) of w = [x; z; u; 1] for a continuous plant with u held."""

    def __init__(self, dyn: Dynamics, how: HeldRun) -> None:
        self.dyn = dyn
        sys = dyn.sys
        n, nz, m = dyn.n, dyn.nz, dyn.m
        self.size = n + nz + m + 1
        self.n, self.nz, self.m = n, nz, m
        base = np.zeros((self.size, self.size))
        base[:n, n : n + nz] = sys.E_pz
        if not how.controller_discrete:
            base[n : n + nz, :n] = sys.G
            base[n : n + nz, n : n + nz] = sys.F
            base[n : n + nz, -1] = sys.h
        self.base = base

    def __call__(self, t: np.ndarray, clamp: np.ndarray) -> np.ndarray:
        """𝒢 at many times (M,), θ read at min(t, clamp) (left limits at jumps)."""
        A, B = plant_along(self.dyn, np.minimum(t, clamp))
        n, m = self.n, self.m
        out = np.broadcast_to(self.base, (t.size, self.size, self.size)).copy()
        out[:, :n, :n] = A
        out[:, :n, n + self.nz : n + self.nz + m] = B
        if self.dyn.scenario.w is not None:  # Bw(θ(t)) w(t) enters as the constant column
            tc = np.minimum(t, clamp)
            out[:, :n, -1] = disturbance_vector(self.dyn, tc, self.dyn.scenario.signals.on(tc))
        return out


def plant_along(dyn: Dynamics, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A(θ(t)), B(θ(t)) of the simulated plant at many times, (M, n, n) and (M, n, m).

    ``plant: true`` evaluates the model at θ as given; ``polytopic`` Σα_i A_i, Σα_i B_i
    with α of eq. (8) at θ clipped to the box. :class:`Singular` where the model is not
    finite (the first such time).
    """
    theta = dyn.scenario.signals.on(t)
    if dyn.scenario.plant != "true":
        alpha = dyn.model.polytope.alpha(dyn.xi(np.clip(theta, dyn.lower, dyn.upper)))
        return (
            np.einsum("Mi,ijk->Mjk", alpha, dyn.plant_Av),
            np.einsum("Mi,ijk->Mjk", alpha, dyn.plant_Bv),
        )
    try:  # the model's compiled evaluator, on every point at once
        return (
            dyn.plant.evaluate("A", theta, check_box=False),
            dyn.plant.evaluate("B", theta, check_box=False),
        )
    except ModelError:  # some point is a pole: find the first, point by point
        pass
    A = np.empty((t.size, dyn.n, dyn.n))
    B = np.empty((t.size, dyn.n, dyn.m))
    with np.errstate(all="ignore"):
        for j, th in enumerate(theta):
            A[j], B[j] = dyn.plant_at(float(t[j]), th)
    return A, B


def _transitions(
    gen: _Generator, starts: np.ndarray, ends: np.ndarray, clamps: np.ndarray, J: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per piece: the J substep transitions (flattened) and their product over the piece."""
    reps = J.astype(int)
    a = np.repeat(starts, reps)
    h = np.repeat((ends - starts) / J, reps)
    j = np.concatenate([np.arange(r) for r in reps]) if reps.size else np.empty(0)
    a = a + j * h
    c = np.repeat(clamps, reps)
    G = gen(np.concatenate([a + (0.5 - _C) * h, a + (0.5 + _C) * h]), np.concatenate([c, c]))
    G1, G2 = G[: a.size], G[a.size :]
    omega = (h / 2)[:, None, None] * (G1 + G2) + (math.sqrt(3.0) / 12.0) * (h**2)[:, None, None] * (
        G2 @ G1 - G1 @ G2
    )
    phi = batched_expm(omega)
    first = np.concatenate([[0], np.cumsum(reps)[:-1]]).astype(int)
    prod = phi[first].copy() if reps.size else np.empty((0, gen.size, gen.size))
    for q in range(1, int(reps.max(initial=1))):  # every piece's q-th substep at once
        sel = reps > q
        prod[sel] = phi[first[sel] + q] @ prod[sel]
    return phi, prod


def _sample_times(how: HeldRun, t_end: float) -> tuple[np.ndarray, list[float]]:
    """The controller's instants t_k = k·Ts up to t_end, and the interval bounds.

    A continuous plant also runs the tail after the last sample, u still held.
    """
    Ts = how.sample_time
    K = int(math.floor(t_end / Ts * (1 + 1e-12)))
    samples = np.arange(K + 1) * Ts
    bounds = list(samples)
    if not how.plant_discrete and t_end - samples[-1] > 1e-9 * Ts:
        bounds.append(t_end)
    return samples, bounds


def _plan(
    dyn: Dynamics,
    how: HeldRun,
    bounds: Sequence[float],
    switches: Sequence[float],
    substeps: int,
) -> _Plan:
    """The transitions of the intervals between consecutive ``bounds`` (one chunk).

    A discrete plant: A(θ[k]), B(θ[k]) at each bound but the last, up to a pole. A
    continuous one: the pieces between bounds and θ's jumps, each refined to rtol/atol;
    with ``substeps`` > 1 the run records the state inside each interval too, so its
    substep transitions are kept, else one product per piece.
    """
    plan = _Plan(samples=np.asarray(bounds))
    if how.plant_discrete:
        times = np.asarray(bounds[:-1])
        try:
            A, B = plant_along(dyn, times) if times.size else (None, None)
        except Singular as exc:
            plan.discrete_stop = _singular_text(dyn, exc)
            times = times[times < exc.t]
            A, B = plant_along(dyn, times) if times.size else (None, None)
        if A is not None and B is not None:
            plan.discrete = list(zip(A, B, strict=True))
            if dyn.scenario.w is not None:
                plan.disturb = disturbance_vector(dyn, times, dyn.scenario.signals.on(times))
        return plan
    cuts = [s for s in switches if bounds[0] < s < bounds[-1]]
    if not cuts and substeps == 1:  # the common chunk: one piece per interval, products only
        return _plan_plain(dyn, how, plan)
    starts: list[float] = []
    ends: list[float] = []
    clamps: list[float] = []
    for k, (a, b) in enumerate(zip(bounds[:-1], bounds[1:], strict=True)):
        inner = [s for s in cuts if a < s < b]
        pts = [a, *inner, b]
        plan.piece_of.append([])
        for p0, p1 in zip(pts[:-1], pts[1:], strict=True):
            plan.piece_of[k].append(len(starts))
            starts.append(p0)
            ends.append(p1)
            clamps.append(float(np.nextafter(p1, -np.inf)) if p1 in inner else math.inf)
    gen = _Generator(dyn, how)
    s_arr, e_arr, c_arr = np.array(starts), np.array(ends), np.array(clamps)
    J = np.full(s_arr.size, max(1, (substeps + 1) // 2), dtype=float)
    rtol, atol = dyn.scenario.solver.rtol, dyn.scenario.solver.atol
    final_phi: list[list[np.ndarray]] = [[] for _ in starts]
    todo = np.arange(s_arr.size)
    while todo.size:
        _, coarse = _transitions(gen, s_arr[todo], e_arr[todo], c_arr[todo], J[todo])
        fine_sub, fine = _transitions(gen, s_arr[todo], e_arr[todo], c_arr[todo], 2 * J[todo])
        err = np.abs(coarse - fine).max(axis=(1, 2))
        met = err <= rtol * np.abs(fine).max(axis=(1, 2)) + atol
        ok = met | (2 * J[todo] >= MAX_SUBSTEPS)
        offset = 0
        for i, p in enumerate(todo):
            r = int(2 * J[p])
            if ok[i]:
                keep = substeps > 1
                final_phi[p] = list(fine_sub[offset : offset + r]) if keep else [fine[i]]
                plan.refined_out += int(not met[i])
            offset += r
        todo = todo[~ok]
        J[todo] *= 2
    flat_ends: list[float] = []
    flat_phi: list[np.ndarray] = []
    for pc in range(s_arr.size):
        r = len(final_phi[pc])
        h = (e_arr[pc] - s_arr[pc]) / r
        flat_ends.extend(s_arr[pc] + h * np.arange(1, r + 1))
        flat_ends[-1] = float(e_arr[pc])
        flat_phi.extend(final_phi[pc])
    plan.ends = np.array(flat_ends)
    plan.phi = np.array(flat_phi) if flat_phi else np.empty((0, gen.size, gen.size))
    # regroup: interval k → its substeps (indices into ends/phi)
    counts = [len(f) for f in final_phi]
    first = np.concatenate([[0], np.cumsum(counts)]).astype(int)
    plan.piece_of = [
        [q for p in pieces for q in range(first[p], first[p + 1])] for pieces in plan.piece_of
    ]
    return plan


def _plan_plain(dyn: Dynamics, how: HeldRun, plan: _Plan) -> _Plan:
    """:func:`_plan` of a chunk without jumps or inner outputs: one product per interval."""
    gen = _Generator(dyn, how)
    a, b = plan.samples[:-1], plan.samples[1:]
    clamp = np.full(a.size, math.inf)
    rtol, atol = dyn.scenario.solver.rtol, dyn.scenario.solver.atol
    phi = np.empty((a.size, gen.size, gen.size))
    J = np.ones(a.size)
    todo = np.arange(a.size)
    while todo.size:
        _, coarse = _transitions(gen, a[todo], b[todo], clamp[todo], J[todo])
        _, fine = _transitions(gen, a[todo], b[todo], clamp[todo], 2 * J[todo])
        err = np.abs(coarse - fine).max(axis=(1, 2))
        met = err <= rtol * np.abs(fine).max(axis=(1, 2)) + atol
        ok = met | (2 * J[todo] >= MAX_SUBSTEPS)
        phi[todo[ok]] = fine[ok]
        plan.refined_out += int(np.count_nonzero(ok & ~met))
        todo = todo[~ok]
        J[todo] *= 2
    plan.phi, plan.ends = phi, b.copy()
    plan.piece_of = [[k] for k in range(a.size)]
    return plan


class _Record:
    """The samples of a held run as it marches, stacked into arrays chunk by chunk."""

    KEYS = ("s", "u", "alpha", "raw", "u_d", "residual")

    def __init__(self) -> None:
        self.t: list[float] = []
        self.rows: dict[str, list[np.ndarray]] = {k: [] for k in self.KEYS}
        self.done: dict[str, list[np.ndarray]] = {k: [] for k in (*self.KEYS, "t")}

    def add(self, t: float, s: np.ndarray, law: tuple[np.ndarray, ...]) -> None:
        self.t.append(t)
        for key, value in zip(self.KEYS, (s, *law), strict=True):
            self.rows[key].append(value)

    def flush(self) -> None:
        """Stack what was added since the last flush (small lists, one array each)."""
        if not self.t:
            return
        self.done["t"].append(np.array(self.t))
        self.t = []
        for key in self.KEYS:
            self.done[key].append(np.array(self.rows[key]))
            self.rows[key] = []

    def add_block(self, t: np.ndarray, columns: Sequence[np.ndarray]) -> None:
        """Many samples at once: t (M,) and one (M, ·) array per key, in KEYS order."""
        self.flush()
        self.done["t"].append(np.asarray(t, dtype=float))
        for key, value in zip(self.KEYS, columns, strict=True):
            self.done[key].append(value)

    def array(self, key: str) -> np.ndarray:
        """Every sample of ``key`` so far (after :meth:`flush`)."""
        return np.concatenate(self.done[key])

    @property
    def empty(self) -> bool:
        return not self.t and not self.done["t"]


class _Law:
    """The controller at one sample: α (measured, estimated or nearest), u_d and u."""

    def __init__(self, dyn: Dynamics, how: HeldRun) -> None:
        self.dyn = dyn
        self.plant_shift = np.eye(dyn.n) if how.plant_discrete else 0.0 * np.eye(dyn.n)
        self.model_shift = np.eye(dyn.n) if not dyn.model.domain.is_continuous else 0.0
        self.switches = 0
        self.pre: tuple[np.ndarray, ...] | None = None
        self.zeros = np.zeros(dyn.N)

    def prepare(self, times: np.ndarray) -> None:
        """Measured α, K(α), L(α) and u_d at these sample times at once (they depend on t)."""
        dyn = self.dyn
        self.pre = None
        if dyn.mode != "measured" or not times.size:
            return
        M, m, n = times.size, dyn.m, dyn.n
        theta_c = np.clip(dyn.scenario.signals.on(times), dyn.lower, dyn.upper)
        alpha = dyn.model.polytope.alpha(dyn.xi(theta_c))
        c = alpha @ dyn.sys.d
        u_d, res = np.zeros((M, m)), np.zeros(M)
        if dyn.sys.u_d == "model":
            try:
                A = dyn.plant.evaluate("A", theta_c, check_box=False) - self.plant_shift
                B = dyn.plant.evaluate("B", theta_c, check_box=False)
            except ModelError:
                return  # the point-by-point law says where
            ax = A @ dyn.x_d
            u_d = -np.einsum("Mkn,Mn->Mk", np.linalg.pinv(B), ax)
            r = np.linalg.norm(ax + np.einsum("Mnk,Mk->Mn", B, u_d), axis=1)
            scale = np.linalg.norm(ax, axis=1)
            res = np.divide(r, scale, out=np.zeros(M), where=scale > 0)
            c = c + u_d
        Ka = (alpha @ dyn.K_flat).reshape(M, m, n)
        La = (alpha @ dyn.L_flat).reshape(M, m, dyn.nz)
        self.pre = (alpha, Ka, La, c, u_d, res)

    def alpha(self, t: float, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dyn = self.dyn
        if dyn.mode == "measured":
            theta_c = np.clip(dyn.theta(t), dyn.lower, dyn.upper)
            return dyn.eq8(theta_c), np.zeros(dyn.N)
        raw = 1.0 - dyn.distances(s)
        if dyn.mode == "estimated":
            alpha, _, raw = dyn.estimate(s, False)
            return alpha, raw
        if dyn.held is None:
            dyn.hold_nearest(s, switched=False)
        elif dyn.switch_gap(t, s) > 0:
            dyn.hold_nearest(s, switched=True)
            self.switches += 1
        return (np.arange(dyn.N) == dyn.held).astype(float), raw

    def ud(self, t: float, alpha: np.ndarray) -> tuple[np.ndarray, float]:
        """u_d of x_d = A x_d + B u_d (discrete) or 0 = A x_d + B u_d, and its residual."""
        dyn = self.dyn
        if dyn.sys.u_d == "model":
            theta_c = np.clip(dyn.theta(t), dyn.lower, dyn.upper)
            A, B = dyn.plant_at(t, theta_c)
            A = A - self.plant_shift
        else:
            A = np.tensordot(alpha, dyn.Av, axes=1) - self.model_shift
            B = np.tensordot(alpha, dyn.Bv, axes=1)
        ax = A @ dyn.x_d
        u_d = np.linalg.lstsq(B, -ax, rcond=None)[0]
        scale = float(np.linalg.norm(ax))
        return u_d, (float(np.linalg.norm(ax + B @ u_d)) / scale if scale > 0 else 0.0)

    def __call__(self, t: float, s: np.ndarray, k: int | None = None) -> tuple[np.ndarray, ...]:
        """U at one sample (k: its row in :meth:`prepare`), with α, eq. (28), u_d, residual."""
        dyn, sys, n = self.dyn, self.dyn.sys, self.dyn.n
        if self.pre is not None and k is not None:
            alpha, Ka, La, c, u_d, res = (a[k] for a in self.pre)
            u = c[:] - Ka @ s[:n] + La @ s[n:]
            if dyn.sat is not None:
                u = np.clip(u, dyn.sat[0], dyn.sat[1])
            return u, alpha, self.zeros, u_d, res[None]
        alpha, raw = self.alpha(t, s)
        Ka = (alpha @ dyn.K_flat).reshape(dyn.m, n)
        La = (alpha @ dyn.L_flat).reshape(dyn.m, dyn.nz)
        c = alpha @ sys.d
        u_d, res = np.zeros(dyn.m), 0.0
        if sys.u_d != "none":
            u_d, res = self.ud(t, alpha)
            c = c + u_d
        u = c - Ka @ s[:n] + La @ s[n:]
        if dyn.sat is not None:
            u = np.clip(u, dyn.sat[0], dyn.sat[1])
        return u, alpha, raw, u_d, np.array([res])


#: Sample intervals planned and marched at once: bounds the memory of a long run.
CHUNK = 4096


def march(
    dyn: Dynamics, how: HeldRun, t_end: float, switches: Sequence[float]
) -> tuple[_Record, str | None, dict[str, int]]:
    """Run the held-input closed loop to t_end: the samples, why it stopped, counts."""
    sc = dyn.scenario
    law = _Law(dyn, how)
    rec = _Record()
    samples, bounds = _sample_times(how, t_end)
    intervals = len(bounds) - 1
    substeps = 1 if how.plant_discrete else max(1, math.ceil(MIN_POINTS / max(intervals, 1)))
    s = np.concatenate([sc.x0, dyn.sys.z0])
    scale = 1e12 * max(1.0, float(np.max(np.abs(sc.x0))), float(np.max(np.abs(dyn.x_d))))
    counts = {"steps": 0, "switches": 0, "refined_out": 0}
    stopped: str | None = None
    last: tuple[np.ndarray, ...] | None = None
    for k0 in range(0, intervals, CHUNK):
        k1 = min(intervals, k0 + CHUNK)
        try:
            plan = _plan(dyn, how, bounds[k0 : k1 + 1], switches, substeps)
        except Singular as exc:
            stopped = _singular_text(dyn, exc)
            break
        counts["refined_out"] += plan.refined_out
        law.prepare(np.asarray(bounds[k0 : k1 + 1]))
        run_chunk = _march_linear if _is_linear(dyn, how, law, plan, substeps) else _march_chunk
        s, stopped, last = run_chunk(dyn, how, law, plan, s, (k0, k1, scale), rec, counts)
        rec.flush()
        if stopped is not None:
            break
    if stopped is None and math.isfinite(float(np.abs(s).max(initial=0.0))):
        t_last = float(bounds[-1])
        tail = not how.plant_discrete and t_last > float(samples[-1])
        try:  # the last point: u computed there, or still held on the tail
            rec.add(t_last, s, last if tail and last is not None else law(t_last, s))
        except Singular as exc:
            stopped = _singular_text(dyn, exc)
    if rec.empty:
        zero = (np.zeros(dyn.m), np.zeros(dyn.N), np.zeros(dyn.N), np.zeros(dyn.m), np.zeros(1))
        rec.add(0.0, s, zero)
    rec.flush()
    counts["switches"] = law.switches
    return rec, stopped, counts


def _is_linear(dyn: Dynamics, how: HeldRun, law: _Law, plan: _Plan, substeps: int) -> bool:
    """Whether each interval is s_k+1 = M_k s_k + b_k with M_k, b_k known in advance.

    So it is with measured α (it depends on t only), no saturation, one transition per
    interval and no outputs inside it.
    """
    if law.pre is None or dyn.sat is not None or substeps > 1:
        return False
    if how.plant_discrete:
        return len(plan.discrete) == plan.samples.size - 1
    return not how.controller_discrete and all(len(p) == 1 for p in plan.piece_of)


def _march_linear(
    dyn: Dynamics,
    how: HeldRun,
    law: _Law,
    plan: _Plan,
    s: np.ndarray,
    span: tuple[int, int, float],
    rec: _Record,
    counts: dict[str, int],
) -> tuple[np.ndarray, str | None, tuple[np.ndarray, ...] | None]:
    """:func:`_march_chunk` for a linear chunk: the maps built at once, one product a sample.

    u_k = c_k + G_k s_k with G_k = [−K(α_k), L(α_k)]; then s_k+1 = M_k s_k + b_k.
    """
    sys, n = dyn.sys, dyn.n
    k0, k1, scale = span
    assert law.pre is not None
    count = k1 - k0
    alpha, Ka, La, c, u_d, res = (a[:count] for a in law.pre)
    G = np.concatenate([-Ka, La], axis=2)  # (M, m, n + nz)
    ns = s.size
    if how.plant_discrete:
        A = np.array([a for a, _ in plan.discrete])
        B = np.array([b for _, b in plan.discrete])
        top = np.concatenate([A, np.broadcast_to(sys.E_pz, (count, n, ns - n))], axis=2)
        bottom = np.broadcast_to(np.hstack([sys.G, sys.F]), (count, ns - n, ns))
        Mss = np.concatenate([top, bottom], axis=1)
        Msu = np.concatenate([B, np.zeros((count, ns - n, B.shape[2]))], axis=1)
        Ms1 = np.broadcast_to(np.concatenate([np.zeros(n), sys.h]), (count, ns))
        if plan.disturb is not None:  # x[k+1] = … + Bw_k w_k
            Ms1 = Ms1.copy()
            Ms1[:, :n] += plan.disturb[:count]
    else:
        phi = plan.phi[[p[0] for p in plan.piece_of]]
        Mss, Msu, Ms1 = phi[:, :ns, :ns], phi[:, :ns, ns:-1], phi[:, :ns, -1]
    M = Mss + Msu @ G
    b = np.einsum("Mij,Mj->Mi", Msu, c) + Ms1
    S = np.empty((count, ns))
    with np.errstate(all="ignore"):  # a diverging loop is cut at its scale below
        for k in range(count):
            S[k] = s
            s = M[k] @ s + b[k]
    sizes = np.abs(S).max(axis=1)
    bad = np.flatnonzero(~(sizes <= scale))
    end = int(bad[0]) if bad.size else count
    U = c[:end] + np.einsum("Mij,Mj->Mi", G[:end], S[:end])
    zeros = np.zeros((end, dyn.N))
    rec.add_block(plan.samples[:end], [S[:end], U, alpha[:end], zeros, u_d[:end], res[:end, None]])
    counts["steps"] += end
    held = (U[-1], alpha[end - 1], zeros[-1], u_d[end - 1], res[end - 1 : end]) if end else None
    if bad.size:
        t_bad = float(plan.samples[end])
        return (
            S[end],
            f"the state grew beyond {scale:.3g} at t = {t_bad:.6g}: the closed loop "
            "diverged; the run stopped there.",
            held,
        )
    limit = dyn.max_evaluations
    if limit is not None and counts["steps"] > limit:
        return s, f"the run used its budget of {limit} samples; the trajectory is partial.", held
    if dyn.should_stop is not None and dyn.should_stop():
        return s, "the run was stopped by its time limit; the trajectory is partial.", held
    return s, None, held


def _march_chunk(
    dyn: Dynamics,
    how: HeldRun,
    law: _Law,
    plan: _Plan,
    s: np.ndarray,
    span: tuple[int, int, float],
    rec: _Record,
    counts: dict[str, int],
) -> tuple[np.ndarray, str | None, tuple[np.ndarray, ...] | None]:
    """March intervals k0..k1 of one plan: (the state after, why it stopped, the last law)."""
    sys, n = dyn.sys, dyn.n
    k0, k1, scale = span
    limit = dyn.max_evaluations
    held: tuple[np.ndarray, ...] | None = None
    for k in range(k0, k1):
        local = k - k0
        t_k = float(plan.samples[local])
        size = float(np.abs(s).max(initial=0.0))
        if not math.isfinite(size) or size > scale:
            why = f"the state grew beyond {scale:.3g} at t = {t_k:.6g}: the closed loop diverged"
            return s, why + "; the run stopped there.", held
        if limit is not None and counts["steps"] >= limit:
            why = f"the run used its budget of {limit} samples; the trajectory is partial."
            return s, why, held
        if dyn.should_stop is not None and k % 64 == 0 and dyn.should_stop():
            return s, "the run was stopped by its time limit; the trajectory is partial.", held
        if how.plant_discrete and local >= len(plan.discrete):
            return s, plan.discrete_stop, held
        try:
            held = law(t_k, s, local)
        except Singular as exc:
            return s, _singular_text(dyn, exc), held
        rec.add(t_k, s, held)
        x, z, u = s[:n], s[n:], held[0]
        counts["steps"] += 1
        if how.plant_discrete:
            A, B = plan.discrete[local]
            s = np.concatenate([A @ x + B @ u + sys.E_pz @ z, sys.F @ z + sys.G @ x + sys.h])
            if plan.disturb is not None:
                s[:n] += plan.disturb[local]
            continue
        w = np.concatenate([s, u, [1.0]])
        pieces = plan.piece_of[local]
        for q in pieces:
            w = plan.phi[q] @ w
            if q != pieces[-1]:
                rec.add(float(plan.ends[q]), w[: s.size].copy(), held)
        if how.controller_discrete:
            w[n : s.size] = sys.F @ z + sys.G @ x + sys.h
        s = w[: s.size].copy()
    return s, None, held


def _singular_text(dyn: Dynamics, exc: Singular) -> str:
    from lpvtool.simulate.events import fmt_theta

    return (
        f"plant: true could not be evaluated at t = {exc.t:.9g} "
        f"({fmt_theta(dyn.plant.parameter_names, exc.theta, dyn.width)}): {exc.detail}. "
        "The run stopped before; the trajectory is partial."
    )


def held_run(
    dyn: Dynamics,
    scenario: Scenario,
    mode: Scheduling,
    how: HeldRun,
    *,
    dens: Sequence[Denominator],
) -> Trajectory:
    """One scheduling mode of a scenario with u held between samples, measured."""
    from lpvtool.numerics.arrays import readonly
    from lpvtool.simulate import findings

    T = scenario.t_final
    n = dyn.n
    notes: list[str] = []
    warnings: list[str] = []
    grid = np.linspace(0.0, T, findings.SCAN_POINTS)
    theta_grid = scenario.signals.on(grid)
    t_end, stopped = findings.singular_stop(dyn, scenario, dens, grid, theta_grid)
    switches = [s for s in jump_times(scenario, T) if s < t_end]  # θ's and w's
    dyn.held = None
    rec, halted, counts = march(dyn, how, t_end, switches)
    stopped = stopped or halted
    t = rec.array("t")
    Y = rec.array("s")
    u = rec.array("u")
    alpha = rec.array("alpha")
    # θ(t) itself is continuous: its box crossings come from the scan, as found
    from lpvtool.simulate.events import box_crossings

    t_stop = float(t[-1]) if stopped is not None else T
    scan = [
        c
        for c in box_crossings(scenario.signals, dyn.lower, dyn.upper, grid, theta_grid)
        if c <= t_stop
    ]
    intervals, crossing_times = findings.box_report(
        dyn, scenario, (switches, scan), grid, theta_grid, t_stop, notes, warnings
    )
    if counts["refined_out"]:
        warnings.append(
            f"{counts['refined_out']} sample interval(s) did not reach rtol = "
            f"{scenario.solver.rtol:g} in {MAX_SUBSTEPS} Magnus pieces (θ(t) varies too fast "
            "within a sample); the trajectory is less accurate there"
        )
    if stopped is not None:
        warnings.append(stopped)
    residual = rec.array("residual").ravel()
    ud_inexact = dyn.sys.u_d != "none" and bool((residual > scenario.steady_state_tol).any())
    if ud_inexact:
        warnings.append(findings.ud_warning(dyn, scenario, t, residual))
    raw = rec.array("raw") if mode != "measured" else None
    if raw is not None:
        notes.extend(findings.estimate_notes(scenario, mode, t, raw, alpha))
    out = {"u": u, "alpha": alpha}
    goal, input_range = findings.run_checks(
        dyn, scenario, t, Y[:, :n], out, stopped is not None, intervals, ud_inexact
    )
    warnings.extend(w for w in (input_range[1], goal[1]) if w is not None)
    x_d_for_metrics = scenario.x_d if scenario.controller != "regulation" else None
    stats = SolverStats(
        method=how.method,
        nfev=counts["steps"],
        njev=0,
        nlu=0,
        status=0 if stopped is None else -1,
        message="the run reached t_final" if stopped is None else "stopped early",
        segments=len(switches) + 1,
        steps=int(t.size),
    )
    return Trajectory(
        scheduling=mode,
        alpha_variant=scenario.alpha if mode == "estimated" else None,
        t=readonly(t),
        x=readonly(Y[:, :n]),
        u=readonly(u),
        theta=readonly(scenario.signals.on(t)),
        alpha=readonly(alpha),
        alpha_estimate=None if raw is None else readonly(raw),
        controller_states=readonly(Y[:, n:]),
        box_intervals=intervals,
        crossing_times=crossing_times,
        stopped=stopped,
        stats=stats,
        metrics=trajectory_metrics(t, Y[:, :n], u, x_d_for_metrics, intervals),
        notes=tuple(notes),
        warnings=tuple(warnings),
        u_d=None if dyn.sys.u_d == "none" else readonly(rec.array("u_d")),
        goal=goal[0],
        input_range=input_range[0],
        ud_inexact=ud_inexact,
        gain=measure_gain(dyn, t, Y, u, scenario.signals.on(t), discrete=how.plant_discrete),
    )


def held_note(how: HeldRun, scenario: Scenario, plant: LPVModel) -> str:
    """What a held run is, for the scenario's notes."""
    if how.plant_discrete:
        return (
            f"discrete plant (Ts = {how.sample_time:g} s): x[k+1] = A(θ[k])x[k] + B(θ[k])u[k] "
            "with θ[k] = θ(k·Ts) of the scenario's θ(t)"
            + (
                "; x_d is the discrete equilibrium x_d = A x_d + B u_d"
                if scenario.controller == "tracking2"
                else ""
            )
            + (
                "; its matrices are a cover of the exact ones within a rigorous remainder, "
                "and the difference equation runs the cover itself (sampled data runs the "
                "continuous plant)"
                if plant.remainder is not None
                else ""
            )
        )
    return (
        f"sampled data (Ts = {how.sample_time:g} s): the controller runs at t_k = k·Ts on "
        "x(t_k) and θ(t_k); u is held by a zero-order hold and the continuous plant is "
        "integrated between samples ("
        + (
            "discrete controller states, updated at samples"
            if how.controller_discrete
            else "its gains are the continuous design's, held"
        )
        + f"; {how.method}, each interval halved to rtol = {scenario.solver.rtol:g})"
    )


def held_mode(model: LPVModel, plant: LPVModel, sampled: SampledData | None) -> HeldRun | None:
    """How the run is made: None for the continuous ODE; refuses what cannot run held.

    A discrete plant runs as a difference equation (its controller's model must be
    discrete with the same Ts). With ``sampled`` the plant must be continuous; the
    controller's model is continuous (gains held) or discrete at the same Ts.
    """
    what = "simulation"
    if sampled is None:
        if plant.domain.is_continuous and model.domain.is_continuous:
            return None
        Ts = plant.domain.sample_time
        if Ts is None or model.domain != plant.domain:
            raise UnsupportedDomain(
                f"{what}: the controller's model is {model.domain.describe()} and the plant "
                f"{plant.domain.describe()}; for a continuous plant with a discrete "
                "controller, simulate sampled data (a sample time)"
            )
        return HeldRun(Ts, plant_discrete=True, controller_discrete=True)
    if not plant.domain.is_continuous:
        raise UnsupportedDomain(
            f"{what}: sampled data holds u on a continuous plant; this plant is "
            f"{plant.domain.describe()} (it is already sampled: simulate it without a "
            "sample time)"
        )
    Ts = float(sampled.sample_time)
    if not model.domain.is_continuous:
        Tm = model.domain.sample_time
        assert Tm is not None
        if abs(Tm - Ts) > 1e-12 * Ts:
            raise UnsupportedDomain(
                f"{what}: the controller was designed at Ts = {Tm:g} s, not at the sample "
                f"time {Ts:g} s asked for"
            )
        return HeldRun(Ts, plant_discrete=False, controller_discrete=True)
    return HeldRun(Ts, plant_discrete=False, controller_discrete=False)
