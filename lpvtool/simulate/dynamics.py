"""The closed loop's right-hand side, its analytic Jacobian and the output law, with caches.

θ(t) depends on t only, so everything that depends on θ is cached per time point; in the
measured, unsaturated case the closed loop is affine in the state and its right-hand
side is one matrix-vector product. The matrices are compiled once (never ``subs``):
from the exact entries' coefficients (:mod:`lpvtool.numerics.exact_code`) when the
model has them, else by sympy ``lambdify``.

The controller may be scheduled on other coordinates than the plant's parameters
(declared ``scheduling:`` variables or ``--cover``): then α = α(ξ(θ)) of eq. (8) over the
controller's box, while the plant is evaluated at θ.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from lpvtool.errors import ModelError
from lpvtool.plant.model import LPVModel
from lpvtool.simulate.closed_loop import ClosedLoop, least_squares_ud
from lpvtool.spec.scenarios import AlphaVariant, Scenario, Scheduling

__all__ = [
    "NEAREST_HYSTERESIS",
    "BudgetExhausted",
    "Dynamics",
    "Singular",
    "StateOverflow",
    "plant_functions",
]


class Singular(Exception):
    """The symbolic plant cannot be evaluated at a time (a pole of the model)."""

    def __init__(self, t: float, theta: np.ndarray, detail: str) -> None:
        super().__init__(detail)
        self.t = t
        self.theta = theta
        self.detail = detail


class StateOverflow(Exception):
    """The state is no longer a finite float: the integration cannot go on."""

    def __init__(self, t: float) -> None:
        super().__init__(f"the state is not finite at t = {t:.6g}")
        self.t = t


class BudgetExhausted(Exception):
    """The run used its right-hand-side budget, or its caller asked it to stop."""

    def __init__(self, t: float, why: str) -> None:
        super().__init__(f"{why} at t = {t:.6g}")
        self.t = t
        self.why = why


#: The hysteresis of ``nearest`` (eq. 29): the held vertex i gives way to j only when
#: ‖x_j − x‖ < (1 − h)‖x_i − x‖, so that the vertex held is piecewise constant and the
#: integrator never sees α chatter on the surface ‖x_i − x‖ = ‖x_j − x‖.
NEAREST_HYSTERESIS = 1e-2


@dataclass
class _AtTime:
    """Everything that depends on t only (cached per time point)."""

    theta: np.ndarray
    alpha: np.ndarray  # eq. (8) at θ clipped to the box
    A: np.ndarray | None  # the simulated plant; None where the model is singular
    B: np.ndarray | None
    singular: Singular | None
    K: np.ndarray | None = None  # measured scheduling: K(α), L(α), Σα d + u_d
    L: np.ndarray | None = None
    c: np.ndarray | None = None
    M: np.ndarray | None = None  # affine closed loop ds = M s + b (measured, no saturation)
    b: np.ndarray | None = None
    bw: np.ndarray | None = None  # Bw(θ(t)) w(t) of the scenario's disturbance; None: w ≡ 0


class Dynamics:
    """Right-hand side, analytic Jacobian and output signals of one run."""

    def __init__(
        self,
        model: LPVModel,
        system: ClosedLoop,
        scenario: Scenario,
        mode: Scheduling,
        plant_fns: tuple[Callable[..., Any], Callable[..., Any]],
        *,
        plant: LPVModel | None = None,
        schedule: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        """``model`` is the controller's (its vertices); ``plant`` the plant in θ (default: it).

        ``schedule`` maps θ (M, q) to the controller's coordinates ξ; None means ξ = θ.
        """
        self.sys = system
        self.scenario = scenario
        self.mode = mode
        self.variant: AlphaVariant | None = scenario.alpha if mode == "estimated" else None
        plant = plant if plant is not None else model
        box = plant.polytope  # θ's box: box exits, clipping
        self.lower = np.asarray(box.lower, dtype=float)
        self.upper = np.asarray(box.upper, dtype=float)
        self.width = self.upper - self.lower
        poly = model.polytope  # the controller's box: α of eq. (8)
        self.c_lower = np.asarray(poly.lower, dtype=float)
        self.c_upper = np.asarray(poly.upper, dtype=float)
        self.c_width = self.c_upper - self.c_lower
        self.schedule = schedule
        self.N = poly.n_vertices
        self.Av = model.at_vertices("A")
        self.Bv = model.at_vertices("B")
        self.n = self.Av.shape[1]
        self.m = self.Bv.shape[2]
        self.nz = system.F.shape[0]
        self.A_fn, self.B_fn = plant_fns
        self.theta_fn = scenario.signals.scalar
        self.x_d = scenario.x_d if scenario.x_d is not None else np.zeros(self.n)
        self.sat = scenario.saturation
        self.bottom = np.hstack([system.G, system.F])
        self.M_template = np.vstack([np.zeros((self.n, self.n + self.nz)), self.bottom])
        self.b_template = np.concatenate([np.zeros(self.n), system.h])
        self.model = model
        self.plant = plant
        self.top_z = system.E_pz
        self.K_flat = system.K.reshape(self.N, -1)
        self.L_flat = system.L.reshape(self.N, -1)
        self.clamp = math.inf
        self.cache: dict[float, _AtTime] = {}
        self.progress: Callable[[float], None] | None = None
        self.progress_next = 0.0
        self.progress_span = (0.0, 1.0)
        self.preferred = scenario.initial_vertex
        #: ``nearest``: the vertex held on the current piece (None: the plain eq. 29).
        self.held: int | None = None
        self.evaluations = 0
        self.max_evaluations: int | None = None
        self.should_stop: Callable[[], bool] | None = None
        #: Bw at the controller's vertices, for a polytopic plant with a disturbance w(t)
        self.Bwv = model.at_vertices("Bw") if scenario.w is not None else None
        #: ``plant: polytopic``'s vertex matrices: the controller's, unless the plant runs in
        #: another time domain (a discrete controller on the continuous plant it was sampled
        #: from), whose own vertices Σα_i A_i, Σα_i B_i then are
        self.plant_Av, self.plant_Bv, self.plant_Bwv = self.Av, self.Bv, self.Bwv
        self.vertex_plant = model  # whose at_vertices ``plant: polytopic`` interpolates
        if plant.domain != model.domain and plant.polytope.n_vertices == self.N:
            self.vertex_plant = plant
            self.plant_Av = plant.at_vertices("A")
            self.plant_Bv = plant.at_vertices("B")
            if scenario.w is not None:
                self.plant_Bwv = plant.at_vertices("Bw")

    # -- time-only quantities ------------------------------------------------

    def theta(self, t: float) -> np.ndarray:
        """θ(t) as given, at t clamped to the left limit of a jump."""
        return np.array(self.theta_fn(min(t, self.clamp)), dtype=float)

    def xi(self, theta_c: np.ndarray) -> np.ndarray:
        """The controller's coordinates ξ(θ) (rows), clipped to its box; θ itself without a map."""
        if self.schedule is None:
            return theta_c
        xi = self.schedule(np.atleast_2d(theta_c))
        xi = np.clip(xi, self.c_lower, self.c_upper)
        return xi[0] if np.ndim(theta_c) == 1 else xi

    def eq8(self, theta_c: np.ndarray) -> np.ndarray:
        """α of eq. (8) at one θ inside the box (θ_1 fastest), in plain floats: q is small."""
        weights = [1.0]
        for s in ((self.xi(theta_c) - self.c_lower) / self.c_width).tolist():
            weights = [w * (1.0 - s) for w in weights] + [w * s for w in weights]
        return np.array(weights)

    def plant_at(self, t: float, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A(θ), B(θ) of the symbolic plant; :class:`Singular` where it cannot be evaluated."""
        n, m = self.n, self.m
        try:
            a_values = self.A_fn(*theta)
            b_values = self.B_fn(*theta)
        except (ZeroDivisionError, ValueError, OverflowError) as exc:
            raise Singular(t, theta, f"{type(exc).__name__}: {exc}") from None
        A = np.array(a_values, dtype=float).reshape(n, n)
        B = np.array(b_values, dtype=float).reshape(n, m)
        if not math.isfinite(float(A.sum()) + float(B.sum())) and not (
            np.all(np.isfinite(A)) and np.all(np.isfinite(B))
        ):
            raise Singular(t, theta, "a matrix entry is not finite")
        return A, B

    def at(self, t: float) -> _AtTime:
        """Everything that depends on t only, cached per time point."""
        hit = self.cache.get(t)
        if hit is not None:
            return hit
        if len(self.cache) > 64:
            self.cache.clear()
        theta = self.theta(t)
        theta_c = np.clip(theta, self.lower, self.upper)
        alpha = self.eq8(theta_c)
        A: np.ndarray | None
        B: np.ndarray | None
        singular = None
        if self.scenario.plant == "true":
            try:
                A, B = self.plant_at(t, theta)
            except Singular as exc:
                A, B, singular = None, None, exc
        else:
            A = np.tensordot(alpha, self.plant_Av, axes=1)
            B = np.tensordot(alpha, self.plant_Bv, axes=1)
        entry = _AtTime(theta, alpha, A, B, singular)
        if self.scenario.w is not None and A is not None:
            entry.bw = self.disturbance(t, theta, alpha)
        if self.mode == "measured":
            sys = self.sys
            entry.K = (alpha @ self.K_flat).reshape(self.m, self.n)
            entry.L = (alpha @ self.L_flat).reshape(self.m, self.nz)
            c = alpha @ sys.d
            if sys.u_d == "model":
                if (
                    self.scenario.plant == "true"
                    and np.array_equal(theta, theta_c)
                    and A is not None
                ):
                    A_c, B_c = A, B
                else:
                    A_c, B_c = self.plant_at(t, theta_c)
                assert B_c is not None
                u_d, _ = least_squares_ud(A_c, B_c, self.x_d)
                c = c + u_d
            entry.c = c
            if self.sat is None and A is not None and B is not None:
                n = self.n
                M = self.M_template.copy()
                M[:n, :n] = A - B @ entry.K
                if self.nz:
                    M[:n, n:] = B @ entry.L + self.top_z
                entry.M = M
                b = self.b_template.copy()
                b[:n] = B @ c if entry.bw is None else B @ c + entry.bw
                entry.b = b
        self.cache[t] = entry
        return entry

    def disturbance(self, t: float, theta: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        """Bw(θ(t)) w(t) (n,), w read at t clamped to the left limit of a jump, as θ is."""
        w = self.scenario.w
        assert w is not None
        wt = w.at(min(t, self.clamp))
        if self.scenario.plant != "true":
            assert self.plant_Bwv is not None
            return np.tensordot(alpha, self.plant_Bwv, axes=1) @ wt
        try:
            Bw = self.plant.evaluate("Bw", theta, check_box=False)
        except ModelError as exc:
            raise Singular(t, theta, str(exc)) from None
        return Bw @ wt

    # -- the scheduling estimate ----------------------------------------------

    def nearest(self, dist: np.ndarray, x: np.ndarray) -> np.ndarray:
        """One-hot α of eq. (29) for each row of ``dist`` (M, N); ties go to ``preferred``.

        With a vertex :attr:`held` (``nearest`` while integrating a piece), α is that
        vertex's unit vector: the switches are events of the integration.
        """
        if self.held is not None and self.mode == "nearest":
            return (np.arange(self.N) == self.held).astype(float) * np.ones_like(dist)
        scale = 1e-12 * (1.0 + np.max(np.abs(x), axis=-1, keepdims=True))
        tie = dist <= dist.min(axis=-1, keepdims=True) + scale
        pick = np.where(tie[..., self.preferred], self.preferred, np.argmax(tie, axis=-1))
        return (np.arange(self.N) == pick[..., None]).astype(float)

    def distances(self, s: np.ndarray) -> np.ndarray:
        """‖x_i − x‖ of the vertex loops of eq. (28) at one state s, shape (N,)."""
        idx = self.sys.estimate_index
        assert idx is not None
        e = s[idx] - s[: self.n]
        return np.sqrt(np.einsum("ij,ij->i", e, e))

    def hold_nearest(self, s: np.ndarray, *, switched: bool) -> int:
        """The vertex ``nearest`` holds from state s on: eq. (29) with hysteresis.

        The first pick is eq. (29) itself (ties to ``preferred``). After a switch event
        (another vertex came nearer by the fraction :data:`NEAREST_HYSTERESIS` of the
        held one's distance) the nearest of the other vertices is held; otherwise
        the vertex held so far stays.
        """
        dist = self.distances(s)
        if self.held is None or self.N < 2:
            pick = int(np.argmax(self.nearest(dist[None, :], s[None, : self.n])[0]))
        elif not switched:  # a new segment of θ(t): the hold carries over
            pick = self.held
        else:
            others = dist.copy()
            others[self.held] = np.inf
            pick = int(np.argmin(others))
        self.held = pick
        return pick

    def switch_gap(self, t: float, s: np.ndarray) -> float:
        """Event function of a ``nearest`` switch: > 0 once another vertex is nearer.

        ‖x_held − x‖ (1 − h) − min_{j ≠ held} ‖x_j − x‖ − ε, with ε the tie scale of
        :meth:`nearest`; continuous in s, so the integrator can locate its zero.
        """
        assert self.held is not None
        dist = self.distances(s)
        if self.N < 2:
            return -1.0
        others = np.delete(dist, self.held)
        tie = 1e-12 * (1.0 + float(np.max(np.abs(s[: self.n]))))
        return float(dist[self.held] * (1.0 - NEAREST_HYSTERESIS) - others.min() - tie)

    def alpha_rule(self, raw: np.ndarray, dist: np.ndarray, x: np.ndarray) -> np.ndarray:
        """α of the mode and variant from eq. (28)'s raw values, rows (M, N)."""
        if self.mode == "nearest":
            return self.nearest(dist, x)
        if self.variant == "raw":
            return raw
        a = np.maximum(raw, 0.0)
        total = a.sum(axis=-1, keepdims=True)
        fallback = total[..., 0] <= 0.0
        alpha = np.divide(a, total, out=np.zeros_like(a), where=total > 0)
        if np.any(fallback):
            alpha[fallback] = self.nearest(dist[fallback], x[fallback])
        return alpha

    def signals(self, t: np.ndarray, S: np.ndarray) -> dict[str, Any]:
        """u, α, eq. (28), θ, u_d and its residual at many samples (M, ·), vectorised.

        The same control law as :meth:`general`, evaluated on whole output arrays.
        """
        sys, n, m, M = self.sys, self.n, self.m, t.size
        theta = self.scenario.signals.on(np.minimum(t, self.clamp))
        theta_c = np.clip(theta, self.lower, self.upper)
        x, z = S[:, :n], S[:, n:]
        raw = None
        ud_res = np.zeros(M)
        u_d = None
        if self.mode == "measured":
            alpha = self.model.polytope.alpha(self.xi(theta_c))
        else:
            idx = self.sys.estimate_index
            assert idx is not None
            e = S[:, idx] - x[:, None, :]
            dist = np.sqrt(np.einsum("Mij,Mij->Mi", e, e))
            raw = 1.0 - dist
            alpha = self.alpha_rule(raw, dist, x)
        c = alpha @ sys.d
        if sys.u_d != "none":
            if sys.u_d == "model":
                A = self.plant.evaluate("A", theta_c, check_box=False)
                B = self.plant.evaluate("B", theta_c, check_box=False)
            else:
                A = np.einsum("Mi,ijk->Mjk", alpha, self.Av)
                B = np.einsum("Mi,ijk->Mjk", alpha, self.Bv)
            ax = A @ self.x_d
            u_d = -np.einsum("Mkn,Mn->Mk", np.linalg.pinv(B), ax)
            r = np.linalg.norm(ax + np.einsum("Mnk,Mk->Mn", B, u_d), axis=1)
            scale = np.linalg.norm(ax, axis=1)
            ud_res = np.divide(r, scale, out=np.zeros(M), where=scale > 0)
            c = c + u_d
        K = (alpha @ self.K_flat).reshape(M, m, n)
        L = (alpha @ self.L_flat).reshape(M, m, self.nz)
        u = c - np.einsum("Mkn,Mn->Mk", K, x) + np.einsum("Mkj,Mj->Mk", L, z)
        if self.sat is not None:
            u = np.clip(u, self.sat[0], self.sat[1])
        return {
            "u": u,
            "alpha": alpha,
            "raw": raw,
            "theta": theta,
            "ud_residual": ud_res,
            "u_d": u_d,
        }

    def estimate(
        self, s: np.ndarray, want_jac: bool
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """α from eq. (28)/(29), its derivative w.r.t. s (or None), and the raw eq. (28)."""
        idx = self.sys.estimate_index
        assert idx is not None
        n = self.n
        x = s[:n]
        e = s[idx] - x  # (N, n)
        dist = np.sqrt(np.einsum("ij,ij->i", e, e))
        raw = 1.0 - dist
        D: np.ndarray | None = None
        alpha = self.alpha_rule(raw[None, :], dist[None, :], x[None, :])[0]
        if self.mode == "nearest":
            return alpha, None, raw
        if want_jac:
            g = np.divide(e, dist[:, None], out=np.zeros_like(e), where=dist[:, None] > 0)
            D = np.zeros((self.N, s.size))
            D[:, :n] = g
            D[np.arange(self.N)[:, None], idx] = -g
        if self.variant == "raw":
            return raw, D, raw
        a = np.maximum(raw, 0.0)
        total = float(a.sum())
        if total <= 0.0:  # the nearest-vertex fallback: locally constant
            return alpha, None, raw
        if D is not None:
            Da = D * (raw > 0)[:, None]
            D = (Da - alpha[:, None] * Da.sum(axis=0)[None, :]) / total
        return alpha, D, raw

    def ud_polytopic(
        self, alpha: np.ndarray, want_jac: bool
    ) -> tuple[np.ndarray, np.ndarray | None, float]:
        """u_d of the controller's model Σα A_i, Σα B_i, and ∂u_d/∂α_k (N, m)."""
        A = np.tensordot(alpha, self.Av, axes=1)
        B = np.tensordot(alpha, self.Bv, axes=1)
        u_d, rel = least_squares_ud(A, B, self.x_d)
        if not want_jac:
            return u_d, None, rel
        r = A @ self.x_d + B @ u_d
        gram_pinv = np.linalg.pinv(B.T @ B)
        rhs = np.einsum("inm,n->im", self.Bv, r) + (
            (self.Av @ self.x_d + self.Bv @ u_d) @ B
        )  # (N, m)
        return u_d, -(rhs @ gram_pinv.T), rel

    # -- right-hand side -------------------------------------------------------

    def general(
        self, T: _AtTime, s: np.ndarray, want_jac: bool
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """ds/dt and (if ``want_jac``) its analytic Jacobian at one state."""
        sys, n = self.sys, self.n
        x, z = s[:n], s[n:]
        D = None
        dud = None
        if self.mode == "measured":
            alpha = T.alpha
            assert T.K is not None and T.L is not None and T.c is not None
            Ka, La, c = T.K, T.L, T.c
        else:
            alpha, D, _ = self.estimate(s, want_jac)
            Ka = (alpha @ self.K_flat).reshape(self.m, n)
            La = (alpha @ self.L_flat).reshape(self.m, self.nz)
            c = alpha @ sys.d
            if sys.u_d == "polytopic":
                u_d, dud, _ = self.ud_polytopic(alpha, want_jac)
                c = c + u_d
        u_raw = c - Ka @ x + La @ z
        if self.sat is not None:
            u = np.clip(u_raw, self.sat[0], self.sat[1])
        else:
            u = u_raw
        if T.A is None or T.B is None:
            assert T.singular is not None
            raise T.singular
        dx = T.A @ x + T.B @ u + sys.E_pz @ z
        if T.bw is not None:
            dx = dx + T.bw
        ds = np.concatenate([dx, sys.F @ z + sys.G @ x + sys.h])
        if not want_jac:
            return ds, None
        Du = np.hstack([-Ka, La])
        if D is not None:
            W = -(sys.K @ x) + sys.L @ z + sys.d  # (N, m)
            if dud is not None:
                W = W + dud
            Du = Du + W.T @ D
        if self.sat is not None:
            active = (u_raw > self.sat[0]) & (u_raw < self.sat[1])
            Du = Du * active[:, None]
        top = np.hstack([T.A, sys.E_pz]) + T.B @ Du
        return ds, np.vstack([top, self.bottom])

    def report_progress(self, t: float) -> None:
        """Call the progress callback every 1/200 of t_final."""
        if self.progress is None or t < self.progress_next:
            return
        a, b = self.progress_span
        frac = min(1.0, max(0.0, t / self.scenario.t_final))
        self.progress(a + (b - a) * frac)
        self.progress_next = t + self.scenario.t_final / 200.0

    def fun(self, t: float, s: np.ndarray) -> np.ndarray:
        """ds/dt for ``solve_ivp``."""
        self.evaluations += 1
        if self.max_evaluations is not None and self.evaluations > self.max_evaluations:
            raise BudgetExhausted(
                t, f"the run used its budget of {self.max_evaluations} right-hand-side evaluations"
            )
        if self.should_stop is not None and self.evaluations % 64 == 0 and self.should_stop():
            raise BudgetExhausted(t, "the run was stopped by its time limit")
        self.report_progress(t)
        if not math.isfinite(float(np.abs(s).max(initial=0.0))):
            raise StateOverflow(t)
        T = self.at(t)
        if T.M is not None and T.b is not None:
            return T.M @ s + T.b
        return self.general(T, s, False)[0]

    def jac(self, t: float, s: np.ndarray) -> np.ndarray:
        """The analytic Jacobian ∂(ds/dt)/∂s for ``solve_ivp``."""
        T = self.at(t)
        if T.M is not None:
            return T.M
        _, J = self.general(T, s, True)
        assert J is not None
        return J


def plant_functions(model: LPVModel) -> tuple[Callable[..., Any], Callable[..., Any]]:
    """A(θ) and B(θ) for q floats (math module), row-major lists: cheap per call in the RHS."""
    if model.exact is not None:
        from lpvtool.numerics.exact_code import UnsupportedAtom, entry_functions

        names = model.parameter_names
        try:
            return (
                entry_functions(model.exact["A"], names, module="math"),
                entry_functions(model.exact["B"], names, module="math"),
            )
        except UnsupportedAtom:
            pass

    from lpvtool.numerics.evaluate import lambdify_safe

    syms = list(model.symbols)
    return (
        cast(Callable[..., Any], lambdify_safe(syms, list(model.matrices["A"]), modules="math")),
        cast(Callable[..., Any], lambdify_safe(syms, list(model.matrices["B"]), modules="math")),
    )
