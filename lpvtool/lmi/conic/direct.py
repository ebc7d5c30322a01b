"""The default solve path: the LMIs of :mod:`lpvtool.lmi.conic.solve` straight to Clarabel.

:func:`lpvtool.lmi.conic.solve.solve_lmi` formulates its problems once with PICOS (the
readable reference, used for every other ``--solver``) and once here, assembled with
numpy (:mod:`lpvtool.lmi.conic.assemble`): the same variables, constraints and order, so
Clarabel receives the same data either way (``tests/peers/test_assemble.py``).  PICOS is
not imported on this path.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from lpvtool.lmi.conic.assemble import assemble
from lpvtool.lmi.conic.problem import ScaledProblem
from lpvtool.lmi.families import LoopData

__all__ = ["RawSolve", "solve_direct", "stack_terms"]

Pair = tuple[int, int]


@dataclass(frozen=True)
class RawSolve:
    """What a solver returned, before lpvtool's verification (scaled coordinates).

    ``status``/``problem_status`` are in PICOS's words, ``vendor_status`` is
    Clarabel's own; ``Q`` is Q̃, ``y`` the margin t or γ; ``duals`` the LMI
    multipliers Z̃_k (None when not requested or not returned); ``error`` the
    message of a solver exception (the other fields are then empty).
    """

    status: str
    problem_status: str
    vendor_status: str | None
    objective: float | None
    seconds: float
    Q: np.ndarray | None = None
    y: float | None = None
    duals: tuple[np.ndarray, ...] | None = None
    error: str | None = None

    @classmethod
    def failed(cls, exc: BaseException, seconds: float) -> RawSolve:
        """A solver exception as an answer (inconclusive, with the exception's message)."""
        return cls("failure", "unknown", None, None, seconds, error=f"{type(exc).__name__}: {exc}")


def stack_terms(
    terms: Sequence[Sequence[Pair]], data: Mapping[Pair, LoopData]
) -> tuple[LoopData, np.ndarray]:
    """Σ over each term's pairs of the (float) data, stacked (L, …), and the pair counts."""
    used = sorted({p for t in terms for p in t})
    index = {p: k for k, p in enumerate(used)}
    fields = [
        np.stack([np.asarray(getattr(data[p], f), dtype=float) for p in used])
        for f in ("A", "Bw", "C", "Dw")
    ]
    width = max(len(t) for t in terms)
    count = np.array([len(t) for t in terms], dtype=np.int64)
    total = None
    for slot in range(width):
        sel = np.array([index[t[slot]] if len(t) > slot else -1 for t in terms], dtype=np.intp)
        mask = (sel >= 0)[:, None, None]
        part = [np.where(mask, f[np.maximum(sel, 0)], 0.0) for f in fields]
        total = part if total is None else [a + b for a, b in zip(total, part, strict=True)]
    assert total is not None
    return LoopData(*total), count


def solve_direct(sp: ScaledProblem, *, margin: float, max_iterations: int | None) -> RawSolve:
    """Assemble and solve with Clarabel's default settings (those the PICOS bridge sets).

    With ``sp.schur`` (γ_min only) the problem is the Schur complement of eq. (23), and
    ``Q``/``y`` of the answer are P̃ = Q̃⁻¹ and γ².  Duals are returned when the family
    wants them (``Family.wants_duals``).  With ``sp.delta_sample_time`` the LMIs are
    solved in their δ-operator form and ``Q`` is Q̃ = Ts Q_δ.
    """
    import clarabel

    start = time.perf_counter()
    try:
        stack, count = stack_terms(sp.terms, sp.sdata)
        problem = assemble(
            sp.family,
            stack,
            count,
            schur=sp.schur,
            Pi=sp.Pi,
            gamma=sp.gamma,
            minimise_gamma=sp.minimise_gamma,
            margin=margin,
            trace_bound=sp.trace_bound,
            delta_sample_time=sp.delta_sample_time,
        )
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        if max_iterations is not None:
            settings.max_iter = int(max_iterations)
        solution = problem.solve(settings)
    except Exception as exc:  # solver trouble is an answer: inconclusive
        return RawSolve.failed(exc, time.perf_counter() - start)
    seconds = time.perf_counter() - start
    duals = sp.family.wants_duals
    _, _, problem_status = solution.claims
    Z = solution.lmi_duals() if duals else None
    Q = solution.Q()
    if Q is not None and sp.delta_sample_time is not None:
        Q = sp.delta_sample_time * Q  # Q̃ = Ts Q_δ of the δ-operator form
    return RawSolve(
        solution.claimed_status(duals=duals),
        problem_status,
        solution.status,
        solution.y,  # PICOS's problem.value: the objective at the returned point
        seconds,
        Q,
        solution.y,
        tuple(Z) if Z is not None else None,
    )
