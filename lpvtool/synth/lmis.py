"""The synthesis LMIs, written once for PICOS (to solve) and numpy/intervals (to verify).

Every closed-loop condition of Lemma 3.1 and Theorem 3.2 involves the closed loop
only through Z = A_cl Q = A Q − B K Q and W = C_cl Q = C Q − D K Q.  With the change
of variables Y_j = K_j Q of Gahinet, Apkarian and Chilali (1996) and Tanaka–Wang's
parallel distributed compensation, Z_ij = A_i Q − B_i Y_j and W_ij = C_i Q − D_i Y_j
are linear in (Q, Y_1 … Y_N), and so is every block below.  The same functions
build the matrix from (Z, W, Q) given as PICOS expressions (synthesis) or as
numbers / interval arrays with Z = A_cl Q (verification of the synthesised K on the
original data), so what is verified is what was solved.

- :func:`bounded_real_block` — Theorem 3.2 eq. (23), the bounded-real lemma
  [[Z + Zᵀ, B_w, Wᵀ], [B_wᵀ, −w I, D_wᵀ], [W, D_w, −z I]] ≺ 0: (w, z) = (γ², 1) is
  (23) itself; (w, z) = (γ, γ) its congruence with Q̂ = γ Q, linear in γ.
- :func:`guaranteed_cost_block` — eq. (22) in synthesis form (Boyd et al. 1994 §7.2,
  guaranteed-cost control): [[Z + Zᵀ, W_qᵀ], [W_q, −I]] ≺ 0 with
  W_q = [Π^{1/2} Q; −R^{1/2} Y], i.e. A_cl Q + Q A_clᵀ + Q Π Q + Yᵀ R Y ≺ 0.
- :func:`decay_block`, :func:`disk_block`, :func:`sector_block` — LMI regions of
  Chilali and Gahinet (1996): Re λ ≤ −a, |λ| ≤ r, and the conic sector of half-angle
  φ = arccos ζ (damping ≥ ζ), each M_D(A, Q) = L ⊗ Q + M ⊗ (A Q) + Mᵀ ⊗ (A Q)ᵀ ≺ 0.

Each block is affine in (Z, W) with constant parts that depend on Q alone, so for
weights w_ij ≥ 0 summing to one, Σ w_ij F(Z_ij, W_ij) = F(Σ w_ij Z_ij, Σ w_ij W_ij):
the vertex, pairwise and all-pairs conditions of :mod:`lpvtool.lmi.relaxations.conditions` are
proofs for these blocks exactly as for the analysis ones.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from lpvtool.lmi.families import LoopData, bounded_real_layout

__all__ = [
    "bounded_real_block",
    "closed_loop_builder",
    "decay_block",
    "disk_block",
    "guaranteed_cost_block",
    "sector_block",
]


def _eye(ops: Any, k: int) -> Any:
    return ops.const(np.eye(k))


def bounded_real_block(ops: Any, Z: Any, W: Any, Q: Any, d: LoopData, *, w: Any, z: Any) -> Any:
    """[[Z + Zᵀ, B_w, Wᵀ], [B_wᵀ, −w I, D_wᵀ], [W, D_w, −z I]] (Theorem 3.2, eq. 23)."""
    Bw, Dw = ops.const(d.Bw), ops.const(d.Dw)
    nw, nz = d.Bw.shape[1], d.C.shape[0]
    return bounded_real_layout(
        ops.block, Z + Z.T, Bw, W, Dw, _eye(ops, nw) * (-w), _eye(ops, nz) * (-z)
    )


def guaranteed_cost_block(ops: Any, Z: Any, W: Any, Q: Any, d: LoopData) -> Any:
    """[[Z + Zᵀ, Wᵀ], [W, −I]] with W = C_q,cl Q (eq. 22, guaranteed-cost form)."""
    return ops.block([[Z + Z.T, W.T], [W, _eye(ops, d.C.shape[0]) * -1.0]])


def decay_block(ops: Any, Z: Any, W: Any, Q: Any, d: LoopData, *, a: float) -> Any:
    """Z + Zᵀ + 2a Q: Re λ ≤ −a for frozen θ; V = xᵀQ⁻¹x decays at rate 2a for all θ(t)."""
    return Z + Z.T + Q * (2.0 * a)


def disk_block(ops: Any, Z: Any, W: Any, Q: Any, d: LoopData, *, r: float) -> Any:
    """[[−r Q, Z], [Zᵀ, −r Q]]: the disk |λ| ≤ r (L = −r I₂, M = [[0, 1], [0, 0]])."""
    return ops.block([[Q * (-r), Z], [Z.T, Q * (-r)]])


def sector_block(ops: Any, Z: Any, W: Any, Q: Any, d: LoopData, *, zeta: float) -> Any:
    """[[s(Z + Zᵀ), c(Z − Zᵀ)], [c(Zᵀ − Z), s(Z + Zᵀ)]], s = sin φ, c = cos φ, φ = arccos ζ.

    The conic sector {λ : |Im λ| ≤ −Re λ tan φ}, i.e. damping ratio ≥ ζ = cos φ.
    """
    phi = math.acos(zeta)
    s, c = math.sin(phi), math.cos(phi)
    S = Z + Z.T
    D = Z - Z.T
    return ops.block([[S * s, D * c], [D.T * c, S * s]])


def closed_loop_builder(block: Callable[..., Any], **params: Any) -> Callable[..., Any]:
    """A builder ``(ops, Q, d, *, Pi, g)`` for :func:`lpvtool.lmi.verify.verify_certificate`.

    ``d`` holds closed-loop data (A = A_i − B_i K_j, C = C_i − D_i K_j), so that
    Z = A_cl Q and W = C_cl Q: the very matrices of the synthesis with Y_j = K_j Q.
    ``g`` (the verifier's scalar) is passed as the block's ``w`` when the block takes one.
    """

    def builder(ops: Any, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
        Q = ops.const(Q)  # intervals: every product below is then enclosed
        Z = ops.mm(ops.const(d.A), Q)
        W = ops.mm(ops.const(d.C), Q)
        if block is bounded_real_block:
            return block(ops, Z, W, Q, d, w=g, z=params.get("z", 1.0))
        return block(ops, Z, W, Q, d, **params)

    return builder
