"""Theorem 2.1, eq. (3), and Lemma 3.1, eq. (11): A Q + Q Aᵀ ≺ 0 (A = A_cl,i in eq. 11)."""

from __future__ import annotations

from typing import Any

from lpvtool.lmi.families.ops import Arith, LoopData, Ops

__all__ = ["lyapunov_core", "lyapunov_lmi", "lyapunov_tail"]


def lyapunov_lmi(ops: Ops, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
    """A Q + Q Aᵀ (Theorem 2.1 eq. 3; Lemma 3.1 eq. 11)."""
    A = ops.const(d.A)
    AQ = ops.mm(A, Q)
    return AQ + AQ.T


def lyapunov_core(arith: Arith) -> tuple[Any, None, None, None]:
    """The core of eqs. (11) and (22) in a batched arithmetic: X11 = A Q + Q Aᵀ."""
    return arith.sym(arith.product("A")), None, None, None


def lyapunov_tail(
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
    """Eq. (11) given its core X11 = A Q + Q Aᵀ (or P A + Aᵀ P + Ṗ): X11 itself."""
    return X11
