r"""The budget of a ``check`` from the typed spec alone, before any classification or enclosure.

:func:`lpvtool.pipeline.budget.check_work` compares the LMI count with the limits once the
model is built, but building it (the classification of :mod:`lpvtool.plant.model`) is
itself the slow part of an over-limit spec. Here the same estimate is bounded from what
the spec states: q (its parameters, or its declared scheduling variables), n, n_w, n_z,
and which matrices *mention* a parameter — a syntactic test on the entry texts as
written (:attr:`lpvtool.spec.types.Spec.entry_texts`), read with Python's ``ast``:

- an entry that names no parameter is θ-free, so a matrix whose entries name none is
  constant for certain;
- an entry may be rational in θ only if it divides by, or raises to a power other than
  a literal non-negative integer, a sub-expression that names a parameter.

Where the text leaves the classification open, every classification it allows is
counted: :func:`estimate_spec_work` gives the largest LMI count (an upper bound: never
below what :func:`lpvtool.pipeline.budget.estimate_work` finds on the built model) and
the smallest (a lower bound, used for memory).

**Memory.** Every test assembles its LMIs with :func:`lpvtool.lmi.conic.assemble.assemble`
in dense float64 arrays before they become sparse. For the Lyapunov test (eq. 11, which
every check runs), with L ≥ N LMIs of order n (every test imposes at least one LMI per
vertex), m = n(n+1)/2 = s svec rows per LMI and the
decision vector x = (svec Q̃, t) of m + 1 entries, four arrays are alive together when the
constraint matrix is concatenated: F_Q (L, m, n, n), its svec (L, m, s), the LMI columns
(L s, m + 1) and the dense constraint matrix (L s + m, m + 1). Their bytes,

.. math::  8\,\bigl(L m n^2 + L m s + L s (m+1) + (L s + m)(m+1)\bigr),

taken at L = N, are a lower bound on the peak memory of the check on the default solve path
(Clarabel from the numpy assembly; the L2 test's LMIs are larger still), and
:func:`check_spec_work` refuses above :attr:`WorkLimits.max_memory`.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from lpvtool.errors import UsageError
from lpvtool.pipeline.budget import WorkLimits, lmi_count, vertex_count_message

if TYPE_CHECKING:
    from lpvtool.spec.types import ConditionRequest, SpecOutline

__all__ = [
    "SpecEstimate",
    "check_spec_vertices",
    "check_spec_work",
    "estimate_spec_work",
    "lyapunov_assembly_bytes",
]

_NAME = re.compile(r"[A-Za-z_]\w*")
_GIB = 2**30


@dataclass(frozen=True)
class SpecEstimate:
    """What one ``check`` of a spec costs at least, and at most, before the model is built.

    ``lmis_most`` is an upper bound on the LMIs per test (the count of
    :func:`lpvtool.pipeline.budget.estimate_work` for the classification the texts allow
    that needs most), ``lmis_least`` a lower bound; ``memory_least`` the bytes of
    :func:`lyapunov_assembly_bytes` for N LMIs of order n. ``n_coordinates`` counts the
    coordinates of the LMIs (N = 2^that), at least; ``most_coordinates`` at most (with
    declared scheduling variables, the parameters the model may keep beside them).
    """

    n_coordinates: int
    n_vertices: int
    n_states: int
    most_coordinates: int
    lmis_most: int
    lmis_least: int
    conditions_most: str
    memory_least: int
    decision_variables: int


def lyapunov_assembly_bytes(n_lmis: int, order: int) -> int:
    """Bytes of the arrays alive together when the Lyapunov test's conic data is assembled.

    The lower bound of this module's docstring: L = ``n_lmis`` LMIs of order n = ``order``.
    """
    L, n = int(n_lmis), int(order)
    m = n * (n + 1) // 2
    s = m
    return 8 * (L * m * n * n + L * m * s + L * s * (m + 1) + (L * s + m) * (m + 1))


def _names_in(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def _entry_mentions(text: str, parameters: frozenset[str]) -> tuple[bool, bool]:
    """(names a parameter, may be rational in θ) for one entry as written."""
    mentioned = bool(set(_NAME.findall(text)) & parameters)
    if not mentioned:
        return False, False
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError):  # the loader accepted it; assume the worst
        return True, True
    for node in ast.walk(tree):
        if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Div, ast.FloorDiv, ast.Mod)):
            if _names_in(node.right) & parameters:
                return True, True
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            exponent = node.right
            literal = (
                isinstance(exponent, ast.Constant)
                and isinstance(exponent.value, int)
                and exponent.value >= 0
            )
            if not literal and _names_in(node.left) & parameters:
                return True, True
    return True, False


def _matrix_mentions(
    entries: Iterable[Iterable[str]], parameters: frozenset[str]
) -> tuple[bool, bool]:
    mentions = rational = False
    for row in entries:
        for text in row:
            m, r = _entry_mentions(str(text), parameters)
            mentions, rational = mentions or m, rational or r
            if rational:
                return True, True
    return mentions, rational


def _given_texts(spec: SpecOutline) -> Mapping[str, tuple[tuple[str, ...], ...]]:
    """The entry texts of A, B, C, D with the loader's defaults (C = I, D = 0: no θ)."""
    return {name: spec.entry_texts.get(name, ()) for name in ("A", "B", "C", "D")}


def estimate_spec_work(
    spec: SpecOutline,
    *,
    conditions: ConditionRequest | None = None,
    elevate: int | Mapping[str, int] | None = None,
) -> SpecEstimate:
    """Bound the LMIs per test and the assembly memory of ``check`` from the spec alone.

    Parameters
    ----------
    spec
        The spec's outline (:meth:`lpvtool.spec.types.Spec.outline`, or what the loader's
        ``outline`` hook receives); with declared scheduling variables, the LMIs are
        over those.
    conditions, elevate
        The overrides given to ``check`` (default: the spec's ``analysis``).
    """
    parameters = frozenset(spec.parameters)
    request = conditions if conditions is not None else spec.conditions
    chosen = elevate if elevate is not None else spec.elevate
    rational = False
    varying_bd = False
    for name, entries in _given_texts(spec).items():
        mentions, may_be_rational = _matrix_mentions(entries, parameters)
        rational = rational or may_be_rational
        varying_bd = varying_bd or (mentions and name in ("B", "D"))
    # Declared scheduling variables ξ(θ) are the LMIs' coordinates, beside the parameters
    # they leave in the model (known only once it is built), and a polynomial in θ may be
    # rational in ξ (A = R with ρ = 1/R): every classification is possible.
    least_names: Sequence[str] = spec.scheduling or spec.parameters
    most_names: Sequence[str] = (
        (*spec.parameters, *spec.scheduling) if spec.scheduling else spec.parameters
    )
    rational = rational or bool(spec.scheduling)

    def counts(names: Sequence[str]) -> list[tuple[int, str]]:
        if isinstance(chosen, Mapping):
            ks = [int(chosen.get(c, 0)) for c in names]
        else:
            ks = [int(chosen)] * len(names)
        bernstein = 1
        for k in ks:
            bernstein *= 3 + max(k, 0)
        return [
            lmi_count(
                2 ** len(names), bernstein, vertex=not (r or v), rational=r, conditions=request
            )
            for r in {False, rational}
            for v in {False, varying_bd}
        ]

    most = max(counts(most_names))
    least = min(c for c, _ in counts(least_names))
    q = len(least_names)
    n_vertices = 2**q
    n = len(spec.states)
    return SpecEstimate(
        n_coordinates=q,
        n_vertices=n_vertices,
        n_states=n,
        most_coordinates=len(most_names),
        lmis_most=most[0],
        lmis_least=least,
        conditions_most=most[1],
        memory_least=lyapunov_assembly_bytes(n_vertices, n),
        decision_variables=n * (n + 1) // 2 + 1,
    )


def check_spec_vertices(spec: SpecOutline, limits: WorkLimits, *, what: str) -> None:
    """Refuse a spec whose 2^q vertices exceed ``limits.max_lmis``, before the model is built.

    The same test and message as :func:`lpvtool.pipeline.budget.check_vertices`, with q
    counted from the spec's parameters.
    """
    q = len(spec.parameters)
    if q >= 63 or 2**q > limits.max_lmis:
        raise UsageError(vertex_count_message(q, what, limits), option="max_lmis")


def check_spec_work(
    spec: SpecOutline,
    limits: WorkLimits,
    *,
    what: str,
    conditions: ConditionRequest | None = None,
    elevate: int | Mapping[str, int] | None = None,
    solver: str = "clarabel",
) -> SpecEstimate:
    """Refuse a ``check`` that is over the limits whatever the model's classification.

    Above ``limits.max_lmis`` on the upper bound of the LMIs per test (not with declared
    scheduling variables, whose coordinates the model decides), or, on the default
    solve path (``solver="clarabel"``), above ``limits.max_memory`` on the lower bound of
    the assembly's memory.

    Raises
    ------
    UsageError
        How big the job is and how to raise the limit.
    """
    check_spec_vertices(spec, limits, what=what)
    est = estimate_spec_work(spec, conditions=conditions, elevate=elevate)
    if est.lmis_most > limits.max_lmis and not spec.scheduling:
        raise UsageError(
            f"{what}: check may impose up to {est.lmis_most:,} LMIs per test "
            f"({est.conditions_most} for N = 2^{est.n_coordinates} = {est.n_vertices:,} "
            "vertices, counted from the spec before its model is built: B or D written in "
            "terms of θ, or an entry that may be rational in θ, needs more than one LMI per "
            f"vertex), above the limit of {limits.max_lmis:,}: use fewer parameters, or raise "
            f"the limit on LMIs to {est.lmis_most} (WorkLimits.max_lmis) if the machine can "
            "take it",
            option="max_lmis",
        )
    if solver == "clarabel" and est.memory_least > limits.max_memory:
        need = est.memory_least / _GIB
        raise UsageError(
            f"{what}: check would assemble at least {need:,.1f} GiB of conic data for its "
            f"Lyapunov test alone (at least {est.n_vertices:,} LMIs, one per vertex, "
            f"of order n = {est.n_states}, {est.decision_variables:,} decision variables, as "
            "dense float64 arrays before they become sparse), above the memory limit of "
            f"{limits.max_memory / _GIB:,.1f} GiB: use fewer states, or raise the memory "
            f"limit to {need:.1f} GiB or more (WorkLimits.max_memory) if the machine has it",
            option="max_memory",
        )
    return est
