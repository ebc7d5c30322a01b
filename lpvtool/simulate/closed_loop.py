"""The controllers of Section 4 as one linear closed-loop form (eqs. 9–10 and 33–36).

``regulation``
    u = −K(α)x, K(α) = Σ α_i K_i (eqs. 9–10; Section 4.1, Figs. 5–7).
``tracking1``
    LPV control 1, eq. (33): ξ̇_i = (A_iᵀ − P_iB_iR⁻¹B_iᵀ)ξ_i − Q x̄_d,
    u = −K(α)x − Σ α_i R⁻¹B_iᵀξ_i (the paper has Q = R = I). On a discrete controller
    (dlqr gains, K_i = (R + B_iᵀP_iB_i)⁻¹B_iᵀP_iA_i) its discrete form
    ξ_i[k+1] = (A_i − B_iK_i)ᵀξ_i[k] − Ts·Q x̄_d, u = −K(α)x − Σ α_i M_i ξ_i / Ts with
    M_i = (R + B_iᵀP_iB_i)⁻¹B_iᵀ: the steady-state discrete LQ tracker with its costate
    v = −ξ/Ts run forward (docs/simulation.md, "tracking1 and tracking3 in discrete time").
``tracking2``
    LPV control 2, Fig. 8: u = u_d − K(α)(x − x_d), with u_d the least-squares
    solution of 0 = A x_d + B u_d (eq. 34 for the buck converter: u_d = v_d/E).
``tracking3``
    LPV control 3, eqs. (35)–(36): an integrator ẋ_o = x_d − x, LQR gains
    [K_o,i K_i] redesigned on the ε-augmented vertex systems
    (:func:`lpvtool.design.augment.augmented_model_vertices`), u = −K_o(α)x_o − K(α)x.
    On a discrete controller the integrator is the accumulator of the discrete eq. (35),
    x_o[k+1] = x_o[k] + Ts(x_d − x[k]), and the gains are dlqr's on that model; the εx_o
    term is εTs·x_o in a discrete plant and εx_o (x_o held) in a continuous one.

With ``estimated`` or ``nearest`` scheduling the vertex LTI closed loops (eq. 28) run
alongside the plant; their states are part of the controller state z.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from lpvtool.design import VertexGains
from lpvtool.design.augment import AugmentedOptions, augmented_model_vertices
from lpvtool.errors import DesignError
from lpvtool.plant.model import LPVModel
from lpvtool.plant.time import CONTINUOUS, TimeDomain
from lpvtool.spec.scenarios import Scenario, Scheduling
from lpvtool.spec.types import DesignSpec

__all__ = [
    "ClosedLoop",
    "assemble",
    "controller_notes",
    "controller_state_names",
    "least_squares_ud",
]


@dataclass(frozen=True, eq=False)
class ClosedLoop:
    """The closed loop of one (scenario, mode), as vertex data and linear parts.

    s = [x; z]; ż = F z + G x + h; ẋ = A_p x + B_p sat(u) + E_pz z;
    u = Σ α_k (−K_k x + L_k z + d_k) + u_d.
    """

    K: np.ndarray  # (N, m, n)
    L: np.ndarray  # (N, m, nz)
    d: np.ndarray  # (N, m)
    F: np.ndarray  # (nz, nz)
    G: np.ndarray  # (nz, n)
    h: np.ndarray  # (nz,)
    E_pz: np.ndarray  # (n, nz)
    z0: np.ndarray  # (nz,)
    estimate_index: np.ndarray | None  # (N, n) positions of x_k in s
    u_d: Literal["none", "model", "polytopic"]
    notes: tuple[str, ...]


def least_squares_ud(
    A: np.ndarray, B: np.ndarray, x_d: np.ndarray, *, domain: TimeDomain = CONTINUOUS
) -> tuple[np.ndarray, float]:
    """The tracking input u_d of an equilibrium x_d, and its relative residual.

    Continuous time: u_d minimises ‖A x_d + B u_d‖ (0 = A x_d + B u_d, eq. 34); discrete
    time: x_d = A x_d + B u_d, so u_d minimises ‖(A − I) x_d + B u_d‖. The residual is
    relative to ‖A x_d‖, resp. ‖(A − I) x_d‖.
    """
    ax = A @ x_d if domain.is_continuous else A @ x_d - x_d
    u_d = np.linalg.lstsq(B, -ax, rcond=None)[0]
    r = float(np.linalg.norm(ax + B @ u_d))
    scale = float(np.linalg.norm(ax))
    return u_d, (r / scale if scale > 0 else 0.0)


def assemble(
    model: LPVModel,
    gains: VertexGains,
    design: DesignSpec,
    scenario: Scenario,
    mode: Scheduling,
    *,
    augmented: AugmentedOptions | None = None,
    plant_domain: TimeDomain | None = None,
) -> ClosedLoop:
    """The closed loop of one scenario and scheduling mode, as vertex data and linear parts.

    ``model`` is the model the gains were designed on (the controller's vertices); its
    domain decides the controller's form. On a discrete controller F, G, h are the
    controller's next-state map z[k+1] = F z[k] + G x[k] + h, else ż. ``plant_domain``
    (default: the model's) is the simulated plant's: it scales tracking3's εx_o term.
    """
    Av = model.at_vertices("A")
    Bv = model.at_vertices("B")
    N, n, _ = Av.shape
    m = Bv.shape[2]
    Q = design.Q if design.Q is not None else np.eye(n)
    R = design.R if design.R is not None else np.eye(m)
    R_inv = np.linalg.inv(R)
    x_d = scenario.x_d if scenario.x_d is not None else np.zeros(n)
    kind = scenario.controller
    notes: list[str] = []
    K = gains.K
    K_o = np.zeros((N, m, n))
    if kind == "tracking3":
        aug = augmented_model_vertices(model, scenario.epsilon, R=R, options=augmented)
        K, K_o = np.array(aug.K), np.array(aug.K_o)
        notes.extend(aug.notes)
    A_cl = Av - Bv @ K

    # controller states c: ξ_1..ξ_N (tracking1) or x_o (tracking3)
    nc = {"tracking1": N * n, "tracking3": n}.get(kind, 0)
    blocks: list[tuple[str, int, int]] = []  # (kind, vertex, size) of vertex loops
    if mode != "measured":
        blocks = [("loop", i, 2 * n if kind == "tracking3" else n) for i in range(N)]
    nz = nc + sum(b[2] for b in blocks)
    F = np.zeros((nz, nz))
    G = np.zeros((nz, n))
    h = np.zeros(nz)
    E_pz = np.zeros((n, nz))
    L = np.zeros((N, m, nz))
    d = np.zeros((N, m))
    z0 = np.zeros(nz)
    continuous = model.domain.is_continuous
    shift = 0.0 if continuous else np.eye(n)
    # Ts of a discrete controller (1 in continuous time, where the forms below are ż)
    Ts = 1.0 if continuous else float(model.domain.sample_time or 0.0)
    eps_term = scenario.epsilon if (kind == "tracking3" and scenario.epsilon_in_plant) else 0.0
    plant_continuous = (plant_domain or model.domain).is_continuous
    eye = np.eye(n)
    # the costate's input map per vertex: R⁻¹B_iᵀ (eq. 33), or M_i/Ts in discrete time
    feed = [R_inv @ Bv[i].T for i in range(N)]

    if kind == "tracking1":
        costates, feed = _costates(gains, Av, Bv, A_cl, R, None if continuous else Ts)
        for i, F_i in enumerate(costates):
            sl = slice(i * n, (i + 1) * n)
            F[sl, sl] = F_i
            h[sl] = -Ts * (Q @ x_d)
            L[i][:, sl] = -feed[i]
    elif kind == "tracking3":
        # ẋ_o = x_d − x, or x_o[k+1] = x_o[k] + Ts(x_d − x[k]) (the discrete eq. 35)
        F[:n, :n] = 0.0 if continuous else eye
        G[:n] = -Ts * eye
        h[:n] = Ts * x_d
        for i in range(N):
            L[i][:, :n] = -K_o[i]
        # εx_o in a continuous plant (x_o held between samples), εTs·x_o in a discrete one
        E_pz[:, :n] = eps_term * (1.0 if plant_continuous else Ts) * eye
    elif kind == "tracking2":
        d = np.einsum("imn,n->im", K, x_d)

    index_rows = []
    offset = nc
    for _, i, size in blocks:
        if kind == "tracking3":  # the vertex loop of the discrete eq. (35) has Ts, I
            xo, xs = slice(offset, offset + n), slice(offset + n, offset + 2 * n)
            F[xo, xo] = 0.0 if continuous else eye
            F[xo, xs] = -Ts * eye
            h[xo] = Ts * x_d
            F[xs, xo] = -Bv[i] @ K_o[i] + eps_term * Ts * eye
            F[xs, xs] = A_cl[i]
            z0[xs] = scenario.x0
            index_rows.append(np.arange(n, n + n) + offset + n)
        else:
            xs = slice(offset, offset + n)
            F[xs, xs] = A_cl[i]
            z0[xs] = scenario.x0
            if kind == "tracking1":
                F[xs, i * n : (i + 1) * n] = -Bv[i] @ feed[i]
            elif kind == "tracking2":
                # the vertex equilibrium: 0 = A_i x_d + B_i u_d, or x_d = A_i x_d + B_i u_d
                # for a discrete model (its loops are difference equations)
                ud_i, _ = least_squares_ud(Av[i] - shift, Bv[i], x_d)
                h[xs] = Bv[i] @ (ud_i + K[i] @ x_d)
            index_rows.append(np.arange(n) + offset + n)
        offset += size
    estimate_index = np.array(index_rows, dtype=int) if blocks else None
    u_d: Literal["none", "model", "polytopic"] = "none"
    if kind == "tracking2":
        u_d = "model" if mode == "measured" else "polytopic"
    return ClosedLoop(
        K=K,
        L=L,
        d=d,
        F=F,
        G=G,
        h=h,
        E_pz=E_pz,
        z0=z0,
        estimate_index=estimate_index,
        u_d=u_d,
        notes=tuple(notes),
    )


def _costates(
    gains: VertexGains,
    Av: np.ndarray,
    Bv: np.ndarray,
    A_cl: np.ndarray,
    R: np.ndarray,
    Ts: float | None,
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Eq. (33)'s ξ_i maps per vertex: (the ξ_i block of F, the costate's input map).

    Continuous (``Ts`` None): A_iᵀ − P_iB_iR⁻¹B_iᵀ and R⁻¹B_iᵀ; discrete: (A_i − B_iK_i)ᵀ and
    M_i/Ts = (R + B_iᵀP_iB_i)⁻¹B_iᵀ/Ts (module note).
    """
    R_inv = np.linalg.inv(R)
    blocks, feed = [], []
    for i, g in enumerate(gains.gains):
        P = g.P
        if P is None:  # pragma: no cover - checked by the caller
            raise DesignError("tracking1 needs the Riccati solutions P_i")
        if Ts is None:
            blocks.append(Av[i].T - P @ Bv[i] @ R_inv @ Bv[i].T)
            feed.append(R_inv @ Bv[i].T)
        else:  # ξ[k+1] = A_clᵀ ξ[k] − Ts Q x̄_d, u = … − M_i ξ / Ts
            blocks.append(A_cl[i].T)
            feed.append(np.linalg.solve(R + Bv[i].T @ P @ Bv[i], Bv[i].T) / Ts)
    return blocks, feed


def controller_state_names(
    kind: str, mode: Scheduling, states: tuple[str, ...], n_vertices: int
) -> list[tuple[str, int, Literal["costate", "integral", "state"]]]:
    """Names of the controller state z, in the order :func:`assemble` lays it out.

    Each entry is (name, state index j, what it is): ``xi_i.<x_j>`` the ξ_i of eq. (33),
    ``x_o.<x_j>`` the integral ∫(x_d − x) dt of eq. (35), ``loop_i.<x_j>`` (and
    ``loop_i.x_o.<x_j>``) the vertex loops of eq. (28) that estimated/nearest run.
    """
    out: list[tuple[str, int, Literal["costate", "integral", "state"]]] = []
    if kind == "tracking1":
        for i in range(n_vertices):
            out += [(f"xi_{i + 1}.{s}", j, "costate") for j, s in enumerate(states)]
    elif kind == "tracking3":
        out += [(f"x_o.{s}", j, "integral") for j, s in enumerate(states)]
    if mode != "measured":
        for i in range(n_vertices):
            if kind == "tracking3":
                out += [(f"loop_{i + 1}.x_o.{s}", j, "integral") for j, s in enumerate(states)]
            out += [(f"loop_{i + 1}.{s}", j, "state") for j, s in enumerate(states)]
    return out


def controller_notes(
    model: LPVModel, gains: VertexGains, design: DesignSpec, scenario: Scenario
) -> list[str]:
    """Scenario-wide notes: which form of each controller ran, and why."""
    notes: list[str] = []
    n, m = len(model.states), len(model.inputs)
    Q = design.Q if design.Q is not None else np.eye(n)
    R = design.R if design.R is not None else np.eye(m)
    kind = scenario.controller
    if kind == "tracking1" and not model.domain.is_continuous:
        notes.append(_discrete_tracking1_note(model, gains))
    elif kind == "tracking1":
        general = not (np.allclose(Q, np.eye(n)) and np.allclose(R, np.eye(m)))
        if general:
            notes.append(
                "design Q or R is not I: eq. (33) is used in its general form "
                "ξ̇_i = (A_iᵀ − P_iB_iR⁻¹B_iᵀ)ξ_i − Q x̄_d, u = −K(θ)x − Σα_i R⁻¹B_iᵀξ_i"
            )
        Av, Bv = model.at_vertices("A"), model.at_vertices("B")
        unstable = []
        for i, g in enumerate(gains.gains):
            assert g.P is not None
            lam = np.linalg.eigvals(Av[i].T - g.P @ Bv[i] @ np.linalg.inv(R) @ Bv[i].T)
            if lam.real.max() >= 0:
                unstable.append(f"{gains.labels[i]} (max Re λ = {lam.real.max():.3g})")
        if unstable:
            notes.append(
                "eq. (33): A_iᵀ − P_iB_iR⁻¹B_iᵀ is not Hurwitz at "
                + ", ".join(unstable)
                + ": ξ_i grows forward in time (it is the backward-time costate of the LQ "
                "tracking problem); simulated as written"
            )
        else:
            notes.append(
                "eq. (33): A_iᵀ − P_iB_iR⁻¹B_iᵀ = (A_i − B_iK_i)ᵀ is Hurwitz at every vertex, "
                "so ξ_i is stable forward in time. The textbook costate runs backward, "
                "ġ = −A_clᵀg − Q r; eq. (33) is its forward-stable mirror with the same steady "
                "state ξ_i = A_cl,i⁻ᵀ x̄_d. The reference key x_d is read as x̄_d of eq. (33)"
            )
    elif kind == "tracking2":
        notes.append(
            "tracking2: u = u_d − K(α)(x − x_d); u_d solves 0 = A x_d + B u_d by least squares, "
            "with A(θ), B(θ) at θ clipped to the box (measured) or Σα_i A_i, Σα_i B_i "
            "(estimated/nearest, θ unknown)"
        )
    elif kind == "tracking3":
        discrete = not model.domain.is_continuous
        notes.append(
            f"tracking3: {'dlqr' if discrete else 'LQR'} redesigned on "
            f"{'the discrete ' if discrete else ''}eq. (35) with ε = {scenario.epsilon:g}"
            + (", x_o[k+1] = x_o[k] + Ts(x_d − x[k]) run at the samples" if discrete else "")
            + ", Q = I, "
            f"R = {'I' if np.allclose(R, np.eye(m)) else 'design.R'}; "
            + (
                "the simulated dynamics keep the εx_o term of eq. (35) (what its LMI test "
                "certifies)"
                if scenario.epsilon_in_plant
                else "the simulated plant is eq. (31) without the εx_o term"
            )
        )
        if m < n:
            notes.append(
                f"tracking3: n = {n} integrators but m = {m} input(s): x = x_d at steady state "
                "needs x_d to be an admissible steady state; otherwise x_o drifts"
            )
    if scenario.saturation is not None:
        notes.append(
            "u is saturated to "
            + ", ".join(
                f"{nm} ∈ [{lo:g}, {hi:g}]"
                for nm, lo, hi in zip(model.inputs, *scenario.saturation, strict=True)
            )
        )
    if scenario.plant == "polytopic":
        notes.append(
            "plant: polytopic: A = Σα_i(θ)A_i, B = Σα_i(θ)B_i with α of eq. (8); for a "
            "rational model (e.g. 1/R) this is not the symbolic plant inside the box"
        )
    if any(mode != "measured" for mode in scenario.scheduling):
        notes.append(
            "estimated/nearest: x_i are the vertex LTI closed loops of the same controller "
            "(A_i, B_i, K_i and the controller's own states), unsaturated, from x_i(0) = x0"
        )
    return notes


def _discrete_tracking1_note(model: LPVModel, gains: VertexGains) -> str:
    """What eq. (33) becomes on a discrete controller, and whether its costate is stable."""
    Av, Bv = model.at_vertices("A"), model.at_vertices("B")
    rho = [
        float(np.max(np.abs(np.linalg.eigvals(Av[i] - Bv[i] @ g.K))))
        for i, g in enumerate(gains.gains)
    ]
    stable = max(rho) < 1.0
    return (
        "tracking1 in discrete time: ξ_i[k+1] = (A_i − B_iK_i)ᵀξ_i[k] − Ts·Q x̄_d, "
        "u[k] = −K(α)x[k] − Σα_i (R + B_iᵀP_iB_i)⁻¹B_iᵀξ_i[k]/Ts, the steady-state discrete LQ "
        "tracker (dlqr's P_i) with its costate run forward, the discrete form of eq. (33) "
        "(it tends to eq. (33) as Ts → 0); "
        + (
            "A_cl,i is Schur stable at every vertex, so ξ_i is stable forward in time"
            if stable
            else f"A_cl,i is not Schur stable at every vertex (largest ρ = {max(rho):.3g}): "
            "ξ_i grows; simulated as written"
        )
    )
