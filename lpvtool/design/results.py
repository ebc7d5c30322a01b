"""The design's options and results: DesignOptions, GainResult and VertexGains."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lpvtool.numerics.arrays import readonly
from lpvtool.plant.time import CONTINUOUS, TimeDomain

__all__ = ["DEFAULT_OPTIONS", "DesignOptions", "GainResult", "VertexGains"]


@dataclass(frozen=True)
class DesignOptions:
    """Tolerances of the vertex design checks (float64).

    Attributes
    ----------
    rank_rtol
        A PBH matrix [A − λI, B] (B scaled to the size of A) is rank deficient
        when its smallest singular value is below ``rank_rtol`` times its
        largest one.
    hurwitz_rtol, hurwitz_atol
        M is Hurwitz when max Re λ(M) < −min(``hurwitz_rtol``·‖M‖₂, ``hurwitz_atol``):
        relative for small M, absolute for large M (λ = −1e-9 of a large plant is
        stable); messages say which decided. It is a sanity check (``check`` proves),
        and decides "Re λ ≥ 0" (PBH) and "on the imaginary axis" (CARE) as well.
    zero_b_rtol, zero_b_atol
        B counts as zero when it is exactly zero or max |B_jk| ≤
        min(``zero_b_rtol``·‖A‖₂, ``zero_b_atol``): scale-aware, and never above
        the plant's own scale; messages say which decided. Otherwise the
        scale-free PBH test decides reachability.
    pole_rtol_simple, pole_rtol_repeated
        An achieved pole must lie within ``rtol``·max(1, |p|) of its requested
        pole p (plus the unavoidable (ε‖A_cl‖)^{1/k} spread of a pole of
        multiplicity k).
    repeated_pole_rtol
        Two requested poles closer than ``repeated_pole_rtol``·max(1, |p|)
        count as one repeated pole.
    ackermann_cond_warn
        Ackermann's formula is used with a note when cond(𝒞) exceeds this.
    """

    rank_rtol: float = 1e-9
    hurwitz_rtol: float = 1e-10
    hurwitz_atol: float = 1e-12
    zero_b_rtol: float = 1e-14
    zero_b_atol: float = 1e-200
    pole_rtol_simple: float = 1e-6
    pole_rtol_repeated: float = 1e-4
    repeated_pole_rtol: float = 1e-9
    ackermann_cond_warn: float = 1e12

    def __post_init__(self) -> None:
        for name in (
            "rank_rtol",
            "hurwitz_rtol",
            "hurwitz_atol",
            "zero_b_rtol",
            "zero_b_atol",
            "pole_rtol_simple",
            "pole_rtol_repeated",
            "repeated_pole_rtol",
            "ackermann_cond_warn",
        ):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(
                    f"DesignOptions.{name}: expected a finite positive number, found {value!r}."
                )


DEFAULT_OPTIONS = DesignOptions()


@dataclass(frozen=True, eq=False)
class GainResult:
    """The gain of one vertex and what was checked about it.

    Attributes
    ----------
    K
        m×n gain of the control law u = −K x (read-only float64).
    P
        The CARE solution (``lqr``; the Lyapunov solution at a B_i = 0
        vertex), else None.
    poles_requested
        The requested poles (``place``), else None.
    poles_achieved
        eig(A_i − B_iK_i), sorted by real part, then imaginary part.
    note
        What the reader should know about this vertex, e.g.
        ``"vertex 1 (E=0, R=0.1): B_i = 0 and A_i is Hurwitz: K_i = 0"``.
    """

    K: np.ndarray
    P: np.ndarray | None
    poles_requested: tuple[complex, ...] | None
    poles_achieved: tuple[complex, ...]
    note: str | None = None

    def __post_init__(self) -> None:
        K = np.asarray(self.K)
        if K.ndim != 2:
            raise ValueError(f"GainResult.K: expected an m×n matrix, found shape {K.shape}.")
        m, n = K.shape
        object.__setattr__(self, "K", readonly(K))
        if self.P is not None:
            P = np.asarray(self.P)
            if P.shape != (n, n):
                raise ValueError(
                    f"GainResult.P: expected shape {(n, n)} to match K {K.shape}, found {P.shape}."
                )
            object.__setattr__(self, "P", readonly(P))
        if len(self.poles_achieved) != n:
            raise ValueError(
                f"GainResult.poles_achieved: expected n = {n} poles to match K {K.shape}, "
                f"found {len(self.poles_achieved)}."
            )
        object.__setattr__(self, "poles_achieved", tuple(complex(p) for p in self.poles_achieved))
        if self.poles_requested is not None:
            if len(self.poles_requested) != n:
                raise ValueError(
                    f"GainResult.poles_requested: expected n = {n} poles, "
                    f"found {len(self.poles_requested)}."
                )
            object.__setattr__(
                self, "poles_requested", tuple(complex(p) for p in self.poles_requested)
            )


@dataclass(frozen=True, eq=False)
class VertexGains:
    """The vertex gains K_i, in vertex order.

    Attributes
    ----------
    method
        ``"lqr"``, ``"place"``, ``"gains"`` or ``"synthesis"`` (lpvtool.synth).
    gains
        One :class:`GainResult` per vertex.
    labels
        The vertex labels used in the notes (may be empty).
    domain
        The time domain of the plant the gains were designed for (u = −K x is the
        same law in both; what "stabilising" means is not).
    """

    method: str
    gains: tuple[GainResult, ...]
    labels: tuple[str, ...] = field(default=())
    domain: TimeDomain = CONTINUOUS

    def __post_init__(self) -> None:
        if not self.gains:
            raise ValueError("VertexGains.gains: expected at least one vertex, found none.")
        shapes = {g.K.shape for g in self.gains}
        if len(shapes) != 1:
            raise ValueError(
                f"VertexGains.gains: expected every K_i to have the same shape, "
                f"found {sorted(shapes)}."
            )
        if self.labels and len(self.labels) != len(self.gains):
            raise ValueError(
                f"VertexGains.labels: expected {len(self.gains)} labels (one per vertex), "
                f"found {len(self.labels)}."
            )
        object.__setattr__(self, "gains", tuple(self.gains))
        object.__setattr__(self, "labels", tuple(self.labels))

    @property
    def K(self) -> np.ndarray:
        """The gains stacked as an (N, m, n) array."""
        return np.stack([g.K for g in self.gains])

    @property
    def notes(self) -> tuple[str, ...]:
        """The notes of the vertices that have one."""
        return tuple(g.note for g in self.gains if g.note)
