"""Types of the PDLF tests: rate bounds, the parameter-dependent P(θ), the result.

See :mod:`lpvtool.lmi.pdlf.solve` for the conditions and references.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import product
from typing import Literal

import numpy as np

from lpvtool.lmi.conic.solve import SolverClaim
from lpvtool.lmi.families import FORM_KEY, Family
from lpvtool.lmi.verify import Verification

__all__ = [
    "LyapunovForm",
    "ParameterDependentP",
    "PdlfResult",
    "PdlfStatus",
    "RateBox",
]

LyapunovForm = Literal["common", "affine", "multiaffine"]
PdlfStatus = Literal["certified", "inconclusive", "not_applicable"]


@dataclass(frozen=True)
class RateBox:
    """Rate bounds θ̇_k ∈ [lower, upper] per parameter (units of θ_k per second).

    ``None`` for a parameter means arbitrarily fast: no bound is assumed. ``per_step``:
    the bounds are a discrete-time plant's, θ_k[k+1] − θ_k[k] ∈ [lower, upper] in units
    per sample (:mod:`lpvtool.spec.rates`).
    """

    names: tuple[str, ...]
    bounds: tuple[tuple[float, float] | None, ...]
    per_step: bool = False

    def __post_init__(self) -> None:
        if len(self.names) != len(self.bounds):
            raise ValueError(f"{len(self.names)} parameters but {len(self.bounds)} rate bounds")
        for name, b in zip(self.names, self.bounds, strict=True):
            if b is None:
                continue
            lo, hi = b
            if not (np.isfinite(lo) and np.isfinite(hi)) or lo > hi:
                raise ValueError(f"the rate bound of {name} must be finite with lo ≤ hi: {b}")

    @classmethod
    def arbitrary(cls, names: Sequence[str]) -> RateBox:
        """No rate bounds (θ(t) arbitrarily fast): P(θ) must be constant."""
        return cls(tuple(names), (None,) * len(names))

    @classmethod
    def frozen(cls, names: Sequence[str]) -> RateBox:
        """θ constant in time (every rate 0)."""
        return cls(tuple(names), ((0.0, 0.0),) * len(names))

    @property
    def bounded(self) -> tuple[int, ...]:
        """Indices of the parameters with a rate bound."""
        return tuple(k for k, b in enumerate(self.bounds) if b is not None)

    @property
    def arbitrary_rates(self) -> bool:
        """Whether no parameter has a rate bound."""
        return not self.bounded

    def scaled(self, factor: float) -> RateBox:
        """Every bound times ``factor`` ≥ 0 (unbounded parameters stay unbounded)."""
        if not (factor >= 0 and np.isfinite(factor)):
            raise ValueError(f"a rate scaling must be finite and ≥ 0, got {factor}")
        return RateBox(
            self.names,
            tuple(None if b is None else (b[0] * factor, b[1] * factor) for b in self.bounds),
            self.per_step,
        )

    def vertices(self, among: Sequence[int]) -> np.ndarray:
        """Vertices of the rate box of the parameters ``among`` (others 0), shape (R, q)."""
        q = len(self.names)
        axes = []
        for k in range(q):
            b = self.bounds[k]
            if k in among and b is not None:
                axes.append(sorted({float(b[0]), float(b[1])}))
            else:
                axes.append([0.0])
        return np.array(list(product(*axes)), dtype=float).reshape(-1, q)

    def describe(self) -> str:
        """Plain words: which rates the certificate assumes."""
        parts = []
        for name, b in zip(self.names, self.bounds, strict=True):
            if b is None:
                parts.append(f"{name} arbitrarily fast")
            elif b[0] == 0 and b[1] == 0:
                parts.append(f"{name} constant")
            elif self.per_step and b[0] == -b[1]:
                parts.append(f"|{name}[k+1] − {name}[k]| ≤ {b[1]:g} per step")
            elif self.per_step:
                parts.append(f"{name}[k+1] − {name}[k] ∈ [{b[0]:g}, {b[1]:g}] per step")
            elif b[0] == -b[1]:
                parts.append(f"|d{name}/dt| ≤ {b[1]:g}/s")
            else:
                parts.append(f"d{name}/dt ∈ [{b[0]:g}, {b[1]:g}]/s")
        return ", ".join(parts)

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form: {name: [lo, hi] or None (arbitrarily fast)}."""
        return {
            n: (None if b is None else [float(b[0]), float(b[1])])
            for n, b in zip(self.names, self.bounds, strict=True)
        }


@dataclass(frozen=True)
class ParameterDependentP:
    """P(θ) = Σ_b α_b(θ_S) P_b: multilinear over the parameters S it depends on.

    ``vertex_values[b]`` is P at vertex b of the sub-box of the parameters ``depends``
    (bit j of b ↔ ``depends[j]``, eq. 8 order); P is constant in the others.
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    depends: tuple[int, ...]
    vertex_values: np.ndarray
    form: LyapunovForm

    def __post_init__(self) -> None:
        if self.vertex_values.shape[0] != 2 ** len(self.depends):
            raise ValueError(
                f"P needs 2^{len(self.depends)} vertex values, got {self.vertex_values.shape[0]}"
            )

    def _weights(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(λ on S (M, s), bits (N_b, s), widths (s,))."""
        S = list(self.depends)
        lo, hi = np.asarray(self.lower)[S], np.asarray(self.upper)[S]
        lam = (np.atleast_2d(theta)[:, S] - lo) / (hi - lo)
        bits = (np.arange(2 ** len(S))[:, None] >> np.arange(len(S))[None, :]) & 1
        return lam, bits, hi - lo

    def at(self, theta: np.ndarray) -> np.ndarray:
        """P(θ) for θ of shape (q,) → (n, n) or (M, q) → (M, n, n)."""
        th = np.asarray(theta, dtype=float)
        lam, bits, _ = self._weights(th)
        w = np.prod(np.where(bits[None] == 1, lam[:, None, :], 1 - lam[:, None, :]), axis=2)
        out = np.tensordot(w, self.vertex_values, axes=(1, 0))
        return out[0] if th.ndim == 1 else out

    def rate_term(self, theta: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
        """Ṗ = Σ_k θ̇_k ∂P/∂θ_k at θ (shape as for :meth:`at`; θ̇ of shape (q,) or (M, q))."""
        th = np.asarray(theta, dtype=float)
        lam, bits, width = self._weights(th)
        rate = np.broadcast_to(np.atleast_2d(theta_dot), (lam.shape[0], len(self.names)))
        n = self.vertex_values.shape[1]
        out = np.zeros((lam.shape[0], n, n))
        for j, k in enumerate(self.depends):
            f = np.where(bits[None] == 1, lam[:, None, :], 1 - lam[:, None, :])
            f[:, :, j] = np.where(bits[:, j] == 1, 1.0, -1.0)[None, :] / width[j]
            w = np.prod(f, axis=2) * rate[:, k][:, None]
            out += np.tensordot(w, self.vertex_values, axes=(1, 0))
        return out[0] if th.ndim == 1 else out

    def affine_coefficients(self) -> tuple[np.ndarray, dict[str, np.ndarray]] | None:
        """(P₀, {θ_k: P_k}) with P(θ) = P₀ + Σ θ_k P_k, when P is affine; else None."""
        S = list(self.depends)
        V = self.vertex_values
        if not S:  # a common P: constant, so affine with no slopes
            return V[0].copy(), {}
        lo = np.asarray(self.lower)[S]
        width = np.asarray(self.upper)[S] - lo
        slopes = {self.names[k]: (V[1 << j] - V[0]) / width[j] for j, k in enumerate(S)}
        bits = (np.arange(len(V))[:, None] >> np.arange(len(S))[None, :]) & 1
        fit = V[0] + np.einsum("bj,jrc->brc", bits * width, np.stack(list(slopes.values())))
        if S and not np.allclose(fit, V, rtol=1e-9, atol=1e-12 * float(np.abs(V).max())):
            return None
        P0 = V[0] - sum(
            (lo[j] * slopes[self.names[k]] for j, k in enumerate(S)), np.zeros_like(V[0])
        )
        return P0, slopes

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form: the vertex values, and the affine coefficients when affine."""
        out: dict[str, object] = {
            "form": self.form,
            "depends_on": [self.names[k] for k in self.depends],
            "vertex_values": self.vertex_values.tolist(),
        }
        aff = self.affine_coefficients()
        if aff is not None:
            out["P0"] = aff[0].tolist()
            out["slopes"] = {k: v.tolist() for k, v in aff[1].items()}
        return out


@dataclass(frozen=True)
class PdlfResult:
    """One PDLF test: the solver's claim and our interval verification, apart.

    ``gamma`` is the certified L2 bound (eq. 23), ``cost_bound`` the certified β
    with J ≤ β‖x₀‖² (eq. 22): the field a family's ``bound`` names.  Every result names
    the rates it assumes.
    """

    family: Family
    form: LyapunovForm
    rates: RateBox
    status: PdlfStatus
    message: str
    P: ParameterDependentP | None = None
    gamma: float | None = None
    cost_bound: float | None = None
    margin: float | None = None
    claim: SolverClaim | None = None
    verification: Verification | None = None
    n_lmis: int = 0
    degree: tuple[int, ...] = ()
    cells: tuple[tuple[tuple[float, ...], tuple[float, ...]], ...] = ()
    hypotheses: tuple[tuple[str, bool], ...] = field(default_factory=tuple)

    @property
    def theorem(self) -> str:
        """The theorem applied."""
        return self.family.pdlf_theorem

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "family": self.family.name,
            "theorem": self.theorem,
            FORM_KEY: self.form,
            "rates_assumed": self.rates.as_dict(),
            "rates_text": self.rates.describe(),
            "status": self.status,
            "message": self.message,
            "gamma": self.gamma,
            "cost_bound": self.cost_bound,
            "margin": self.margin,
            "n_lmis": self.n_lmis,
            "bernstein_degree": list(self.degree),
            "cells": [{"lower": list(lo), "upper": list(hi)} for lo, hi in self.cells],
            "P": self.P.as_dict() if self.P is not None else None,
            "solver": self.claim.as_dict() if self.claim is not None else None,
            "verification": self.verification.as_dict() if self.verification else None,
            "hypotheses": [{"statement": s, "holds": h} for s, h in self.hypotheses],
        }
