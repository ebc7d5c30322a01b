"""A verified certificate is a proof whatever the solver said; its claim is kept apart.

The solver's status is stubbed (Clarabel's real answer with its status replaced), so
these tests do not depend on Clarabel ever stopping short of optimal on these data.
"""

import dataclasses

import numpy as np
import pytest

from lpvtool.lmi import LoopData, SolverOptions, solve_lmi, terms_for
from lpvtool.lmi.conic.direct import RawSolve, solve_direct
from lpvtool.lmi.families import get

OPTS = SolverOptions()
ONE = terms_for("vertex", 1)


def _lti(A, Bw, C, Dw):
    arr = [np.array(x, dtype=float) for x in (A, Bw, C, Dw)]
    return {(0, 0): LoopData(*arr)}


STABLE = _lti([[-1, 2], [0, -3]], [[1], [0]], np.eye(2), [[0], [0]])
UNSTABLE = _lti([[0.1, 2], [0, -3]], [[1], [0]], np.eye(2), [[0], [0]])
LAG = _lti([[-1]], [[1]], [[1]], [[0]])  # G = 1/(s+1), ‖G‖∞ = 1


def _stub(status, vendor, *, Q=None) -> SolverOptions:
    """Options whose direct Clarabel path gives Clarabel's real answer, status replaced."""

    def fake(*args, **kwargs):
        raw = solve_direct(*args, **kwargs)
        return dataclasses.replace(
            raw,
            status=status,
            problem_status="unknown" if status == "premature" else raw.problem_status,
            vendor_status=vendor,
            Q=raw.Q if Q is None else Q,
        )

    return dataclasses.replace(OPTS, direct=fake)


# Two answers short of optimal, as lpvtool's status and Clarabel's: solved to reduced
# accuracy, and stopped at the iteration limit.
SHORT_OF_OPTIMAL = pytest.mark.parametrize(
    ("status", "vendor"), [("feasible", "AlmostSolved"), ("premature", "MaxIterations")]
)


@SHORT_OF_OPTIMAL
def test_verified_lyapunov_certificate_is_certified_short_of_optimal(status, vendor):
    opts = _stub(status, vendor)
    res = solve_lmi("lyapunov", ONE, STABLE, options=opts)
    assert res.status == "certified"
    assert res.verification is not None and res.verification.verified
    assert res.claim is not None and res.claim.status == status
    assert res.claim.vendor_status == vendor
    assert vendor in res.message and "short of optimal" in res.message


def test_verified_gamma_short_of_optimal_is_an_upper_bound_not_the_minimum():
    opts = _stub("feasible", "AlmostSolved")
    res = solve_lmi("brl", ONE, LAG, minimise_gamma=True, options=opts)
    assert res.status == "certified"
    assert res.gamma is not None and res.gamma >= 1.0 - 1e-6  # ‖G‖∞ = 1 bounds it below
    assert "certified upper bound, not claimed to be the minimum" in res.message
    assert res.claim is not None and res.claim.vendor_status == "AlmostSolved"


def test_unverified_answer_short_of_optimal_stays_inconclusive():
    opts = _stub("feasible", "AlmostSolved", Q=-np.eye(2))  # Q ≺ 0: no certificate
    res = solve_lmi("lyapunov", ONE, STABLE, options=opts)
    assert res.status == "inconclusive"


@SHORT_OF_OPTIMAL
def test_no_strict_solution_short_of_optimal_is_not_infeasible(status, vendor):
    opts = _stub(status, vendor)
    res = solve_lmi("lyapunov", ONE, UNSTABLE, options=opts)
    assert res.status == "inconclusive"
    assert res.claim is not None and res.claim.status == status


def _claims_infeasible(vendor) -> SolverOptions:
    """Options whose direct Clarabel path claims infeasibility without solving."""
    fake = RawSolve("infeasible", "infeasible", vendor, None, 0.0)
    return dataclasses.replace(OPTS, direct=lambda *a, **k: fake)


@pytest.mark.parametrize("vendor", ["PrimalInfeasible", "AlmostPrimalInfeasible"])
def test_a_solver_infeasibility_claim_is_no_proof(vendor):
    """The review's B1: a stable plant, the solver stubbed to claim infeasibility."""
    from lpvtool.lmi.conic.settle import solve_settled

    opts = _claims_infeasible(vendor)
    cases = [("lyapunov", {}), ("lq", {"Pi": np.eye(2)}), ("brl", {"minimise_gamma": True})]
    cases.append(("brl", {"gamma": 5.0}))
    for family, kw in cases:
        res = solve_settled(get(family), ONE, STABLE, options=opts, enclosure=None, **kw)
        assert res.status == "inconclusive", (family, kw, res.message)
        assert (
            "nothing is proven" in res.message
            or "short of" in res.message
            or ("Lyapunov" in res.message)
        ), res.message


def test_a_claimed_infeasibility_with_a_proof_stays_infeasible():
    """An unstable vertex: the eigenvalue proof stands whatever the solver's claim."""
    opts = _claims_infeasible("PrimalInfeasible")
    res = solve_lmi("lyapunov", ONE, UNSTABLE, options=opts)
    assert res.status == "infeasible" and "Re λ" in res.message, res.message
