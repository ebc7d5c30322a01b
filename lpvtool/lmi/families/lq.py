"""Eq. (4) and Theorem 3.2, eq. (22): A_cl Q + Q A_clᵀ + Π ≺ 0, the LQ criterion."""

from __future__ import annotations

from typing import Any

from lpvtool.lmi.families.lyapunov import lyapunov_lmi
from lpvtool.lmi.families.ops import Arith, LoopData, Ops

__all__ = ["LQ_MEANING", "lq_criterion", "lq_tail"]

#: What eq. (22) proves, stated precisely (the paper says only "satisfies the LQ criterion").
LQ_MEANING = (
    "with P = Q⁻¹, (22) gives d/dt xᵀPx ≤ −xᵀPΠPx along every admissible θ(t), hence "
    "∫ xᵀ(PΠP)x dt ≤ x0ᵀPx0 and quadratic stability; J = ∫ xᵀΠx dt is then finite. "
    "(22) is feasible exactly when (11) is (scale Q up), so it bounds J only through Q"
)


def lq_criterion(ops: Ops, Q: Any, d: LoopData, *, Pi: Any = None, g: Any = None) -> Any:
    """A Q + Q Aᵀ + Π (eq. 4; Theorem 3.2 eq. 22)."""
    return lyapunov_lmi(ops, Q, d) + ops.const(Pi)


def lq_tail(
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
    """Eq. (22) given its core X11: X11 + Π, Π counted once per pair."""
    if Pi is None:
        raise ValueError("the LQ criterion needs Π")
    return arith.weighted(X11, Pi)
