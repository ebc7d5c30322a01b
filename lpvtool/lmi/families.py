"""The LMI families of the paper, written once for PICOS and for numpy.

Each builder returns the matrix F(Q; data) whose negative definiteness is the
condition; the same code runs on PICOS expressions (to solve, on scaled data)
and on float64 arrays (to verify, on the original data), so that what is
verified is exactly what was solved.

- :func:`lyapunov` — Theorem 2.1, eq. (3): A_i Q + Q A_iᵀ ≺ 0; closed loop,
  Lemma 3.1, eq. (11), with A_cl,i = A_i − B_i K_i.
- :func:`lq_criterion` — eq. (4) and Theorem 3.2, eq. (22):
  A_cl,i Q + Q A_cl,iᵀ + Π ≺ 0.
- :func:`bounded_real` — eq. (6) and Theorem 3.2, eq. (23):
  [[A Q + Q Aᵀ, B_w, Q Cᵀ], [B_wᵀ, −γ² I, D_wᵀ], [C Q, D_w, −I]] ≺ 0.
- :func:`bounded_real_schur` — the Schur complement of eq. (23) in P = Q⁻¹, the form
  in which γ_min is solved (order n + n_w, linear in (P, γ²)); certificates are still
  verified on (23) itself with Q = P⁻¹.

Every builder is affine in the data (A, B_w, C, D_w) for fixed Q and γ², with
constant blocks (Π, −γ² I, −I).  Hence for weights w_ij ≥ 0 with Σ w_ij = 1,
Σ w_ij F(Q; data_ij) = F(Q; Σ w_ij data_ij): this is what makes the vertex,
pairwise and all-pairs conditions of :mod:`lpvtool.lmi.relaxations.conditions` proofs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

__all__ = [
    "FAMILIES",
    "Family",
    "LoopData",
    "NUMPY",
    "PICOS",
    "bounded_real",
    "bounded_real_schur",
    "bounded_real_symmetric",
    "lq_criterion",
    "lyapunov",
]

Family = Literal["lyapunov", "lq", "brl"]


@dataclass(frozen=True)
class LoopData:
    """Closed-loop data of one term G_ij: A = A_i − B_i K_j, C = C_i − D_i K_j."""

    A: np.ndarray
    Bw: np.ndarray
    C: np.ndarray
    Dw: np.ndarray

    #: The field names, in order.
    FIELDS: ClassVar[tuple[str, ...]] = ("A", "Bw", "C", "Dw")

    def transformed(self, T: np.ndarray, time_scale: float) -> LoopData:
        """Data after x = T x̃ and τ = c t: (T⁻¹AT/c, T⁻¹B_w/c, C T, D_w)."""
        Tinv = np.linalg.inv(T)
        return LoopData(
            Tinv @ self.A @ T / time_scale, Tinv @ self.Bw / time_scale, self.C @ T, self.Dw
        )


class _Ops:
    """Linear-algebra primitives shared by numpy and PICOS builders."""

    def __init__(
        self,
        const: Callable[[Any], Any],
        mm: Callable[[Any, Any], Any],
        block: Callable[[Any], Any],
    ) -> None:
        self.const = const
        self.mm = mm
        self.block = block


def _picos_constant(x: Any) -> Any:
    import picos  # imported on first use: the default solve path never needs PICOS

    return picos.Constant(x)


def _picos_block(rows: Any) -> Any:
    import picos

    return picos.block(rows)


NUMPY = _Ops(lambda x: np.asarray(x, dtype=float), lambda a, b: a @ b, np.block)
PICOS = _Ops(_picos_constant, lambda a, b: a * b, _picos_block)


def lyapunov(ops: _Ops, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
    """A Q + Q Aᵀ (Theorem 2.1 eq. 3; Lemma 3.1 eq. 11)."""
    A = ops.const(d.A)
    AQ = ops.mm(A, Q)
    return AQ + AQ.T


def lq_criterion(ops: _Ops, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
    """A Q + Q Aᵀ + Π (eq. 4; Theorem 3.2 eq. 22)."""
    return lyapunov(ops, Q, d) + ops.const(Pi)


def _bounded_real_blocks(ops: _Ops, Q: Any, d: LoopData, w_weight: Any, z_weight: Any) -> Any:
    """[[A Q + Q Aᵀ, B_w, Q Cᵀ], [B_wᵀ, −w I, D_wᵀ], [C Q, D_w, −z I]]."""
    A, Bw, C, Dw = (ops.const(x) for x in (d.A, d.Bw, d.C, d.Dw))
    nw = d.Bw.shape[1]
    nz = d.C.shape[0]
    AQ = ops.mm(A, Q)
    CQ = ops.mm(C, Q)
    return ops.block(
        [
            [AQ + AQ.T, Bw, CQ.T],
            [Bw.T, ops.const(np.eye(nw)) * (-w_weight), Dw.T],
            [CQ, Dw, ops.const(np.eye(nz)) * (-z_weight)],
        ]
    )


def bounded_real(ops: _Ops, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
    """Bounded-real block matrix of eq. (6) / Theorem 3.2 eq. (23), with g = γ²."""
    return _bounded_real_blocks(ops, Q, d, g, 1.0)


def bounded_real_symmetric(ops: _Ops, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
    """The same condition as (23) in the form linear in γ (here ``g`` = γ).

    [[A Q̂ + Q̂ Aᵀ, B_w, Q̂ Cᵀ], [B_wᵀ, −γ I, D_wᵀ], [C Q̂, D_w, −γ I]] ≺ 0 is the
    congruence diag(√γ I, I/√γ, √γ I) of (23) with Q̂ = γ Q, so the two are
    equivalent.  It is what the solver sees (γ is O(1) where γ² may be 10³);
    certificates are verified on (23) itself with Q = Q̂/γ.
    """
    return _bounded_real_blocks(ops, Q, d, g, g)


def bounded_real_schur(
    ops: _Ops, P: Any, d: LoopData, *, Pi: Any = None, g: Any = None, count: int = 1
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
    return ops.block([[top, PB], [PB.T, wblock]]) + F0


FAMILIES: dict[str, Callable[..., Any]] = {
    "lyapunov": lyapunov,
    "lq": lq_criterion,
    "brl": bounded_real,
    "brl_symmetric": bounded_real_symmetric,
    "brl_schur": bounded_real_schur,
}
