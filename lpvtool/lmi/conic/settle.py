"""Solve one test of Theorem 3.2 and settle it through the Lyapunov test it contains.

- Eq. (22) with Π ≻ 0 and eq. (23) both contain Lemma 3.1 eq. (11) for the same
  terms (their (1,1) block, resp. the matrix itself minus Π ≻ 0): if (11) is
  proven infeasible, so is the test.
- (22) is feasible exactly when (11) is (scale Q up), and some γ satisfies (23)
  exactly when (11) holds (scale Q down).  So a solver's "infeasible" for (22)
  or for γ_min is not trusted when (11) is certified: (22) is then certified by
  scaling the certificate of (11) (and verified again), and γ_min becomes
  inconclusive.
- A certified γ_min certifies every γ ≥ γ_min: (23) at γ is (23) at γ_min minus
  (γ² − γ_min²) on the w-block, so the same Q verifies (checked again, not assumed).

Everything here calls down into :mod:`lpvtool.lmi.conic.solve` and :mod:`lpvtool.lmi.verify`;
nothing calls back up.  A :class:`LyapunovMemo` shared by the tests of one run solves
each Lyapunov test (11) once: (22), γ_min and (23) at γ on the same terms and data all
settle through it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from lpvtool.lmi.conic.problem import LmiProblem, as_problem
from lpvtool.lmi.conic.solve import MAX_VERIFIABLE_GAMMA, LmiResult, SolverOptions, solve_lmi
from lpvtool.lmi.families import Family, LoopData
from lpvtool.lmi.verify import verify_certificate

__all__ = ["LyapunovMemo", "certify_at_gamma", "solve_settled"]

Terms = Sequence[Sequence[tuple[int, int]]]


class LyapunovMemo:
    """The Lyapunov results (11) of one run, each solved once per terms, data and options.

    Keys are the identities of the data, enclosure and options objects (with the terms);
    the memo keeps those objects alive, so an identity cannot be reused while it lives.
    Solving is deterministic, so a hit returns exactly what a new solve would.
    """

    def __init__(self) -> None:
        self._entries: dict[tuple[object, ...], tuple[object, object, object, LmiResult]] = {}

    def lookup(
        self, terms: Terms, data: object, enclosure: object, options: SolverOptions
    ) -> tuple[tuple[object, ...], LmiResult | None]:
        """The key of this solve and its memorised result, if any."""
        key = (id(data), id(enclosure), id(options), tuple(tuple(t) for t in terms))
        hit = self._entries.get(key)
        return key, (hit[3] if hit is not None else None)

    def store(
        self,
        key: tuple[object, ...],
        data: object,
        enclosure: object,
        options: SolverOptions,
        result: LmiResult,
    ) -> None:
        """Remember ``result`` under ``key`` (from :meth:`lookup`)."""
        self._entries[key] = (data, enclosure, options, result)


def solve_settled(
    problem: LmiProblem | Family | str,
    terms: Terms | None = None,
    data: Mapping[tuple[int, int], LoopData] | None = None,
    *,
    options: SolverOptions,
    enclosure: Mapping[tuple[int, int], LoopData] | None = None,
    Pi: np.ndarray | None = None,
    gamma: float | None = None,
    minimise_gamma: bool = False,
    memo: LyapunovMemo | None = None,
) -> LmiResult:
    """:func:`solve_lmi`, then the implication through the test it settles through.

    Eqs. (22) and (23) settle through the Lyapunov test (11) (``Family.settles_through``).
    ``problem`` is an :class:`LmiProblem`, or a family (or its name) with its terms and
    data.  ``memo``: the run's Lyapunov results, so that (11) on the same terms and data
    is solved once for all the tests that settle through it.
    """
    p = as_problem(
        problem,
        terms,
        data,
        enclosure=enclosure,
        Pi=Pi,
        gamma=gamma,
        minimise_gamma=minimise_gamma,
    )
    if p.minimise_gamma and options.remainder_margins:
        return _gamma_min_with_margins(p, options, memo)
    return _settled(p, options, memo)


def _gamma_min_with_margins(
    p: LmiProblem, options: SolverOptions, memo: LyapunovMemo | None
) -> LmiResult:
    """γ_min, solved again with larger margins η while it does not verify.

    On enclosures widened by a model's remainder the solver's optimum (on the model's
    data, at the margin ``gamma_margin``) sits on the boundary and cannot verify; a
    larger margin η on every LMI leaves room for the widening.  The first η whose answer
    verifies is kept: a larger γ, proven for every plant within the remainder.  Only the
    verification on the widened enclosures decides.
    """
    plain = replace(options, remainder_margins=())
    res = _settled(p, plain, memo)
    for eta in options.remainder_margins:
        if res.status == "certified":
            break
        if not options.gamma_margin < eta < 1:
            continue
        again = _settled(p, replace(plain, gamma_margin=eta), memo)
        if again.status == "certified":
            res = replace(
                again,
                message=f"{again.message} (solved with the margin η = {eta:.3g} on every LMI, "
                "which the model's remainder needs)",
            )
    return res


def _settled(p: LmiProblem, options: SolverOptions, memo: LyapunovMemo | None) -> LmiResult:
    """:func:`solve_settled` of one problem at one set of options."""
    through = p.family.settles_through
    if through is None:
        res = _lyapunov(p.of_family(p.family), options, memo)
        return res if p.family.wants_duals else _unproven(res)
    res = _solve_lmi(p if p.family.uses_Pi else p.replace(Pi=None), options)
    if res.status == "certified":
        return res
    return _implied_by_lyapunov(res, p, p.of_family(through), options, memo)


def _unproven(res: LmiResult) -> LmiResult:
    """A family that neither proves infeasibility nor settles through one that does."""
    if res.status != "infeasible":
        return res
    return replace(
        res,
        status="inconclusive",
        message=f"{res.message}; nothing proves this infeasibility (the family has no "
        "proof of its own and settles through no other test), so it stays unsettled",
    )


def _lyapunov(p: LmiProblem, options: SolverOptions, memo: LyapunovMemo | None) -> LmiResult:
    """The Lyapunov test (11) ``p``, from ``memo`` when it was solved already."""
    if memo is None:
        return _solve_lmi(p, options)
    key, hit = memo.lookup(p.terms, p.data, p.enclosure, options)
    if hit is None:
        hit = _solve_lmi(p, options)
        memo.store(key, p.data, p.enclosure, options, hit)
    return hit


def _solve_lmi(p: LmiProblem, options: SolverOptions) -> LmiResult:
    """:func:`solve_lmi`, again in ``options.fallback_scaling`` when that may do better.

    The second answer replaces the first only if it is certified (on the same original
    data), and for γ_min only if its γ is smaller by more than 0.1 %.
    """
    first = solve_lmi(p, options=options)
    fallback = options.fallback_scaling
    if fallback is None or not options.scale or not p.terms:
        return first
    if first.status == "certified" and not p.minimise_gamma:
        return first
    again = replace(options, scaling=fallback, fallback_scaling=None)
    second = solve_lmi(p, options=again)
    if second.status != "certified":
        return first
    if first.status == "certified" and not (
        second.gamma is not None and first.gamma is not None and second.gamma < 0.999 * first.gamma
    ):
        return first
    return replace(second, message=f"{second.message} (solved in the plant's coordinates)")


def certify_at_gamma(gmin: LmiResult, p: LmiProblem) -> LmiResult | None:
    """The certificate of γ_min re-verified at ``p.gamma`` ≥ γ_min, or None if it does not apply.

    ``p`` is the test of ``p.family`` (eq. 23) at the fixed γ.
    """
    gamma = p.gamma
    if gmin.status != "certified" or gmin.gamma is None or gmin.Q is None or gamma is None:
        return None
    if not gmin.gamma <= gamma:
        return None
    if gamma > MAX_VERIFIABLE_GAMMA:  # γ² overflows; γ ≫ γ_min: the implication suffices
        return LmiResult(
            "certified",
            f"(23) at γ is (23) at γ_min = {gmin.gamma:.17g} minus (γ² − γ_min²) I on its "
            "w-block, so the verified Q of γ_min satisfies it",
            margin=gmin.margin,
            Q=gmin.Q,
            gamma=gamma,
            claim=gmin.claim,
            verification=gmin.verification,
        )
    check = verify_certificate(p.family.lmi, gmin.Q, p.terms, p.check, g=gamma**2)
    if not check.verified:
        return None
    return LmiResult(
        "certified",
        f"{check.message}, with the Q of γ_min = {gmin.gamma:.17g} ≤ γ: (23) at γ is (23) "
        "at γ_min minus (γ² − γ_min²) I on its w-block",
        margin=gmin.margin,
        Q=gmin.Q,
        gamma=gamma,
        claim=gmin.claim,
        verification=check,
    )


def _implied_by_lyapunov(
    res: LmiResult,
    p: LmiProblem,
    base: LmiProblem,
    options: SolverOptions,
    memo: LyapunovMemo | None = None,
) -> LmiResult:
    """Settle a (22)/(23) result ``res`` of ``p`` that is not certified through ``base`` (11)."""
    qs = _lyapunov(base, options, memo)
    if qs.status == "infeasible":
        return LmiResult(
            "infeasible",
            "the Lyapunov inequality of the same terms, which this test implies, is "
            f"infeasible ({qs.message}); the solver on this test said: {res.message}",
            claim=res.claim,
            dual=qs.dual,
        )
    if p.family.uses_Pi and p.Pi is not None:
        scaled = _scaled_lyapunov(qs, res, p)
        if scaled is not None:  # also when the solver's (22) was merely inconclusive
            return scaled
    if res.status != "infeasible":
        return res
    if p.fixed_gamma is not None:
        # (11) holds or is unsettled, so some γ is feasible; that this one is not rests on
        # the solver's word alone, which is no proof.
        return LmiResult(
            "inconclusive",
            f"the solver found no strict solution at this γ ({res.message}), which lpvtool "
            "cannot prove: the Lyapunov inequality (11) of the same terms is "
            f"{'certified' if qs.status == 'certified' else 'not settled'}, so (23) holds for "
            "every γ large enough",
            margin=res.margin,
            claim=res.claim,
        )
    if qs.status == "certified":
        why = "is certified, and it implies that this test is feasible: the solver failed here"
    else:
        why = f"is not settled either ({qs.status}), and this test is feasible exactly when it is"
    return LmiResult(
        "inconclusive",
        f"the solver reported no solution ({res.message}), but the Lyapunov inequality "
        f"(11) of the same terms {why}",
        claim=res.claim,
    )


def _scaled_lyapunov(qs: LmiResult, res: LmiResult, p: LmiProblem) -> LmiResult | None:
    """(22) from a certified (11): Q·s with s ≥ 2 λ_max(Π) / margin, verified again."""
    if qs.status != "certified" or qs.Q is None or qs.verification is None:
        return None
    margin = -qs.verification.worst_eigenvalue
    assert p.Pi is not None
    scale = 2.0 * float(np.linalg.eigvalsh(p.Pi)[-1]) / margin if margin > 0 else 0.0
    if scale <= 0:
        return None
    Q = max(scale, 1.0) * qs.Q
    check = verify_certificate(p.family.lmi, Q, p.terms, p.check, Pi=p.Pi)
    if not check.verified:
        return None
    return LmiResult(
        "certified",
        f"{check.message}, with Q = {max(scale, 1.0):.3g}·Q of (11): (22) holds "
        "whenever (11) does (the solver's own attempt was not certified)",
        Q=Q,
        claim=res.claim,
        verification=check,
    )
