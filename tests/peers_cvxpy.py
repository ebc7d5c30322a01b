"""An independent CVXPY peer of lpvtool's LMI tests (test-only helper, not a test module).

Nothing here imports lpvtool.lmi.families, lpvtool.lmi.conic.solve or lpvtool.lmi.conic.scaling:
the conditioning, the LMI blocks and the solver calls are written from scratch,
so that an agreement between lpvtool and this module is evidence, not an echo.

Data are given as a mapping (i, j) -> object with attributes A, Bw, C, Dw (lpvtool's
LoopData works, and so does :class:`Loop` below); a "term" is a tuple of (i, j)
pairs whose LMI is the sum of F(Q; data_ij) over the pairs.

- QS:  maximise t  s.t.  Σ (A Q + Q Aᵀ) ⪯ −t I for every term, Q ⪰ t I, trace Q = n
  (t* > 0: QS; t* < 0: not even a nonzero Q ⪰ 0 with every term ⪯ 0).
- γ_min: minimise γ  s.t.  Σ [[A Q̂ + Q̂ Aᵀ, Bw, Q̂ Cᵀ], [Bwᵀ, −γ I, Dwᵀ], [C Q̂, Dw, −γ I]] ⪯ −η I,
  Q̂ ⪰ η I  (the congruence diag(√γ I, I/√γ, √γ I) of the γ² form, with Q̂ = γ Q).

Both are solved on data conditioned by x = T x̃ (T diagonal, Osborne balancing of Σ|A|)
and τ = c t: Ã = T⁻¹AT/c, B̃w = T⁻¹Bw/c, C̃ = CT, D̃w = Dw, which maps each LMI onto the
original one by a congruence (so QS is unchanged and γ is invariant).  The peer returns
only t* and γ; certificates Q come from lpvtool and are re-checked by
:func:`certificate_eigs` on the original data.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np
import scipy.linalg

Pair = tuple[int, int]
Term = Sequence[Pair]

#: t* above this (peer's normalisation, t ≤ 1) means "strictly feasible".
FEASIBLE_T = 1e-6
#: Margin imposed in the γ problem (conditioned units).
GAMMA_ETA = 1e-9


@dataclass(frozen=True)
class Loop:
    """One closed-loop term: A = A_i − B_i K_j, Bw, C = C_i − D_i K_j, Dw."""

    A: np.ndarray
    Bw: np.ndarray
    C: np.ndarray
    Dw: np.ndarray


@dataclass(frozen=True)
class PeerQS:
    """Peer answer to the QS test."""

    margin: float  # t*, in the peer's normalisation (t ≤ 1)
    feasible: bool
    solver: str
    status: str


@dataclass(frozen=True)
class PeerGamma:
    """Peer answer to the γ_min problem (gamma None: no common Q for any γ)."""

    gamma: float | None
    solver: str
    status: str


# --- conditioning -----------------------------------------------------------------


def osborne_balance(M: np.ndarray, sweeps: int = 60) -> np.ndarray:
    """Diagonal s with diag(s)⁻¹ M diag(s) balanced (off-diagonal row sum = column sum)."""
    M = np.abs(np.asarray(M, dtype=float))
    n = M.shape[0]
    s = np.ones(n)
    for _ in range(sweeps):
        done = True
        for i in range(n):
            B = M * s[None, :] / s[:, None]
            r = float(B[i].sum() - B[i, i])
            c = float(B[:, i].sum() - B[i, i])
            if r > 0 and c > 0:
                f = np.sqrt(r / c)
                if abs(f - 1.0) > 1e-3:
                    done = False
                s[i] *= f
        if done:
            break
    return s


def conditioning(loops: Sequence[Any]) -> tuple[np.ndarray, float]:
    """(T, c): one diagonal similarity and one time scale for all loops."""
    total = sum(np.abs(np.asarray(d.A, dtype=float)) for d in loops)
    s = osborne_balance(total)
    mags = np.concatenate([np.abs(np.linalg.eigvals(np.asarray(d.A, float))) for d in loops])
    top = float(mags.max(initial=0.0))
    mags = mags[mags > 1e-9 * top] if top > 0 else mags[:0]
    c = float(np.sqrt(mags.max() * mags.min())) if mags.size else 1.0
    return np.diag(s), (c if np.isfinite(c) and c > 0 else 1.0)


def condition_loop(d: Any, T: np.ndarray, c: float) -> Loop:
    """(T⁻¹AT/c, T⁻¹Bw/c, CT, Dw)."""
    Ti = np.diag(1.0 / np.diag(T))
    return Loop(
        Ti @ np.asarray(d.A, float) @ T / c,
        Ti @ np.asarray(d.Bw, float) / c,
        np.asarray(d.C, float) @ T,
        np.asarray(d.Dw, float),
    )


def _conditioned(
    terms: Sequence[Term], data: Mapping[Pair, Any], scale: bool
) -> tuple[dict[Pair, Loop], np.ndarray, float]:
    used = sorted({p for term in terms for p in term})
    if scale:
        T, c = conditioning([data[p] for p in used])
    else:
        T, c = np.eye(np.asarray(data[used[0]].A).shape[0]), 1.0
    return {p: condition_loop(data[p], T, c) for p in used}, T, c


# --- solving ----------------------------------------------------------------------


def _sym(X: cp.Expression) -> cp.Expression:
    return 0.5 * (X + X.T)


def _solve(problem: cp.Problem) -> tuple[str, str]:
    """CLARABEL first, SCS as the fallback; returns (solver, status) of the last attempt."""
    attempts: list[tuple[str, dict[str, Any]]] = [
        ("CLARABEL", {}),
        ("SCS", {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 200_000}),
    ]
    last = ("none", "not solved")
    for name, kwargs in attempts:
        try:
            with warnings.catch_warnings():
                # "Solution may be inaccurate": the status says so, and we act on it.
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=name, **kwargs)
        except cp.SolverError as exc:
            last = (name, f"solver error: {exc}")
            continue
        last = (name, str(problem.status))
        if problem.status in (cp.OPTIMAL, cp.INFEASIBLE):
            break
    return last


def peer_qs(terms: Sequence[Term], data: Mapping[Pair, Any], *, scale: bool = True) -> PeerQS:
    """Best margin t* of the Lyapunov test; feasible iff t* > FEASIBLE_T."""
    sdata, _, _ = _conditioned(terms, data, scale)
    n = next(iter(sdata.values())).A.shape[0]
    Q = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    # trace Q = n (not ≤ n): Q = 0, t = 0 would otherwise make every problem reach t* = 0,
    # so an infeasible test shows up as t* < 0 here instead of t* = 0.
    cons = [Q - t * np.eye(n) >> 0, cp.trace(Q) == n]
    for term in terms:
        F = sum(_sym(sdata[p].A @ Q + Q @ sdata[p].A.T) for p in term)
        cons.append(-F - t * np.eye(n) >> 0)
    problem = cp.Problem(cp.Maximize(t), cons)
    solver, status = _solve(problem)
    margin = float(t.value) if t.value is not None else float("nan")
    feasible = status == cp.OPTIMAL and margin > FEASIBLE_T
    return PeerQS(margin, bool(feasible), solver, status)


def peer_gamma_min(
    terms: Sequence[Term], data: Mapping[Pair, Any], *, scale: bool = True
) -> PeerGamma:
    """Smallest γ with a common Q ≻ 0 making every bounded-real term ≺ 0."""
    sdata, _, _ = _conditioned(terms, data, scale)
    d0 = next(iter(sdata.values()))
    n, nw, nz = d0.A.shape[0], d0.Bw.shape[1], d0.C.shape[0]
    Qh = cp.Variable((n, n), symmetric=True)
    g = cp.Variable()
    cons = [Qh - GAMMA_ETA * np.eye(n) >> 0]
    size = n + nw + nz
    for term in terms:
        blocks = []
        for p in term:
            d = sdata[p]
            CQ = d.C @ Qh
            blocks.append(
                cp.bmat(
                    [
                        [_sym(d.A @ Qh + Qh @ d.A.T), d.Bw, CQ.T],
                        [d.Bw.T, -g * np.eye(nw), d.Dw.T],
                        [CQ, d.Dw, -g * np.eye(nz)],
                    ]
                )
            )
        F = _sym(sum(blocks))
        cons.append(-F - GAMMA_ETA * np.eye(size) >> 0)
    problem = cp.Problem(cp.Minimize(g), cons)
    solver, status = _solve(problem)
    if status != cp.OPTIMAL or g.value is None:
        return PeerGamma(None, solver, status)
    return PeerGamma(float(g.value), solver, status)


# --- independent numpy checks of a certificate --------------------------------------


def lyapunov_matrix(Q: np.ndarray, d: Any) -> np.ndarray:
    """A Q + Q Aᵀ."""
    A = np.asarray(d.A, float)
    return A @ Q + Q @ A.T


def brl_matrix(Q: np.ndarray, d: Any, gamma: float) -> np.ndarray:
    """[[A Q + Q Aᵀ, Bw, Q Cᵀ], [Bwᵀ, −γ² I, Dwᵀ], [C Q, Dw, −I]]."""
    A, Bw, C, Dw = (np.asarray(x, float) for x in (d.A, d.Bw, d.C, d.Dw))
    nw, nz = Bw.shape[1], C.shape[0]
    return np.block(
        [
            [A @ Q + Q @ A.T, Bw, Q @ C.T],
            [Bw.T, -(gamma**2) * np.eye(nw), Dw.T],
            [C @ Q, Dw, -np.eye(nz)],
        ]
    )


def max_eig_congruent(F: np.ndarray) -> float:
    """λ_max of D F D with D = diag(|F_kk|^{-1/2}): same inertia as F, better conditioned."""
    F = 0.5 * (F + F.T)
    diag = np.abs(np.diag(F))
    diag = np.where(diag > 0, diag, 1.0)
    D = 1.0 / np.sqrt(diag)
    return float(np.linalg.eigvalsh(D[:, None] * F * D[None, :])[-1])


def certificate_eigs(
    family: str,
    Q: np.ndarray,
    terms: Sequence[Term],
    data: Mapping[Pair, Any],
    gamma: float | None = None,
) -> tuple[float, list[float], list[float]]:
    """(λ_min(Q), λ_max of every term's LMI, the same after diagonal congruence)."""
    Q = 0.5 * (Q + Q.T)
    raw, scaled = [], []
    for term in terms:
        if family == "lyapunov":
            F = sum(lyapunov_matrix(Q, data[p]) for p in term)
        elif family == "brl":
            assert gamma is not None
            F = sum(brl_matrix(Q, data[p], gamma) for p in term)
        else:
            raise ValueError(family)
        F = 0.5 * (F + F.T)
        raw.append(float(np.linalg.eigvalsh(F)[-1]))
        scaled.append(max_eig_congruent(F))
    return float(np.linalg.eigvalsh(Q)[0]), raw, scaled


# --- random vertex data ---------------------------------------------------------


def lqr(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """K = R⁻¹BᵀP with Q = I, R = I (scipy's CARE)."""
    n, m = B.shape
    P = scipy.linalg.solve_continuous_are(A, B, np.eye(n), np.eye(m))
    return B.T @ P


def random_case(
    seed: int, loop: Callable[..., Any] = Loop
) -> tuple[dict[Pair, Any], int, dict[str, Any]]:
    """Random vertex plant, gains and closed-loop data {(i, j): loop(A, Bw, C, Dw)}.

    n ∈ {2, 3}, m ∈ {1, 2}, q ∈ {1, 2} (N = 2^q vertices), one disturbance,
    one or two outputs.  Gains: LQR at every vertex, or random, spread by
    ``spread``; some cases are QS, some not.
    """
    rng = np.random.default_rng(seed)
    n = int(rng.choice([2, 3]))
    m = int(rng.choice([1, 2]))
    q = int(rng.choice([1, 2]))
    nz = int(rng.choice([1, 2]))
    N = 2**q
    spread = float(rng.choice([0.1, 0.3, 1.0]))
    A0 = rng.normal(size=(n, n)) - 0.5 * np.eye(n)
    B0 = rng.normal(size=(n, m))
    A = [A0 + spread * rng.normal(size=(n, n)) for _ in range(N)]
    B = [B0 + 0.5 * spread * rng.normal(size=(n, m)) for _ in range(N)]
    Bw = [rng.normal(size=(n, 1)) for _ in range(N)]
    C = [rng.normal(size=(nz, n)) for _ in range(N)]
    D = [0.3 * rng.normal(size=(nz, m)) for _ in range(N)]
    Dw = [0.1 * rng.normal(size=(nz, 1)) for _ in range(N)]
    gain_kind = "lqr" if rng.random() < 0.75 else "random"
    if gain_kind == "lqr":
        K = [lqr(A[j], B[j]) for j in range(N)]
    else:
        K0 = lqr(A0, B0)
        K = [K0 + 0.5 * rng.normal(size=(m, n)) for _ in range(N)]
    data = {
        (i, j): loop(A[i] - B[i] @ K[j], Bw[i], C[i] - D[i] @ K[j], Dw[i])
        for i in range(N)
        for j in range(N)
    }
    info = {"n": n, "m": m, "q": q, "nz": nz, "spread": spread, "gains": gain_kind}
    return data, N, info
