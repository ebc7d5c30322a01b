"""Eq. (6) and Theorem 3.2, eq. (23): the bounded-real LMI, and its Schur complement in P.

    [[A Q + Q Aᵀ, B_w, Q Cᵀ], [B_wᵀ, −γ² I, D_wᵀ], [C Q, D_w, −I]] ≺ 0.

Its block layout is written once, in :func:`bounded_real_layout`; every form and every
arithmetic builds (23) through it:

- the Q-form of the builders (PICOS, numpy, intervals) and of the batched evaluations
  (interval enclosures, the float grid, the conic coefficients): (X11, X12, W) =
  (A Q + Q Aᵀ, B_w, C Q);
- the parameter-dependent P-form (Bernstein coefficients, PDLF grid):
  (P A + Aᵀ P + Ṗ, P B_w, C);
- the synthesis form in (Q, Y): (Z + Zᵀ, B_w, W) with Z = A Q − B Y, W = C Q − D Y.

The batched callers compute the core (X11, X12, W) in their own arithmetic and hand it
to :func:`bounded_real_tail`, which adds the constant blocks through their :class:`Arith`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from lpvtool.lmi.families.ops import Arith, LoopData, Ops

__all__ = [
    "bounded_real",
    "bounded_real_core",
    "bounded_real_layout",
    "bounded_real_schur",
    "bounded_real_schur_coefficients",
    "schur_layout",
    "bounded_real_symmetric",
    "bounded_real_tail",
]


def _transpose(x: Any) -> Any:
    return x.T


def bounded_real_layout(
    block: Callable[[Any], Any],
    X11: Any,
    X12: Any,
    W: Any,
    Dw: Any,
    w_block: Any,
    z_block: Any,
    *,
    T: Callable[[Any], Any] = _transpose,
) -> Any:
    """Eq. (23) in all its forms: [[X11, X12, Wᵀ], [X12ᵀ, w_block, D_wᵀ], [W, D_w, z_block]].

    ``block`` and ``T`` (the transpose over the last two axes) are the caller's
    arithmetic; the layout is linear in all its blocks at once.
    """
    return block([[X11, X12, T(W)], [T(X12), w_block, T(Dw)], [W, Dw, z_block]])


def schur_layout(
    block: Callable[[Any], Any],
    top: Any,
    PB: Any,
    w_block: Any,
    *,
    T: Callable[[Any], Any] = _transpose,
) -> Any:
    """The P-linear part of the Schur complement of (23): [[top, P B_w], [(P B_w)ᵀ, w_block]].

    The constant part [C D_w]ᵀ[C D_w] / c is added by the caller
    (:func:`bounded_real_schur`, and the conic coefficients of
    :mod:`lpvtool.lmi.conic.assemble`).
    """
    return block([[top, PB], [T(PB), w_block]])


def _bounded_real_blocks(ops: Ops, Q: Any, d: LoopData, w_weight: Any, z_weight: Any) -> Any:
    """[[A Q + Q Aᵀ, B_w, Q Cᵀ], [B_wᵀ, −w I, D_wᵀ], [C Q, D_w, −z I]]."""
    A, Bw, C, Dw = (ops.const(x) for x in (d.A, d.Bw, d.C, d.Dw))
    nw = d.Bw.shape[1]
    nz = d.C.shape[0]
    AQ = ops.mm(A, Q)
    CQ = ops.mm(C, Q)
    return bounded_real_layout(
        ops.block,
        AQ + AQ.T,
        Bw,
        CQ,
        Dw,
        ops.const(np.eye(nw)) * (-w_weight),
        ops.const(np.eye(nz)) * (-z_weight),
    )


def bounded_real(ops: Ops, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
    """Bounded-real block matrix of eq. (6) / Theorem 3.2 eq. (23), with g = γ²."""
    return _bounded_real_blocks(ops, Q, d, g, 1.0)


def bounded_real_symmetric(ops: Ops, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
    """The same condition as (23) in the form linear in γ (here ``g`` = γ).

    [[A Q̂ + Q̂ Aᵀ, B_w, Q̂ Cᵀ], [B_wᵀ, −γ I, D_wᵀ], [C Q̂, D_w, −γ I]] ≺ 0 is the
    congruence diag(√γ I, I/√γ, √γ I) of (23) with Q̂ = γ Q, so the two are
    equivalent.  It is what the solver sees (γ is O(1) where γ² may be 10³);
    certificates are verified on (23) itself with Q = Q̂/γ.
    """
    return _bounded_real_blocks(ops, Q, d, g, g)


def bounded_real_core(arith: Arith) -> tuple[Any, Any, Any, Any]:
    """The core of (23) in a batched arithmetic: (A Q + Q Aᵀ, B_w, C Q, D_w)."""
    X11 = arith.sym(arith.product("A"))
    return X11, arith.data("Bw"), arith.product("C"), arith.data("Dw")


def bounded_real_tail(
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
    """Eq. (23) given its core: the w and z blocks −g I and −I (−g I with ``symmetric``).

    ``g`` is γ² of (23), or γ in the symmetric form (:func:`bounded_real_symmetric`);
    both are counted once per pair of the LMI.
    """
    if g is None:
        raise ValueError("the bounded-real LMI needs γ²")
    w_block = arith.eye_block(Dw.shape[-1], g)
    z_block = arith.eye_block(Dw.shape[-2], g if symmetric else None)
    return bounded_real_layout(arith.block, X11, X12, W, Dw, w_block, z_block, T=arith.T)


def bounded_real_schur(
    ops: Ops, P: Any, d: LoopData, *, Pi: Any = None, g: Any = None, count: int = 1
) -> Any:
    """The Schur complement of eq. (23) in P = Q⁻¹ (here ``g`` = γ²), for ``count`` pairs.

    ``d`` holds the data summed over the ``count`` pairs of one LMI (S_A, S_B, S_C, S_D):
    [[S_Aᵀ P + P S_A + S_Cᵀ S_C / c, P S_B + S_Cᵀ S_D / c], [·, S_Dᵀ S_D / c − c γ² I]].

    Equivalence with (23) (docs/theory.md, "γ_min in the Schur complement of eq. (23)"): the sum
    of (23) over the c pairs is c·F(Q; d̄) with d̄ the mean data, since F is affine in
    the data with constant blocks −γ² I, −I.  The congruence diag(P, I, I), P = Q⁻¹ ≻ 0,
    maps F(Q; d̄) to [[Āᵀ P + P Ā, P B̄, C̄ᵀ], [B̄ᵀ P, −γ² I, D̄ᵀ], [C̄, D̄, −I]], and
    since −I ≺ 0 this is ≺ 0 exactly when its Schur complement
    [[Āᵀ P + P Ā + C̄ᵀ C̄, P B̄ + C̄ᵀ D̄], [·, D̄ᵀ D̄ − γ² I]] is (Boyd et al. 1994, §2.1);
    times c it is this matrix.  So each LMI, and a common Q = P⁻¹ for all of them, holds
    in one form exactly when in the other, whatever θ-dependence the data come from: the
    equivalence is per LMI, on the data the conditions give it.  F is affine in (P, γ²).
    """
    A, Bw = ops.const(d.A), ops.const(d.Bw)
    CD = np.concatenate([np.asarray(d.C, dtype=float), np.asarray(d.Dw, dtype=float)], axis=1)
    nw = d.Bw.shape[1]
    top = ops.mm(A.T, P) + ops.mm(P, A)
    PB = ops.mm(P, Bw)
    F0 = ops.const(CD.T @ CD / count)
    wblock = ops.const(np.eye(nw)) * (-count * g)
    return schur_layout(ops.block, top, PB, wblock) + F0


def _swap(x: np.ndarray) -> np.ndarray:
    return np.swapaxes(x, -1, -2)


def bounded_real_schur_coefficients(
    d: LoopData, count: np.ndarray, E: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F_P, F_t, F_0) of the Schur complement of eq. (23) in P = Q⁻¹, linear in (P, t = γ²).

    The conic coefficients of the direct assembly (:mod:`lpvtool.lmi.conic.assemble`):
    F_P over the svec basis ``E`` (m, n, n), F_t the coefficient of t, F_0 the constant.
    For one LMI with the data summed over its c pairs (S_A, S_B, S_C, S_D):
    [[S_Aᵀ P + P S_A + S_Cᵀ S_C / c, P S_B + S_Cᵀ S_D / c], [·, S_Dᵀ S_D / c − c t I]],
    which is c times :func:`bounded_real_schur` of the mean data.
    """
    A, Bw, C, Dw = (np.asarray(x, dtype=np.float64) for x in (d.A, d.Bw, d.C, d.Dw))
    L, n, _ = A.shape
    nw = Bw.shape[2]
    m = E.shape[0]
    cnt = count.astype(np.float64)
    EA = np.einsum("kij,ljm->lkim", E, A)
    EB = np.einsum("kij,ljm->lkim", E, Bw)
    FP = schur_layout(np.block, EA + _swap(EA), EB, np.zeros((L, m, nw, nw)), T=_swap)
    CD = np.concatenate([C, Dw], axis=2)
    F0 = np.einsum("lzi,lzj->lij", CD, CD) / cnt[:, None, None]
    t_block = np.zeros((L, nw, nw))
    w = np.arange(nw)
    t_block[:, w, w] = -cnt[:, None]
    Ft = schur_layout(np.block, np.zeros((L, n, n)), np.zeros((L, n, nw)), t_block, T=_swap)
    return FP, Ft, F0
