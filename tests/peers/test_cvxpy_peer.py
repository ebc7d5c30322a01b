"""lpvtool's LMI tests against an independent CVXPY peer (tests/peers_cvxpy.py).

The peer writes the QS test and the bounded-real γ_min problem from scratch in
CVXPY (its own conditioning, its own blocks, CLARABEL with an SCS fallback); lpvtool
is used here only to load specs, build models, design gains, form the closed-loop
data and list the terms.  Compared:

1. the buck converter (specs/buck.yaml): ``run_check`` verdicts and γ_min under the
   all-pairs and vertex conditions, and ``solve_lmi`` under the pairwise ones;
2. seeded random plants: the QS verdict (certified ⇔ peer strictly feasible) and γ_min
   under vertex, pairwise and all-pairs terms, plus hand-made infeasible pairs
   (Remark 3.1.2) that must never be certified;
3. soundness: every Q that lpvtool certifies is re-checked with numpy.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import peers_cvxpy as peer
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lpvtool.analysis import CheckOptions, CheckResult, closed_loop_data, run_check
from lpvtool.analysis import TestResult as CheckTest
from lpvtool.design import design_at_vertices
from lpvtool.lmi.conic.solve import LmiResult, SolverOptions, solve_lmi
from lpvtool.lmi.families import LoopData
from lpvtool.lmi.relaxations.conditions import terms_for
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec

SPECS = Path(__file__).resolve().parents[2] / "specs"
KINDS = ("vertex", "pairwise", "all_pairs")
SEEDS = tuple(range(15))
OPTS = SolverOptions()
GAMMA_RTOL = 1e-3
#: Peer margins |t*| below this are too close to the QS boundary to compare verdicts.
AMBIGUOUS_T = 1e-5
#: A certificate's LMI must beat this (after diagonal congruence to a unit diagonal).
EIG_TOL = 1e-12


# --- shared, computed once -------------------------------------------------------------


@dataclass(frozen=True)
class SpecCase:
    model: Any
    gains: Any
    data: dict[tuple[int, int], LoopData]
    n_vertices: int


@functools.cache
def spec_case(name: str) -> SpecCase:
    s = load_spec(SPECS / f"{name}.yaml")
    model = build_model(s)
    gains = design_at_vertices(model, s.design)
    return SpecCase(model, gains, closed_loop_data(model, gains.K), model.polytope.n_vertices)


@functools.cache
def buck_check() -> CheckResult:
    b = spec_case("buck")
    return run_check(b.model, b.gains, CheckOptions(gamma=None, conditions="all_pairs"))


def named(check: CheckResult, name: str) -> CheckTest:
    (found,) = [t for t in check.tests if t.name == name]
    return found


@functools.cache
def buck_peer(kind: str) -> tuple[peer.PeerQS, peer.PeerGamma]:
    b = spec_case("buck")
    terms = terms_for(kind, b.n_vertices)
    return peer.peer_qs(terms, b.data), peer.peer_gamma_min(terms, b.data)


@dataclass(frozen=True)
class Compared:
    """lpvtool and the peer on one (data, kind)."""

    data: dict[tuple[int, int], LoopData]
    terms: tuple[tuple[tuple[int, int], ...], ...]
    info: dict[str, Any]
    qs: LmiResult
    peer_qs: peer.PeerQS
    brl: LmiResult | None
    peer_gamma: peer.PeerGamma | None


@functools.cache
def random_data(seed: int) -> tuple[dict[tuple[int, int], LoopData], int, dict[str, Any]]:
    return peer.random_case(seed, LoopData)


def compare(
    data: dict[tuple[int, int], LoopData],
    n_vertices: int,
    kind: str,
    info: dict[str, Any],
    *,
    gamma: bool = True,
) -> Compared:
    terms = terms_for(kind, n_vertices)
    qs = solve_lmi("lyapunov", terms, data, options=OPTS)
    pq = peer.peer_qs(terms, data)
    brl = pg = None
    if gamma and (qs.status == "certified" or pq.feasible):
        brl = solve_lmi("brl", terms, data, minimise_gamma=True, options=OPTS)
        pg = peer.peer_gamma_min(terms, data)
    return Compared(data, terms, info, qs, pq, brl, pg)


@functools.cache
def random_compared(seed: int, kind: str) -> Compared:
    data, N, info = random_data(seed)
    return compare(data, N, kind, {**info, "seed": seed, "kind": kind})


def assert_sound(
    family: str, res: LmiResult, terms: Any, data: Any, what: str
) -> tuple[float, float]:
    """Re-check a certified Q in numpy: Q ≻ 0 and every term's LMI ≺ 0 (brl at res.gamma).

    Definiteness is read from D F D, D = diag(|F_kk|^{-1/2}) (a congruence: same inertia),
    because raw eigenvalues of the badly scaled buck / large-γ matrices are noise at the
    level of ε‖F‖.  Returns (λ_min(Q), worst scaled λ_max).
    """
    assert res.status == "certified", what
    assert res.Q is not None, what
    Q = np.asarray(res.Q, dtype=float)
    assert Q.shape[0] == Q.shape[1]
    assert np.allclose(Q, Q.T, rtol=1e-12, atol=0.0), f"{what}: Q is not symmetric"
    if family == "brl":
        assert res.gamma is not None and res.gamma > 0, what
    q_min, _raw, scaled = peer.certificate_eigs(family, Q, terms, data, res.gamma)
    q_scaled = peer.max_eig_congruent(-Q)
    assert q_min > 0 and q_scaled < -EIG_TOL, f"{what}: Q not positive definite ({q_min:.3e})"
    worst = max(scaled)
    assert worst < -EIG_TOL, (
        f"{what}: LMI {int(np.argmax(scaled)) + 1} of {len(scaled)} has λ_max = {worst:.3e} "
        f"(after diagonal congruence) at γ = {res.gamma}"
    )
    return q_min, worst


# --- 1. buck converter ---------------------------------------------------------------


def test_buck_closed_loop_qs_certified_and_peer_agrees() -> None:
    check = buck_check()
    qs = named(check, "closed_loop_qs")
    assert qs.conditions == "all_pairs"
    assert qs.status == "certified", qs.message
    pq, _ = buck_peer("all_pairs")
    assert pq.status == "optimal" and pq.feasible, pq
    # The paper's vertex test is certified too (labelled vertex_only: not a proof here).
    pv = named(check, "closed_loop_qs.paper_vertex")
    assert pv.status == "vertex_only"
    assert buck_peer("vertex")[0].feasible


@pytest.mark.parametrize(
    ("test_name", "kind", "expected"),
    [("l2_gain", "all_pairs", 423.34), ("l2_gain.paper_vertex", "vertex", 21.96)],
)
def test_buck_gamma_min_matches_peer(test_name: str, kind: str, expected: float) -> None:
    t = named(buck_check(), test_name)
    assert t.conditions == kind
    assert t.gamma_min is not None and t.gamma_min.status == "certified", t.message
    ours = t.gamma_min.gamma
    _, pg = buck_peer(kind)
    assert pg.status == "optimal" and pg.gamma is not None, pg
    assert ours == pytest.approx(pg.gamma, rel=GAMMA_RTOL)
    assert ours == pytest.approx(expected, rel=GAMMA_RTOL)


def test_buck_pairwise_gamma_min_matches_peer() -> None:
    b = spec_case("buck")
    res = solve_lmi("brl", terms_for("pairwise", 4), b.data, minimise_gamma=True, options=OPTS)
    _, pg = buck_peer("pairwise")
    assert res.status == "certified", res.message
    assert pg.status == "optimal" and pg.gamma is not None, pg
    assert res.gamma == pytest.approx(pg.gamma, rel=GAMMA_RTOL)
    assert res.gamma == pytest.approx(212.0, rel=GAMMA_RTOL)


def test_buck_peer_gamma_is_monotone_in_the_conditions() -> None:
    # vertex ⊂ pairwise ⊂ all_pairs (all_pairs terms imply the pairwise sums).
    g = [buck_peer(k)[1].gamma for k in KINDS]
    assert all(x is not None for x in g)
    assert g[0] <= g[1] * (1 + 1e-6) and g[1] <= g[2] * (1 + 1e-6), g


def test_buck_certificates_are_sound() -> None:
    b = spec_case("buck")
    check = buck_check()
    for name in ("closed_loop_qs", "closed_loop_qs.paper_vertex"):
        t = named(check, name)
        assert t.lmi is not None
        assert_sound("lyapunov", t.lmi, terms_for(t.conditions, 4), b.data, name)
    for name in ("l2_gain", "l2_gain.paper_vertex"):
        t = named(check, name)
        assert t.gamma_min is not None
        assert_sound("brl", t.gamma_min, terms_for(t.conditions, 4), b.data, name)
    res = solve_lmi("brl", terms_for("pairwise", 4), b.data, minimise_gamma=True, options=OPTS)
    assert_sound("brl", res, terms_for("pairwise", 4), b.data, "pairwise γ_min")


# --- 2. random plants --------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("seed", SEEDS)
def test_random_qs_verdict_matches_peer(seed: int, kind: str) -> None:
    c = random_compared(seed, kind)
    assert c.peer_qs.status == "optimal", c.peer_qs
    if abs(c.peer_qs.margin) < AMBIGUOUS_T:
        pytest.skip(f"peer margin {c.peer_qs.margin:.2e} is on the QS boundary")
    assert (c.qs.status == "certified") == c.peer_qs.feasible, (
        f"{c.info}: lpvtool {c.qs.status} ({c.qs.message}); peer t* = {c.peer_qs.margin:.4g}"
    )
    if not c.peer_qs.feasible:
        assert c.qs.status == "infeasible", c.qs.message


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("seed", SEEDS)
def test_random_gamma_min_matches_peer(seed: int, kind: str) -> None:
    c = random_compared(seed, kind)
    if not (c.qs.status == "certified" and c.peer_qs.feasible):
        pytest.skip("not QS under these terms: no γ_min to compare")
    assert c.brl is not None and c.peer_gamma is not None
    assert c.brl.status == "certified", f"{c.info}: {c.brl.message}"
    assert c.peer_gamma.status == "optimal" and c.peer_gamma.gamma is not None, c.peer_gamma
    assert c.brl.gamma == pytest.approx(c.peer_gamma.gamma, rel=GAMMA_RTOL), c.info


def test_random_cases_are_not_vacuous() -> None:
    """The seeded set must exercise both verdicts and many γ comparisons."""
    verdicts = {(s, k): random_compared(s, k) for s in SEEDS for k in KINDS}
    decided = [c for c in verdicts.values() if abs(c.peer_qs.margin) >= AMBIGUOUS_T]
    feasible = [c for c in decided if c.peer_qs.feasible]
    infeasible = [c for c in decided if not c.peer_qs.feasible]
    assert len(decided) >= 40
    assert len(feasible) >= 15 and len(infeasible) >= 8
    # Some seeds are QS under vertex terms but not under all pairs.
    assert any(
        verdicts[(s, "vertex")].peer_qs.feasible and not verdicts[(s, "all_pairs")].peer_qs.feasible
        for s in SEEDS
    )
    dims = {(random_data(s)[2]["n"], random_data(s)[2]["m"], random_data(s)[2]["q"]) for s in SEEDS}
    assert len(dims) >= 5


# Found by a wider sweep (seeds 100..299, 600 comparisons: every QS verdict agreed and
# every γ_min certified by lpvtool matched the peer within 1.5e-4).  In these two cases
# Clarabel reports "Solved" and lpvtool's γ agrees with the peer's to ~1e-7, but the
# returned (Q, γ) fails lpvtool's own float64 verification at γ (worst scaled eigenvalue
# ≈ 0, within the rounding bound), although it verifies at γ·(1 + 1e-5): γ_min is then
# reported "inconclusive".  solve.py imposes the γ problem's LMIs ⪯ −η I with an absolute
# η = GAMMA_MARGIN = 1e-7 in its scaled units and promises "the optimum is strictly
# feasible and can be verified"; but mapped back into lpvtool's own scaled problem, the
# solver's point has λ_max = +2.0e-11 (seed 136) and +4.2e-9 (seed 238) on a constraint
# imposed ⪯ −1e-7 I: Clarabel's residual (tol_feas 1e-8, relative) exceeds η, so the
# minimiser lands on the boundary of (23) and the margin that verification needs is gone.
NEAR_BOUNDARY_GAMMA = [(136, "pairwise"), (238, "all_pairs")]


@functools.cache
def near_boundary(seed: int, kind: str) -> Compared:
    data, N, info = peer.random_case(seed, LoopData)
    return compare(data, N, kind, {**info, "seed": seed, "kind": kind})


@pytest.mark.parametrize(("seed", "kind"), NEAR_BOUNDARY_GAMMA)
def test_near_boundary_gamma_min_is_certified(seed: int, kind: str) -> None:
    """Clarabel's optimum sits within solver accuracy of the boundary of (23).

    lpvtool used to call these inconclusive; it now verifies the same Q at a γ larger
    by at most 1e-4 (relative) and says so, and the γ still matches the peer.
    """
    c = near_boundary(seed, kind)
    assert c.qs.status == "certified" and c.peer_qs.feasible
    assert c.brl is not None and c.peer_gamma is not None and c.peer_gamma.gamma is not None
    assert c.brl.status == "certified", c.brl.message
    assert c.brl.gamma == pytest.approx(c.peer_gamma.gamma, rel=2e-4)
    assert c.brl.gamma >= c.peer_gamma.gamma * (1 - 1e-6)
    assert_sound("brl", c.brl, c.terms, c.data, f"seed {seed}, {kind}")


def _pair_data(A1: np.ndarray, A2: np.ndarray) -> dict[tuple[int, int], LoopData]:
    """Realisation A = 0, B = I, K_j = −A_cl,j: G_ij = A_cl,j; Bw = C = I, Dw = 0."""
    A = {0: A1, 1: A2}
    eye = np.eye(2)
    return {(i, j): LoopData(A[j], eye, eye, np.zeros((2, 2))) for i in (0, 1) for j in (0, 1)}


INFEASIBLE_PAIRS = {
    # Remark 3.1.2: both Hurwitz, A_cl1 + A_cl2 is not (det < 0): no common Q.
    "remark_3_1_2": (np.array([[0.0, 1.0], [-1.0, -2.0]]), np.array([[0.0, -2.0], [0.5, -2.0]])),
    # Both Hurwitz (eigenvalues −1, −1), their average has the eigenvalue +4.
    "shear_pair": (np.array([[-1.0, 10.0], [0.0, -1.0]]), np.array([[-1.0, 0.0], [10.0, -1.0]])),
}


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("pair", sorted(INFEASIBLE_PAIRS))
def test_infeasible_pairs_are_never_certified(pair: str, kind: str) -> None:
    A1, A2 = INFEASIBLE_PAIRS[pair]
    assert max(np.linalg.eigvals(A1).real) < 0 and max(np.linalg.eigvals(A2).real) < 0
    c = compare(_pair_data(A1, A2), 2, kind, {"pair": pair, "kind": kind}, gamma=False)
    assert c.peer_qs.status == "optimal"
    assert c.peer_qs.margin < -1e-3, c.peer_qs  # clearly no common Q, not even Q ⪰ 0
    assert c.qs.status == "infeasible", c.qs.message
    brl = solve_lmi("brl", c.terms, c.data, minimise_gamma=True, options=OPTS)
    assert brl.status != "certified", brl.message


def test_remark_3_1_2_spec_run_check() -> None:
    r = spec_case("remark_3_1_2")
    check = run_check(r.model, r.gains, CheckOptions(gamma=None))
    qs = named(check, "closed_loop_qs")
    assert qs.conditions == "vertex"
    assert qs.status == "refuted", qs.message  # frozen unstable at the centre
    assert named(check, "l2_gain").status == "refuted"
    assert check.verdict == "refuted"
    pq = peer.peer_qs(terms_for("vertex", r.n_vertices), r.data)
    assert pq.status == "optimal" and pq.margin < -1e-3, pq


# --- 3. soundness of certificates -------------------------------------------------------


@pytest.mark.parametrize("seed", SEEDS)
def test_random_certificates_are_sound(seed: int) -> None:
    checked = 0
    for kind in KINDS:
        c = random_compared(seed, kind)
        what = f"seed {seed}, {kind}"
        if c.qs.status == "certified":
            assert_sound("lyapunov", c.qs, c.terms, c.data, f"{what}, QS")
            checked += 1
        if c.brl is not None and c.brl.status == "certified":
            assert_sound("brl", c.brl, c.terms, c.data, f"{what}, γ_min = {c.brl.gamma}")
            checked += 1
    if not checked:
        pytest.skip("lpvtool certified nothing for this seed")


@settings(
    max_examples=6,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(seed=st.integers(min_value=1_000, max_value=2**31 - 1), kind=st.sampled_from(KINDS))
def test_certified_implies_numpy_checkable(seed: int, kind: str) -> None:
    """Property: whatever lpvtool certifies (QS or γ_min) re-checks in numpy."""
    data, N, _ = peer.random_case(seed, LoopData)
    terms = terms_for(kind, N)
    qs = solve_lmi("lyapunov", terms, data, options=OPTS)
    assert qs.status in ("certified", "infeasible", "inconclusive")
    if qs.status == "certified":
        assert_sound("lyapunov", qs, terms, data, f"seed {seed}, {kind}, QS")
        brl = solve_lmi("brl", terms, data, minimise_gamma=True, options=OPTS)
        if brl.status == "certified":
            assert_sound("brl", brl, terms, data, f"seed {seed}, {kind}, γ_min")
