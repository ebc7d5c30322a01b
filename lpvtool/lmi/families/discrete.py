"""The discrete-time families: the Stein inequality, the LQ criterion and the bounded-real lemma.

For x[k+1] = A_cl(θ[k]) x[k] + B_w(θ[k]) w[k], z[k] = C_cl x[k] + D_w w[k], with
A_cl(θ) = A(θ) − B(θ) K(θ), K(θ) = Σ α_i K_i (eq. 9), and P = Q⁻¹:

- **Stein inequality** (discrete Lyapunov; Kalman and Bertram 1960; Boyd et al. 1994, §5.1),
  in its Schur form, affine in A for fixed Q:

      [[−Q, A Q], [Q Aᵀ, −Q]] ≺ 0                                              (S)

  The Schur complement in the (1,1) block and the congruence diag(P, P) give
  Aᵀ P A − P ≺ 0: V(x) = xᵀ P x decreases along every admissible θ[k] sequence.
- **Discrete LQ criterion**, the analogue of eq. (22):

      [[−Q, A Q], [Q Aᵀ, −Q + Π]] ≺ 0                                         (S-LQ)

  is Aᵀ P A − P + P Π P ≺ 0, hence V(x[k+1]) − V(x[k]) ≤ −x[k]ᵀ P Π P x[k], so
  Σ_k x[k]ᵀ (P Π P) x[k] ≤ x[0]ᵀ P x[0] and quadratic stability (:data:`DLQ_MEANING`).
- **Discrete bounded-real lemma** (de Souza and Xie 1992; Gahinet and Apkarian 1994,
  the dual form), the analogue of eq. (23):

      [[−Q,  A Q,  B_w,   0  ],
       [Q Aᵀ, −Q,   0,   Q Cᵀ],
       [B_wᵀ,  0,  −γ² I, D_wᵀ],
       [0,    C Q, D_w,   −I  ]] ≺ 0                                         (S-BRL)

  With congruence diag(I, P, I, I) and the Schur complements in −Q and −I this is
  [[Aᵀ P A − P + Cᵀ C, Aᵀ P B_w + Cᵀ D_w], [·, B_wᵀ P B_w + D_wᵀ D_w − γ² I]] ≺ 0: summing
  V(x[k+1]) − V(x[k]) + |z[k]|² − γ²|w[k]|² < 0 gives ‖z‖₂ < γ ‖w‖₂ from x[0] = 0.

Every builder is affine in the data (A, B_w, C, D_w) for fixed Q and γ², with constant
blocks (−Q, Π, −γ² I, −I) counted once per pair, so the vertex, pairwise, all-pairs and
Bernstein conditions of :mod:`lpvtool.lmi.relaxations.conditions` are proofs for them
exactly as for eqs. (11), (22) and (23).  Like eq. (23), (S-BRL) is solved in the form
linear in γ (:func:`discrete_bounded_real_symmetric`) and verified on itself.

**The δ-operator form** (Middleton and Goodwin 1990), what the direct solver sees for (S)
and (S-BRL) on a plant with sample time Ts (:func:`delta_congruence`).  At Ts = 1e-5 s a
sampled plant has A = I + Ts δ with δ = (A − I)/Ts of the size of the continuous A, so
(S) is [[−Q, Q], [Q, −Q]] plus O(Ts): half of its eigenvalues are O(Ts) beside entries
O(‖Q‖), and the solver's accuracy (relative to the entries) is spent on them.  The
congruence by the invertible S = diag(I/Ts, I/√Ts, I, I)·[[I, I, 0, 0], [0, I, 0, 0],
[0, 0, I, 0], [0, 0, 0, I]] (first block row plus the second), with Q = Ts Q_δ, gives
exactly, with B_δ = B_w/Ts:

    S (S-BRL) Sᵀ = [[δ Q_δ + Q_δ δᵀ, √Ts δ Q_δ, B_δ,   Q_δ Cᵀ   ],
                    [√Ts Q_δ δᵀ,    −Q_δ,      0,     √Ts Q_δ Cᵀ],
                    [B_δᵀ,           0,         −γ² I, D_wᵀ      ],
                    [C Q_δ,          √Ts C Q_δ, D_w,   −I        ]]                  (δ-BRL)

(the symmetric form likewise, −γ I in both corners), and for (S) its leading 2 × 2
blocks, [[δ Q_δ + Q_δ δᵀ, √Ts δ Q_δ], [·, −Q_δ]]: its Schur complement is
δ Q_δ + Q_δ δᵀ + Ts δ Q_δ δᵀ = (A Q Aᵀ − Q)/Ts².  Proof: the block row operation turns
−Q + A Q + Q Aᵀ − Q into (A − I) Q + Q (A − I)ᵀ = Ts(δ Q + Q δᵀ), A Q − Q into Ts δ Q and
leaves B_w, Q Cᵀ; the diagonal scaling and Q = Ts Q_δ (a positive multiple) do the rest.
A congruence by an invertible S preserves negative definiteness and Q ↦ Q/Ts preserves
Q ≻ 0, so (δ-BRL) ≺ 0 ⇔ (S-BRL) ≺ 0, with the same γ.  As Ts → 0, (δ-BRL) tends to the
continuous eq. (23) of (δ, B_δ, C, D_w) beside −Q_δ.  The solver's answer Ts·Q_δ is
verified on (S) or (S-BRL) themselves, so the δ form is a change of coordinates of the
solve only: it moves the solver's accuracy to where the margin is, and proves nothing on
its own.

A model with a rigorous remainder (:class:`lpvtool.plant.remainder.ModelRemainder`) is
handled by widening the enclosed LMI data (docs/theory.md, "Discrete-time LMIs and the
model remainder"; :func:`lpvtool.lmi.data.remainder_widening`).

References: R. E. Kalman and J. E. Bertram, J. Basic Eng. 82 (1960); R. H. Middleton and
G. C. Goodwin, *Digital Control and Estimation: A Unified Approach*, Prentice Hall (1990);
C. E. de Souza and L. Xie, "On the discrete-time bounded real lemma with application in the
characterization
of static state feedback H∞ controllers", Systems & Control Letters 18 (1992); P. Gahinet and
P. Apkarian, Int. J. Robust Nonlinear Control 4 (1994); S. Boyd et al., *Linear Matrix
Inequalities in System and Control Theory*, SIAM (1994).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lpvtool.lmi.families.ops import Arith, LoopData, Ops

__all__ = [
    "DLQ_MEANING",
    "delta_congruence",
    "discrete_bounded_real",
    "discrete_bounded_real_core",
    "discrete_bounded_real_symmetric",
    "discrete_bounded_real_tail",
    "discrete_lq",
    "discrete_lq_tail",
    "schur_stable",
    "stein_lmi",
    "stein_core",
    "stein_tail",
]

#: What (S-LQ) proves, stated precisely (the discrete analogue of eq. 22's meaning).
DLQ_MEANING = (
    "with P = Q⁻¹, (S-LQ) is Aᵀ P A − P + P Π P ≺ 0 for every admissible θ[k], hence "
    "V(x[k+1]) − V(x[k]) ≤ −x[k]ᵀ P Π P x[k], Σ_k x[k]ᵀ (P Π P) x[k] ≤ x[0]ᵀ P x[0] and "
    "quadratic stability; J = Σ_k x[k]ᵀ Π x[k] is then finite. (S-LQ) is feasible exactly "
    "when (S) is (scale Q up), so it bounds J only through Q"
)


def schur_stable(A: np.ndarray) -> bool:
    """Spectral radius < 1 in float64 (for hypotheses reported, never for a proof)."""
    return bool(np.max(np.abs(np.linalg.eigvals(A)), initial=0.0) < 1.0)


def _stein_layout(ops_block: Any, minus_Q: Any, AQ: Any, corner: Any, T: Any) -> Any:
    """(S) and (S-LQ): [[−Q, A Q], [(A Q)ᵀ, corner]] with corner −Q or −Q + Π."""
    return ops_block([[minus_Q, AQ], [T(AQ), corner]])


def _t(x: Any) -> Any:
    return x.T


def stein_lmi(ops: Ops, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
    """The Stein inequality in Schur form (S): [[−Q, A Q], [Q Aᵀ, −Q]]."""
    AQ = ops.mm(ops.const(d.A), Q)
    return _stein_layout(ops.block, -Q, AQ, -Q, _t)


def discrete_lq(ops: Ops, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
    """The discrete LQ criterion (S-LQ): [[−Q, A Q], [Q Aᵀ, −Q + Π]]."""
    if Pi is None:
        raise ValueError("the discrete LQ criterion needs Π")
    AQ = ops.mm(ops.const(d.A), Q)
    return _stein_layout(ops.block, -Q, AQ, ops.const(Pi) - Q, _t)


def stein_core(arith: Arith) -> tuple[Any, None, None, None]:
    """The core of (S) and (S-LQ) in a batched arithmetic: A Q."""
    return arith.product("A"), None, None, None


def stein_tail(
    arith: Arith,
    X11: Any,
    X12: Any,
    W: Any,
    Dw: Any,
    *,
    Pi: Any = None,
    g: Any = None,
    symmetric: bool = False,
) -> Any:
    """(S) given its core A Q: the −Q blocks counted once per pair."""
    minus_Q = arith.decision(-1.0)
    return _stein_layout(arith.block, minus_Q, X11, minus_Q, arith.T)


def discrete_lq_tail(
    arith: Arith,
    X11: Any,
    X12: Any,
    W: Any,
    Dw: Any,
    *,
    Pi: Any = None,
    g: Any = None,
    symmetric: bool = False,
) -> Any:
    """(S-LQ) given its core A Q: −Q and Π counted once per pair."""
    if Pi is None:
        raise ValueError("the discrete LQ criterion needs Π")
    minus_Q = arith.decision(-1.0)
    return _stein_layout(arith.block, minus_Q, X11, arith.weighted(minus_Q, Pi), arith.T)


def _brl_layout(
    block: Any,
    minus_Q: Any,
    AQ: Any,
    Bw: Any,
    CQ: Any,
    Dw: Any,
    w_block: Any,
    z_block: Any,
    zero: Any,
    T: Any,
) -> Any:
    """(S-BRL) in all its forms; ``zero(rows, cols)`` gives the zero blocks."""
    n, nw, nz = AQ.shape[-1], Bw.shape[-1], CQ.shape[-2]
    return block(
        [
            [minus_Q, AQ, Bw, zero(n, nz)],
            [T(AQ), minus_Q, zero(n, nw), T(CQ)],
            [T(Bw), zero(nw, n), w_block, T(Dw)],
            [zero(nz, n), CQ, Dw, z_block],
        ]
    )


def _brl_blocks(ops: Ops, Q: Any, d: LoopData, w_weight: Any, z_weight: Any) -> Any:
    A, Bw, C, Dw = (ops.const(x) for x in (d.A, d.Bw, d.C, d.Dw))
    nw, nz = d.Bw.shape[1], d.C.shape[0]

    def zero(rows: int, cols: int) -> Any:
        return ops.const(np.zeros((rows, cols)))

    return _brl_layout(
        ops.block,
        -Q,
        ops.mm(A, Q),
        Bw,
        ops.mm(C, Q),
        Dw,
        ops.const(np.eye(nw)) * (-w_weight),
        ops.const(np.eye(nz)) * (-z_weight),
        zero,
        _t,
    )


def discrete_bounded_real(ops: Ops, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
    """The discrete bounded-real LMI (S-BRL), with g = γ²."""
    return _brl_blocks(ops, Q, d, g, 1.0)


def discrete_bounded_real_symmetric(
    ops: Ops, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None
) -> Any:
    """(S-BRL) in the form linear in γ (here ``g`` = γ), what the solver sees.

    The congruence diag(√γ I, √γ I, I/√γ, √γ I) of (S-BRL) with Q̂ = γ Q gives
    [[−Q̂, A Q̂, B_w, 0], [·, −Q̂, 0, Q̂ Cᵀ], [·, 0, −γ I, D_wᵀ], [0, C Q̂, D_w, −γ I]]:
    the two are equivalent, as for eq. (23); certificates are verified on (S-BRL) with
    Q = Q̂/γ.
    """
    return _brl_blocks(ops, Q, d, g, g)


def discrete_bounded_real_core(arith: Arith) -> tuple[Any, Any, Any, Any]:
    """The core of (S-BRL) in a batched arithmetic: (A Q, B_w, C Q, D_w)."""
    return arith.product("A"), arith.data("Bw"), arith.product("C"), arith.data("Dw")


def discrete_bounded_real_tail(
    arith: Arith,
    X11: Any,
    X12: Any,
    W: Any,
    Dw: Any,
    *,
    Pi: Any = None,
    g: Any = None,
    symmetric: bool = False,
) -> Any:
    """(S-BRL) given its core: −Q, −g I and −I (−g I with ``symmetric``) once per pair."""
    if g is None:
        raise ValueError("the discrete bounded-real LMI needs γ²")
    w_block = arith.eye_block(Dw.shape[-1], g)
    z_block = arith.eye_block(Dw.shape[-2], g if symmetric else None)
    return _brl_layout(
        arith.block, arith.decision(-1.0), X11, X12, W, Dw, w_block, z_block, arith.zeros, arith.T
    )


def delta_congruence(n: int, order: int, sample_time: float) -> np.ndarray:
    """S of the δ-operator form: S F Sᵀ with Q = Ts Q_δ is (δ-BRL), or (S)'s δ form.

    S = diag(I/Ts, I/√Ts, I)·[[I, I, 0], [0, I, 0], [0, 0, I]] of order ``order`` (the
    first two block rows are the two n-blocks of (S) and (S-BRL)); invertible, so
    S F Sᵀ ≺ 0 ⇔ F ≺ 0 (module docstring).  For the solver only: certificates are
    verified on F itself.
    """
    Ts = float(sample_time)
    if not (np.isfinite(Ts) and Ts > 0) or order < 2 * n:
        raise ValueError(f"delta_congruence: needs Ts > 0 and order ≥ 2n, got {Ts!r}, {order}")
    S = np.eye(order)
    eye = np.eye(n)
    S[:n, :n] = eye / Ts
    S[:n, n : 2 * n] = eye / Ts
    S[n : 2 * n, n : 2 * n] = eye / np.sqrt(Ts)
    return S
