"""What an LMI family is: its equation, its forms, its policy, its report fields, its theorem.

A :class:`Family` names no family: the registry (:mod:`lpvtool.lmi.families`) builds
one per theorem of the paper, and the solve, verify, grid, PDLF, analysis and report
code dispatches on its fields, never on its name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from lpvtool.plant.remainder import require_no_remainder
from lpvtool.plant.time import DomainKind, TimeDomain, require_domain

if TYPE_CHECKING:
    from lpvtool.plant.model import LPVModel

__all__ = ["Builder", "Core", "Family", "Tail"]

#: ``builder(ops, Q, d, *, Pi=None, g=None) -> F``: the matrix whose negative
#: definiteness is the condition, in any arithmetic (:mod:`lpvtool.lmi.families.ops`).
Builder = Callable[..., Any]
#: ``tail(arith, X11, X12, W, Dw, *, Pi, g, symmetric) -> F``: the family's matrix given
#: its core, computed by a batched caller in its own arithmetic.
Tail = Callable[..., Any]
#: ``core(arith) -> (X11, X12, W, Dw)``: the core of the Q-form from the arithmetic's data.
Core = Callable[..., tuple[Any, Any, Any, Any]]


def _no_head(value: float | None) -> str:
    return "certified"


def _hurwitz(A: np.ndarray) -> bool:
    return bool(np.max(np.linalg.eigvals(A).real) < 0)


@dataclass(frozen=True, eq=False)
class Family:
    """One LMI family of the paper. Compared by identity; one object per family.

    Attributes
    ----------
    name
        The family as the JSON reports name it (``TestResult``, ``PdlfResult``).
    test_name
        The name of its closed-loop test in ``check`` (rate rows add ``.rate_bounded``).
    theorem, pdlf_theorem
        The citations of the common-Q test and of its parameter-dependent (PDLF) form.
    domain
        The time-domain kinds whose proofs it states (:mod:`lpvtool.plant.time`).
    lmi
        The equation itself: what is verified, on the grid and in the certificates.
    solve_form
        What the solver sees (an equivalent form; verified on ``lmi``).
    tail
        ``lmi`` given its core (X11, X12, W, D_w), for the batched evaluations.
    core
        The core of the Q-form, from a batched arithmetic's data and Q.
    matrices, gain_matrices
        The plant matrices the test needs, and those of them the gain enters.
    schur, schur_coefficients
        Its Schur-complement form in P = Q⁻¹, in which γ_min is solved, and the conic
        coefficients of that form for the direct assembly ``(d, count, E) -> (F_P, F_t,
        F_0)``; both or neither.
    uses_Pi
        The test takes the weight Π (eq. 22).
    has_gamma
        The test has an L2 gain γ (fixed, or minimised for γ_min), and the performance
        channel (B_w, C, D_w).
    bound, bound_symbol
        The ``PdlfResult`` field holding the certified value the PDLF test minimises
        (``gamma`` or ``cost_bound``) and its symbol; None for a pure stability test.
    certified_head
        The head of a certified PDLF message, given the certified value.
    wants_duals
        Its margin problem is feasible for all data, so an infeasibility claim needs a
        proof: duals are requested and checked (the dual and eigenvalue proofs of
        :mod:`lpvtool.lmi.conic.solve` are those of the continuous-time eq. 11).
    trace_scale
        The normalisation tr Q̃ ≤ trace_scale·n of the margin problem, or None.
    settles_through
        The family whose test this one implies (its infeasibility is proven there), or None.
    meaning
        What a certificate proves, stated precisely, where the paper is vague.
    handles_remainder
        Its proofs account for a model's rigorous remainder
        (:class:`~lpvtool.plant.remainder.ModelRemainder`) by the widened enclosures of
        :func:`lpvtool.lmi.data.remainder_widening`; a family without it refuses such a
        model (:meth:`admit`).
    open_loop_theorem
        The citation of the open-loop test of the same inequality (A(θ) in place of A_cl).
    stable_text, is_stable
        The frozen-θ stability its test implies at a vertex ("Hurwitz", "Schur stable"),
        and a float64 test of it (for the hypotheses reported, never for a proof).
    delta_form
        Its matrix starts [[−Q, A Q], [Q Aᵀ, −Q]] (the discrete Stein and bounded-real
        forms), so the direct solver may see it in δ-operator coordinates, the exact
        congruence of :func:`lpvtool.lmi.families.discrete.delta_congruence`; what is
        verified is always :attr:`lmi` itself.
    """

    name: str
    test_name: str
    theorem: str
    pdlf_theorem: str
    domain: tuple[DomainKind, ...]
    lmi: Builder
    solve_form: Builder
    tail: Tail
    core: Core
    matrices: tuple[str, ...]
    gain_matrices: tuple[str, ...]
    schur: Builder | None = None
    schur_coefficients: Callable[..., Any] | None = None
    uses_Pi: bool = False
    has_gamma: bool = False
    bound: str | None = None
    bound_symbol: str | None = None
    certified_head: Callable[[float | None], str] = _no_head
    wants_duals: bool = False
    trace_scale: float | None = None
    settles_through: Family | None = None
    meaning: str | None = None
    handles_remainder: bool = False
    open_loop_theorem: str = "Theorem 2.1, eq. (3)"
    stable_text: str = "Hurwitz"
    is_stable: Callable[[np.ndarray], bool] = _hurwitz
    delta_form: bool = False

    def __post_init__(self) -> None:
        if (self.schur is None) != (self.schur_coefficients is None):
            raise ValueError(f"family {self.name}: give its Schur form and its coefficients")
        if self.wants_duals and not self.time_scalable:
            raise ValueError(
                f"family {self.name}: the dual and eigenvalue proofs of infeasibility are "
                "those of the continuous-time eq. (11); a discrete-time family needs its own"
            )

    def __repr__(self) -> str:
        return f"Family({self.name})"

    def trace_bound(self, n: int) -> float | None:
        """The bound on tr Q̃ in the margin problem of order n, or None."""
        return None if self.trace_scale is None else self.trace_scale * n

    @property
    def time_scalable(self) -> bool:
        """Its condition is invariant under τ = c t (continuous time only).

        A discrete-time condition is not, so the solver's scaling keeps c = 1 for it.
        """
        return self.domain == ("continuous",)

    def batched(self, arith: Any, *, Pi: Any = None, g: Any = None, symmetric: bool = False) -> Any:
        """``lmi`` in a batched arithmetic (interval enclosures, grid, conic coefficients)."""
        return self.tail(arith, *self.core(arith), Pi=Pi, g=g, symmetric=symmetric)

    def require(self, domain: TimeDomain) -> None:
        """Raise :class:`~lpvtool.errors.UnsupportedDomain` unless it proves for ``domain``."""
        require_domain(domain, supported=self.domain, what=f"the {self.test_name} test")

    def admit(self, model: LPVModel) -> None:
        """Raise :class:`~lpvtool.errors.UnsupportedDomain` unless it proves for ``model``.

        The model's time domain must be one of :attr:`domain`, and a model with a
        non-zero remainder needs a family that accounts for it (:attr:`handles_remainder`):
        a remainder is never ignored.
        """
        self.require(model.domain)
        if not self.handles_remainder:
            require_no_remainder(
                model.remainder, what=f"the {self.test_name} test ({self.theorem})"
            )
