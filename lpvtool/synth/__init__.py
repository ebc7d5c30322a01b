"""Vertex-gain synthesis: design and certificate from one convex problem.

Polytopic state-feedback synthesis of Gahinet, Apkarian and Chilali (1996) and the
parallel distributed compensation of Tanaka and Wang: with Y_i = K_i Q and one common
Q ≻ 0 the closed-loop conditions of Lemma 3.1 (eq. 11) and Theorem 3.2 — the
bounded-real form of eq. (23) and the guaranteed-cost form of eq. (22) — become linear
in (Q, Y_1 … Y_N).  They are imposed under the conditions analysis would choose
(:mod:`lpvtool.lmi.relaxations.conditions`): vertex conditions when B and D are θ-free (exact for
the interpolated controller K(θ) = Σ α_i K_i), the pairwise G_ii, G_ij + G_ji
conditions for a multi-affine plant with varying B, all pairs in β-coordinates for a
rational plant with one common denominator; any other plant is refused.  The
bounded-real LMIs of γ are then refined on Bernstein cells with one Q and the box's
vertex gains (:mod:`lpvtool.synth.refine`), never worse than those.  LMI regions
follow Chilali and Gahinet (1996), the gain bound and the guaranteed cost Boyd, El
Ghaoui, Feron and Balakrishnan (1994, §7).  The state and time scaling of
:mod:`lpvtool.lmi.conic.scaling` conditions every SDP; every result is re-verified on
interval enclosures of the original data, and certified only by ``check``.
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING

from lpvtool._exports import lazy_exports

if TYPE_CHECKING:  # the names for type checkers; at run time each loads on first use
    from lpvtool.synth.run import *  # noqa: F403
    from lpvtool.synth.types import *  # noqa: F403


def _submodules() -> tuple[ModuleType, ...]:
    import lpvtool.synth.run
    import lpvtool.synth.types

    return (lpvtool.synth.run, lpvtool.synth.types)


#: The ``__all__`` of each submodule, imported on first use (:mod:`lpvtool._exports`).
__getattr__ = lazy_exports(__name__, _submodules)
