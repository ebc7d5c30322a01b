"""One Lyapunov solve per terms and data in a run (issue 10: cache what is computed twice)."""

from __future__ import annotations

import numpy as np

from lpvtool.lmi.conic.settle import LyapunovMemo, solve_settled
from lpvtool.lmi.conic.solve import SolverOptions
from lpvtool.lmi.families import BRL, LYAPUNOV, LoopData

TERMS = [((0, 0),)]


def loop(a: float) -> dict[tuple[int, int], LoopData]:
    return {
        (0, 0): LoopData(np.array([[a]]), np.array([[1.0]]), np.array([[1.0]]), np.zeros((1, 1)))
    }


def test_the_memo_returns_the_first_solve_for_the_same_terms_and_data() -> None:
    data, options, memo = loop(-1.0), SolverOptions(), LyapunovMemo()
    first = solve_settled(LYAPUNOV, TERMS, data, options=options, enclosure=None, memo=memo)
    again = solve_settled(LYAPUNOV, TERMS, data, options=options, enclosure=None, memo=memo)
    assert first.status == "certified" and again is first
    other = loop(-1.0)  # equal values, another object: solved again, to the same answer
    third = solve_settled(LYAPUNOV, TERMS, other, options=options, enclosure=None, memo=memo)
    assert third is not first and third.status == first.status


def test_a_test_that_settles_through_eq_11_reuses_the_memorised_solve() -> None:
    """γ = 0.5 is below this loop's L2 gain of 1: (23) fails and settles through (11)."""
    data, options, memo = loop(-1.0), SolverOptions(), LyapunovMemo()
    qs = solve_settled(LYAPUNOV, TERMS, data, options=options, enclosure=None, memo=memo)
    l2 = solve_settled(BRL, TERMS, data, options=options, enclosure=None, gamma=0.5, memo=memo)
    key, hit = memo.lookup(TERMS, data, None, options)
    assert hit is qs and l2.status != "certified"
