"""Options, problem description and result of a vertex-gain synthesis (frozen data)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from lpvtool.errors import SynthesisInfeasible
from lpvtool.lmi.conic.solve import SolverClaim, SolverOptions
from lpvtool.lmi.relaxations.conditions import Hypothesis
from lpvtool.lmi.verify import Verification
from lpvtool.numerics.arrays import readonly
from lpvtool.spec.schema import SYNTHESIS_OBJECTIVES

__all__ = [
    "OBJECTIVES",
    "Objective",
    "Region",
    "SynthesisInfeasible",
    "SynthesisOptions",
    "SynthesisProblem",
    "SynthesisResult",
    "UncontrollableMode",
    "verification_status",
]

Objective = Literal["l2_gain", "lq_cost", "decay", "feasible", "actuator_region"]
OBJECTIVES: tuple[str, ...] = SYNTHESIS_OBJECTIVES
# SynthesisInfeasible is re-exported: it lives in lpvtool.errors, where outcomes are classified.


def _positive(name: str, value: float | None, *, allow_zero: bool = False) -> None:
    if value is None:
        return
    ok = math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        bound = "≥ 0" if allow_zero else "> 0"
        raise ValueError(f"{name}: expected a finite number {bound}, found {value!r}")


@dataclass(frozen=True)
class Region:
    """An LMI region of Chilali and Gahinet (1996) for the closed-loop poles.

    ``decay``: Re λ ≤ −decay; ``damping``: the conic sector of damping ratio ≥ ζ;
    ``max_speed``: the disk |λ| ≤ max_speed centred at the origin.  With one common
    Q, ``decay`` also bounds the decay rate of the LPV loop for every θ(t)
    (xᵀQ⁻¹x decays at least like e^{−2·decay·t}); ``damping`` and ``max_speed`` hold
    for θ frozen anywhere in the box.
    """

    decay: float | None = None
    damping: float | None = None
    max_speed: float | None = None
    center: float | None = None

    def __post_init__(self) -> None:
        _positive("Region.decay", self.decay, allow_zero=True)
        if self.center is not None and (self.max_speed is None or not math.isfinite(self.center)):
            raise ValueError(
                f"Region.center: needs max_speed and a finite value, found {self.center!r}"
            )
        _positive("Region.max_speed", self.max_speed)
        if self.damping is not None and not (0 < self.damping < 1):
            # ζ = 1 is the negative real axis: no strict LMI region has empty interior there.
            raise ValueError(f"Region.damping: expected 0 < ζ < 1, found {self.damping!r}")

    @property
    def empty(self) -> bool:
        """No constraint on the poles."""
        return self.decay is None and self.damping is None and self.max_speed is None

    def contains(self, lam: complex) -> bool:
        """Whether λ lies strictly inside the region (the LMIs are strict)."""
        if self.decay is not None and not lam.real < -self.decay:
            return False
        if self.max_speed is not None and not abs(lam - (self.center or 0.0)) < self.max_speed:
            return False
        if self.damping is not None:
            tan_phi = math.tan(math.acos(self.damping))
            if not (lam.real < 0 and abs(lam.imag) < -lam.real * tan_phi):
                return False
        return True

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        out: dict[str, object] = {
            "decay": self.decay,
            "damping": self.damping,
            "max_speed": self.max_speed,
        }
        if self.center is not None:  # discrete disks only; absent otherwise (reports unchanged)
            out["center"] = self.center
        return out


@dataclass(frozen=True)
class SynthesisOptions:
    """What to synthesise and how; built once, validated on construction.

    Attributes
    ----------
    objective
        ``l2_gain`` (minimise γ of eq. 23; with ``gamma`` set, feasibility at γ),
        ``lq_cost`` (minimise the guaranteed LQ cost bound), ``decay`` (maximise the
        decay rate by bisection) or ``feasible`` (at ``gamma`` if given, else
        quadratic stabilisation within ``region``).
    gamma
        A γ to reach (l2_gain / feasible), or to impose too (lq_cost / decay).
    max_gain
        κ: every ‖K_i‖₂ ≤ κ.
    region
        LMI region for the closed-loop poles.
    Pi, R
        Weights of the guaranteed cost J = ∫ xᵀΠx + uᵀRu dt (default Π = I, R = 0).
    x0
        Initial state of the cost bound J ≤ x0ᵀ Q⁻¹ x0; None: the trace bound
        E J ≤ tr Q⁻¹ for E x0 x0ᵀ = I.
    max_rounds, rtol
        Convex–concave rounds of the gain bound, and the relative improvement below
        which they stop.
    decay_rtol
        Relative width at which the decay bisection stops.
    refine, refine_max_lmis
        Whether the Bernstein conditions of γ are refined (cells and elevation, one Q:
        :mod:`lpvtool.synth.refine`), and the most coefficient LMIs they may reach.
    """

    objective: Objective = "l2_gain"
    gamma: float | None = None
    max_gain: float | None = None
    region: Region = field(default_factory=Region)
    Pi: np.ndarray | None = None
    R: np.ndarray | None = None
    x0: np.ndarray | None = None
    solver: SolverOptions = field(default_factory=SolverOptions)
    max_rounds: int = 80
    rtol: float = 1e-5
    decay_rtol: float = 1e-4
    refine: bool = True
    refine_max_lmis: int = 120

    def __post_init__(self) -> None:
        if self.objective not in OBJECTIVES:
            raise ValueError(
                f"SynthesisOptions.objective: expected one of {', '.join(OBJECTIVES)}, "
                f"found {self.objective!r}"
            )
        _positive("SynthesisOptions.gamma", self.gamma)
        _positive("SynthesisOptions.max_gain", self.max_gain)
        _positive("SynthesisOptions.rtol", self.rtol)
        _positive("SynthesisOptions.decay_rtol", self.decay_rtol)
        if self.max_rounds < 1:
            raise ValueError(f"SynthesisOptions.max_rounds: expected ≥ 1, found {self.max_rounds}")
        for name in ("Pi", "R", "x0"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, readonly(getattr(self, name)))


@dataclass(frozen=True)
class UncontrollableMode:
    """A mode λ of A_i that no gain can move: [A_i − λI, B_i] loses rank (PBH)."""

    vertex: int
    label: str
    eigenvalue: complex
    ratio: float  # σ_min/σ_max of the PBH matrix (0 when B_i = 0)

    def describe(self) -> str:
        """One phrase for messages."""
        lam = self.eigenvalue
        text = f"{lam.real:.6g}" if lam.imag == 0 else f"{lam.real:.6g}{lam.imag:+.6g}j"
        why = "B_i = 0" if self.ratio == 0 else f"PBH σ_min/σ_max = {self.ratio:.1e}"
        return f"λ = {text} at {self.label} ({why})"


@dataclass(frozen=True)
class SynthesisProblem:
    """Which convex problem produced the gains: theorem, conditions, objective, options."""

    theorem: str
    objective: Objective
    conditions: str
    reason: str
    hypotheses: tuple[Hypothesis, ...]
    n_lmis: int
    gamma: float | None
    max_gain: float | None
    region: Region
    gain_bound: str
    cost_meaning: str | None = None
    #: The refined Bernstein conditions' path (:mod:`lpvtool.synth.refine`), if refined.
    refinement: dict[str, object] | None = None

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "refinement": self.refinement,
            "theorem": self.theorem,
            "objective": self.objective,
            "conditions": self.conditions,
            "reason": self.reason,
            "hypotheses": [h.as_dict() for h in self.hypotheses],
            "n_lmis": self.n_lmis,
            "gamma": self.gamma,
            "max_gain": self.max_gain,
            "region": self.region.as_dict(),
            "gain_bound": self.gain_bound,
            "cost_meaning": self.cost_meaning,
        }


@dataclass(frozen=True, eq=False)
class SynthesisResult:
    """Synthesised vertex gains and what the synthesis itself claims about them.

    ``gamma``, ``cost`` and ``decay`` are the synthesis's own values, re-verified on
    interval enclosures of the original data (``verifications``, one per LMI
    family); a certificate of the gains comes only from ``check``
    (:func:`lpvtool.analysis.run_check`).
    ``Q`` is the matrix of the verified LMIs in the original coordinates (for
    ``l2_gain`` the Q of eq. 23 at γ).
    """

    K: np.ndarray
    Q: np.ndarray
    problem: SynthesisProblem
    claim: SolverClaim
    verifications: tuple[tuple[str, Verification], ...]
    gamma: float | None = None
    cost: float | None = None
    decay: float | None = None
    rounds: int = 1
    history: tuple[float, ...] = ()
    message: str = ""
    #: what an implementation should know (:func:`lpvtool.synth.realism.implementation_warnings`)
    warnings: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=float)
        if K.ndim != 3:
            raise ValueError(f"SynthesisResult.K: expected shape (N, m, n), found {K.shape}")
        Q = np.asarray(self.Q, dtype=float)
        if Q.shape != (K.shape[2], K.shape[2]):
            raise ValueError(
                f"SynthesisResult.Q: expected shape {(K.shape[2],) * 2} to match K {K.shape}, "
                f"found {Q.shape}"
            )
        object.__setattr__(self, "K", readonly(K))
        object.__setattr__(self, "Q", readonly(Q))
        object.__setattr__(self, "history", tuple(float(h) for h in self.history))

    @property
    def gain_norms(self) -> tuple[float, ...]:
        """‖K_i‖₂ of every vertex gain."""
        return tuple(float(np.linalg.norm(k, 2)) for k in self.K)

    @property
    def verified(self) -> bool:
        """Whether the synthesis LMIs hold for the returned K on the original data."""
        return bool(self.verifications) and all(v.verified for _, v in self.verifications)

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "problem": self.problem.as_dict(),
            "K": self.K.tolist(),
            "gain_norms": list(self.gain_norms),
            "gamma": self.gamma,
            "cost": self.cost,
            "decay": self.decay,
            "rounds": self.rounds,
            "history": list(self.history),
            "verified": self.verified,
            "verifications": {name: v.as_dict() for name, v in self.verifications},
            "claim": self.claim.as_dict(),
            "message": self.message,
            "warnings": list(self.warnings),
        }


def verification_status(verifications: tuple[tuple[str, Verification], ...]) -> str:
    """The synthesis message's verdict on its own LMIs: verified, or which failed and why."""
    if all(v.verified for _, v in verifications):
        return "verified on interval enclosures of the original data"
    failed = "; ".join(f"{name}: {v.message}" for name, v in verifications if not v.verified)
    return f"NOT verified: {failed}"
