"""Tests of the PICOS → Clarabel interface.

Every solver test is a cross-check against PICOS's own CVXOPT interface and,
where one exists, a closed form (λ_max, the Lyapunov equation, an H∞ norm).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import picos
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from lpvtool.errors import UsageError
from lpvtool.lmi.conic.clarabel import ClarabelSolver, picos_solver_options, solve_with
from lpvtool.lmi.conic.cones import CLARABEL_CLAIMS, smat, svec, svec_operator, svec_rows

TOL = 1e-6

# --------------------------------------------------------------------------
# svec: Clarabel's PSDTriangleConeT format.
# --------------------------------------------------------------------------


def symmetric_matrices_of(n: int, bound: float = 1e2) -> st.SearchStrategy[np.ndarray]:
    elements = st.floats(-bound, bound, allow_nan=False, allow_infinity=False)
    return arrays(np.float64, (n, n), elements=elements).map(lambda m: (m + m.T) / 2)


def symmetric_matrices(max_n: int = 6) -> st.SearchStrategy[np.ndarray]:
    return st.integers(1, max_n).flatmap(symmetric_matrices_of)


def test_svec_order_is_upper_triangle_column_by_column() -> None:
    rows, cols, scale = svec_rows(3)
    assert list(zip(rows.tolist(), cols.tolist(), strict=True)) == [
        (0, 0),
        (0, 1),
        (1, 1),
        (0, 2),
        (1, 2),
        (2, 2),
    ]
    r2 = math.sqrt(2.0)
    np.testing.assert_allclose(scale, [1.0, r2, 1.0, r2, r2, 1.0])


def test_svec_of_a_known_matrix() -> None:
    m = np.array([[1.0, 2.0, 4.0], [2.0, 3.0, 5.0], [4.0, 5.0, 6.0]])
    r2 = math.sqrt(2.0)
    np.testing.assert_allclose(svec(m), [1.0, 2 * r2, 3.0, 4 * r2, 5 * r2, 6.0])
    np.testing.assert_array_equal(smat(svec(m)), m)


def test_svec_small_orders() -> None:
    assert svec(np.zeros((0, 0))).shape == (0,)
    np.testing.assert_array_equal(svec([[7.0]]), [7.0])
    np.testing.assert_array_equal(smat([7.0]), [[7.0]])


def test_svec_and_smat_refuse_bad_shapes() -> None:
    with pytest.raises(ValueError, match="square"):
        svec(np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"n\(n\+1\)/2, got length 4"):
        smat(np.zeros(4))
    with pytest.raises(ValueError, match="n >= 0"):
        svec_rows(-1)


@given(symmetric_matrices())
def test_smat_inverts_svec(m: np.ndarray) -> None:
    np.testing.assert_allclose(smat(svec(m)), m, rtol=1e-14, atol=1e-12)
    assert svec(m).size == m.shape[0] * (m.shape[0] + 1) // 2


@given(st.integers(1, 6).flatmap(lambda n: st.tuples(*(2 * [symmetric_matrices_of(n)]))))
def test_svec_inner_product_is_trace(pair: tuple[np.ndarray, np.ndarray]) -> None:
    x, y = pair
    expected = np.trace(x @ y)
    assert np.dot(svec(x), svec(y)) == pytest.approx(expected, rel=1e-9, abs=1e-6)


@given(symmetric_matrices())
def test_svec_operator_maps_column_major_vec_to_svec(m: np.ndarray) -> None:
    n = m.shape[0]
    np.testing.assert_allclose(
        svec_operator(n) @ m.flatten(order="F"), svec(m), rtol=1e-14, atol=1e-12
    )


def test_svec_operator_symmetrises_a_nonsymmetric_input() -> None:
    m = np.arange(9.0).reshape(3, 3)
    np.testing.assert_allclose(svec_operator(3) @ m.flatten(order="F"), svec((m + m.T) / 2))


def test_picos_vectorises_column_major() -> None:
    c = np.arange(6.0).reshape(2, 3)
    constant = picos.Constant("C", c)
    np.testing.assert_array_equal(np.array(constant._constant_coef).ravel(), c.flatten("F"))


def test_lmi_expression_of_a_symmetric_variable_maps_to_svec() -> None:
    # The rows Clarabel receives for A Q + Q Aᵀ + C, with Q a SymmetricVariable
    # (whose internal vector is PICOS's own, not Clarabel's), equal svec of its
    # value for a given Q.
    a = np.array([[-1.0, 2.0, 0.5], [0.0, -3.0, 1.0], [0.3, 0.0, -2.0]])
    c = np.array([[1.0, 0.2, 0.0], [0.2, 2.0, -0.4], [0.0, -0.4, 3.0]])
    q = picos.SymmetricVariable("Q", 3)
    q_value = np.array([[2.0, 0.5, -0.1], [0.5, 1.0, 0.3], [-0.1, 0.3, 4.0]])
    q.value = q_value
    expression = a * q + q * a.T + c
    g, h = expression.scipy_sparse_matrix_form(varOffsetMap={q: 0}, dense_b=True)
    internal = np.array(q.internal_value).ravel()
    assert internal.size == 6
    rows = svec_operator(3) @ (g @ internal + h)
    np.testing.assert_allclose(rows, svec(a @ q_value + q_value @ a.T + c), atol=1e-12)
    np.testing.assert_allclose(smat(rows), np.array(expression.value), atol=1e-12)


@pytest.mark.parametrize("relation", [">>", "<<"])
def test_clarabel_receives_svec_of_the_lmi_expression(relation: str) -> None:
    # s = b - A x is what Clarabel constrains to its PSD cone; for any value of
    # the variables it must be svec of the matrix PICOS poses PSD.
    a = np.array([[-1.0, 2.0, 0.5], [0.0, -3.0, 1.0], [0.3, 0.0, -2.0]])
    c = np.array([[1.0, 0.2, 0.0], [0.2, 2.0, -0.4], [0.0, -0.4, 3.0]])
    q = picos.SymmetricVariable("Q", 3)
    t = picos.RealVariable("t")
    expression = a * q + q * a.T + t * c
    p = picos.Problem()
    identity = picos.Constant(np.eye(3))
    p += (expression >> identity) if relation == ">>" else (identity << expression)
    p.solve(ad_hoc_solver=ClarabelSolver, primals=None)
    data = p.strategy.solver.int
    assert data["A"].shape == (6, 7)

    q_value = np.array([[2.0, 0.5, -0.1], [0.5, 1.0, 0.3], [-0.1, 0.3, 4.0]])
    q.value, t.value = q_value, 0.7
    # Clarabel's x stacks PICOS's internal vectors in the problem's order.
    x = np.concatenate([np.array(v.internal_value).ravel() for v in p.variables.values()])
    slack = data["b"] - data["A"] @ x
    expected = a @ q_value + q_value @ a.T + 0.7 * c - np.eye(3)
    np.testing.assert_allclose(slack, svec(expected), atol=1e-12)


# --------------------------------------------------------------------------
# Cross-checks against CVXOPT.
# --------------------------------------------------------------------------


def snapshot(problem: picos.Problem, solution: Any) -> dict[str, Any]:
    return {
        "status": solution.claimedStatus,
        "value": float(problem.value),
        "primals": {name: np.array(v.value, dtype=float) for name, v in problem.variables.items()},
        "duals": [
            None if c.dual is None else np.array(c.dual, dtype=float)
            for c in problem.constraints.values()
        ],
    }


def solve_both(problem: picos.Problem) -> tuple[dict[str, Any], dict[str, Any]]:
    """Solve with Clarabel, then CVXOPT; return both snapshots."""
    clarabel_solution = solve_with(problem, solver="clarabel")
    assert clarabel_solution.solver == "clarabel"
    assert clarabel_solution.info["clarabel_status"] == "Solved"
    ours = snapshot(problem, clarabel_solution)
    theirs = snapshot(problem, solve_with(problem, solver="cvxopt"))
    return ours, theirs


def assert_agree(
    ours: dict[str, Any],
    theirs: dict[str, Any],
    *,
    duals: bool = True,
    tol: float = TOL,
) -> None:
    assert ours["status"] == theirs["status"] == "optimal"
    assert ours["value"] == pytest.approx(theirs["value"], abs=tol, rel=tol)
    for name, value in ours["primals"].items():
        np.testing.assert_allclose(value, theirs["primals"][name], atol=tol, rtol=tol)
    if duals:
        for mine, other in zip(ours["duals"], theirs["duals"], strict=True):
            np.testing.assert_allclose(mine, other, atol=tol, rtol=tol)


def test_lp_with_inequalities_and_bounds() -> None:
    x = picos.RealVariable("x", 3, lower=[0, 0, -1], upper=[10, 10, 10])
    p = picos.Problem()
    p.set_objective("min", 2 * x[0] + 3 * x[1] - x[2])
    p += x[0] + x[1] >= 1
    p += x[0] - x[2] >= -2
    p += x[1] + x[2] <= 4
    ours, theirs = solve_both(p)
    assert_agree(ours, theirs)
    assert ours["value"] == pytest.approx(-1.0, abs=TOL)
    np.testing.assert_allclose(ours["primals"]["x"].ravel(), [1.0, 0.0, 3.0], atol=TOL)


def test_lp_with_equalities_maximised() -> None:
    x = picos.RealVariable("x", 3)
    p = picos.Problem()
    p.set_objective("max", x[0] + 2 * x[1] + 3 * x[2] + 5)
    p += x >= 0
    p += x[0] + x[1] + x[2] == 1
    p += x[0] - x[1] == 0.2
    ours, theirs = solve_both(p)
    assert_agree(ours, theirs)
    # x = (0.2, 0, 0.8): value 0.2 + 2.4 + 5, the constant included.
    assert ours["value"] == pytest.approx(7.6, abs=TOL)
    np.testing.assert_allclose(ours["primals"]["x"].ravel(), [0.2, 0.0, 0.8], atol=TOL)


@pytest.mark.parametrize("direction", ["min", "max"])
def test_minimise_and_maximise_the_same_objective(direction: str) -> None:
    x = picos.RealVariable("x", 2)
    p = picos.Problem()
    p.set_objective(direction, x[0] - x[1])
    p += abs(x[0]) <= 1  # a scalar abs: affine after PICOS's reformulation
    p += -2 <= x[1], x[1] <= 3
    ours, theirs = solve_both(p)
    assert_agree(ours, theirs)
    assert ours["value"] == pytest.approx(-4.0 if direction == "min" else 3.0, abs=TOL)


def test_feasibility_problem_without_objective() -> None:
    x = picos.RealVariable("x", 2)
    p = picos.Problem()
    p += x >= 1, x[0] + x[1] <= 5
    solution = p.solve(ad_hoc_solver=ClarabelSolver)
    assert solution.claimedStatus == "optimal"
    assert p.check_current_value_feasibility()[0]


def strictly_complementary_sdp(
    seed: int = 4,
) -> tuple[list[np.ndarray], list[float], np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """min ⟨C, X⟩ s.t. ⟨A_k, X⟩ = b_k, X ⪰ 0 with a known unique solution.

    X* = U diag(2, 1, 0, 0) Uᵀ and Z* = U diag(0, 0, 1.5, 0.5) Uᵀ are
    complementary (X* Z* = 0, rank X* + rank Z* = n); C = Σ y*_k A_k + Z*
    and b_k = ⟨A_k, X*⟩ make (X*, y*, Z*) optimal. With m = 5 generic A_k,
    r(r+1)/2 = 3 ≤ m ≤ n(n+1)/2 - 3 = 7, so both sides are nondegenerate
    and the solution is unique (Alizadeh, Haeberly & Overton 1997).
    """
    rng = np.random.default_rng(seed)
    n, m = 4, 5
    u, _ = np.linalg.qr(rng.standard_normal((n, n)))
    x_star = u @ np.diag([2.0, 1.0, 0.0, 0.0]) @ u.T
    z_star = u @ np.diag([0.0, 0.0, 1.5, 0.5]) @ u.T
    a = [(s + s.T) / 2 for s in rng.standard_normal((m, n, n))]
    y_star = rng.standard_normal(m)
    c = sum(yk * ak for yk, ak in zip(y_star, a, strict=True)) + z_star
    b = [float(np.trace(ak @ x_star)) for ak in a]
    return a, b, c, x_star, y_star, z_star


def sdp_problem(a: list[np.ndarray], b: list[float], c: np.ndarray) -> picos.Problem:
    x = picos.SymmetricVariable("X", c.shape[0])
    p = picos.Problem()
    p.set_objective("min", (picos.Constant(c) | x))
    for ak, bk in zip(a, b, strict=True):
        p += (picos.Constant(ak) | x) == bk
    p += x >> 0
    return p


def test_sdp_with_trace_equalities_agrees_with_cvxopt() -> None:
    a, b, c, x_star, _, _ = strictly_complementary_sdp()
    p = sdp_problem(a, b, c)
    ours, theirs = solve_both(p)
    assert ours["value"] == pytest.approx(theirs["value"], abs=TOL)
    assert ours["value"] == pytest.approx(float(np.trace(c @ x_star)), abs=TOL)
    # At Clarabel's default gap (1e-8) a point on the curved PSD boundary is
    # only accurate to about √1e-8; the tight test below reaches 1e-6.
    np.testing.assert_allclose(ours["primals"]["X"], theirs["primals"]["X"], atol=1e-3)
    for mine, other in zip(ours["duals"], theirs["duals"], strict=True):
        np.testing.assert_allclose(mine, other, atol=1e-3)


def test_sdp_with_tight_tolerances_reaches_the_known_solution() -> None:
    a, b, c, x_star, y_star, z_star = strictly_complementary_sdp()
    p = sdp_problem(a, b, c)
    solution = p.solve(ad_hoc_solver=ClarabelSolver, **{"*_ipm_opt_tol": 1e-11})
    assert solution.info["clarabel_status"] == "Solved"
    *equalities, lmi = p.constraints.values()
    np.testing.assert_allclose(np.array(p.variables["X"].value), x_star, atol=TOL)
    # The dual point sits on the curved PSD boundary too: √(1e-11) ≈ 3e-6.
    np.testing.assert_allclose([e.dual for e in equalities], y_star, atol=1e-5)
    np.testing.assert_allclose(np.array(lmi.dual), z_star, atol=1e-5)


@pytest.mark.parametrize("relation", [">>", "<<"])
def test_lambda_max_closed_form(relation: str) -> None:
    rng = np.random.default_rng(7)
    m = rng.standard_normal((5, 5))
    m = (m + m.T) / 2
    eigenvalues, eigenvectors = np.linalg.eigh(m)
    t = picos.RealVariable("t")
    p = picos.Problem()
    p.set_objective("min", t)
    if relation == ">>":
        p += t * np.eye(5) - m >> 0
    else:
        p += picos.Constant(m) << t * np.eye(5)
    ours, theirs = solve_both(p)
    assert_agree(ours, theirs)
    assert ours["value"] == pytest.approx(eigenvalues[-1], abs=TOL)
    # The LMI's dual is v vᵀ for the top eigenvector v.
    v = eigenvectors[:, -1]
    np.testing.assert_allclose(ours["duals"][0], np.outer(v, v), atol=1e-6)


@settings(max_examples=20, deadline=None)
@given(symmetric_matrices(max_n=5))
def test_lambda_max_of_random_symmetric_matrices(m: np.ndarray) -> None:
    n = m.shape[0]
    t = picos.RealVariable("t")
    p = picos.Problem()
    p.set_objective("min", t)
    p += t * np.eye(n) >> m
    # A multiple top eigenvalue (e.g. m = -12·11ᵀ) can end AlmostSolved, as it
    # does through CVXPY's own Clarabel interface.
    solution = p.solve(ad_hoc_solver=ClarabelSolver, primals=None)
    assert solution.info["clarabel_status"] in {"Solved", "AlmostSolved"}
    scale = max(1.0, float(np.abs(m).max()))
    assert t.value == pytest.approx(np.linalg.eigvalsh(m)[-1], abs=1e-6 * scale)


HURWITZ = np.array([[-1.0, 2.0], [-0.5, -3.0]])


def test_lyapunov_minimal_trace_is_the_lyapunov_equation_solution() -> None:
    # For Hurwitz A, min tr Q s.t. A Q + Q Aᵀ ⪯ -I is attained at the solution
    # of A Q + Q Aᵀ = -I, the smallest Q (in the PSD order) satisfying the LMI.
    q = picos.SymmetricVariable("Q", 2)
    p = picos.Problem()
    p.set_objective("min", picos.trace(q))
    p += HURWITZ * q + q * HURWITZ.T << -np.eye(2)
    ours, theirs = solve_both(p)
    assert_agree(ours, theirs)
    expected = scipy.linalg.solve_continuous_lyapunov(HURWITZ, -np.eye(2))
    np.testing.assert_allclose(ours["primals"]["Q"], expected, atol=1e-6)


def test_lyapunov_feasibility_certificate_holds_in_float64() -> None:
    q = picos.SymmetricVariable("Q", 2)
    p = picos.Problem()
    p += HURWITZ * q + q * HURWITZ.T << -np.eye(2)
    p += q >> np.eye(2)
    solution = p.solve(ad_hoc_solver=ClarabelSolver)
    assert solution.info["clarabel_status"] == "Solved"
    q_value = np.array(q.value)
    np.testing.assert_array_equal(q_value, q_value.T)
    residual = HURWITZ @ q_value + q_value @ HURWITZ.T
    assert np.linalg.eigvalsh(residual).max() <= -1.0 + 1e-7
    assert np.linalg.eigvalsh(q_value).min() >= 1.0 - 1e-7


def test_lyapunov_lmi_of_an_unstable_matrix_is_infeasible() -> None:
    unstable = np.array([[0.5, 1.0], [0.0, -1.0]])
    q = picos.SymmetricVariable("Q", 2)
    p = picos.Problem()
    p += unstable * q + q * unstable.T << -np.eye(2)
    p += q >> np.eye(2)
    solution = p.solve(ad_hoc_solver=ClarabelSolver, primals=None)
    assert solution.info["clarabel_status"] in {"PrimalInfeasible", "AlmostPrimalInfeasible"}
    assert solution.problemStatus == "infeasible"


def test_bounded_real_lemma_block_lmi_gives_the_hinf_norm() -> None:
    # G(s) = 1/(s+1) + 1/(s+2): |G(jω)| peaks at ω = 0, so ‖G‖∞ = 1.5.
    a = np.diag([-1.0, -2.0])
    b = np.ones((2, 1))
    c = np.ones((1, 2))
    d = np.zeros((1, 1))
    q = picos.SymmetricVariable("Q", 2)
    gamma = picos.RealVariable("gamma")
    big = picos.block(
        [
            [a * q + q * a.T, b, q * c.T],
            [b.T, -gamma * np.eye(1), d.T],
            [c * q, d, -gamma * np.eye(1)],
        ]
    )
    p = picos.Problem()
    p.set_objective("min", gamma)
    p += big << 0
    p += q >> 0
    ours, theirs = solve_both(p)
    # Q is not unique at the optimal γ; compare γ only.
    assert ours["value"] == pytest.approx(theirs["value"], abs=TOL)
    assert ours["value"] == pytest.approx(1.5, abs=TOL)
    assert np.linalg.eigvalsh(np.array(big.value)).max() <= 1e-7
    frequencies = np.linspace(0.0, 50.0, 2001)
    peak = max(
        abs((c @ np.linalg.solve(1j * w * np.eye(2) - a, b) + d).item()) for w in frequencies
    )
    assert peak == pytest.approx(1.5, abs=1e-12)


def test_second_order_cone_has_the_closed_form_maximiser() -> None:
    # max aᵀx s.t. ‖x‖ ≤ 2 is attained at x = 2a/‖a‖.
    a = np.array([1.0, -2.0, 0.5])
    x = picos.RealVariable("x", 3)
    p = picos.Problem()
    p.set_objective("max", a.T * x)
    p += abs(x) <= 2
    ours, theirs = solve_both(p)
    assert_agree(ours, theirs)
    np.testing.assert_allclose(ours["primals"]["x"].ravel(), 2 * a / np.linalg.norm(a), atol=TOL)
    assert ours["value"] == pytest.approx(2 * np.linalg.norm(a), abs=TOL)


def test_rotated_second_order_cone_agrees_with_cvxopt() -> None:
    # min u + v - aᵀx s.t. ‖x‖² ≤ u v, u ≤ 2: PICOS hands Clarabel a rotated
    # cone. For fixed u the best is x = u a/2, v = ‖x‖²/u, value u (1 - ‖a‖²/4),
    # decreasing in u for ‖a‖² = 10: u = 2, x = a, value 2 - ‖a‖²/2 = -3.
    a = np.array([1.0, 3.0])
    x = picos.RealVariable("x", 2)
    u = picos.RealVariable("u")
    v = picos.RealVariable("v")
    p = picos.Problem()
    p.set_objective("min", u + v - a.T * x)
    p += abs(x) ** 2 <= u * v
    p += u <= 2
    ours, theirs = solve_both(p)
    assert ours["value"] == pytest.approx(theirs["value"], abs=TOL)
    assert ours["value"] == pytest.approx(-3.0, abs=TOL)
    # A point on the curved cone boundary: accurate to about √(gap).
    np.testing.assert_allclose(ours["primals"]["x"].ravel(), a, atol=1e-3)
    assert ours["duals"][1] == pytest.approx(theirs["duals"][1], abs=TOL)


def test_same_data_as_cvxpys_clarabel_interface() -> None:
    # An independent route to the same solver: CVXPY's own Clarabel interface.
    # A mistake in svec order or √2 scaling would change the iterates and,
    # for most problems, the answer.
    cp = pytest.importorskip("cvxpy")
    rng = np.random.default_rng(11)
    a = rng.standard_normal((3, 3)) - 3.0 * np.eye(3)
    w = rng.standard_normal((3, 3))
    w = w @ w.T + np.eye(3)

    q = picos.SymmetricVariable("Q", 3)
    p = picos.Problem()
    p.set_objective("min", (picos.Constant(w) | q))
    p += a * q + q * a.T << -np.eye(3)
    solution = p.solve(ad_hoc_solver=ClarabelSolver)
    assert solution.info["clarabel_status"] == "Solved"

    qc = cp.Variable((3, 3), symmetric=True)
    reference = cp.Problem(cp.Minimize(cp.trace(w @ qc)), [a @ qc + qc @ a.T << -np.eye(3)])
    reference.solve(solver="CLARABEL")
    assert p.value == pytest.approx(reference.value, abs=1e-7)
    lyapunov = scipy.linalg.solve_continuous_lyapunov(a, -np.eye(3))
    assert p.value == pytest.approx(float(np.trace(w @ lyapunov)), abs=TOL)


# --------------------------------------------------------------------------
# Statuses.
# --------------------------------------------------------------------------


def test_infeasible_sdp_reports_infeasible() -> None:
    x = picos.SymmetricVariable("X", 2)
    p = picos.Problem()
    p += x >> 0
    p += picos.trace(x) == -1
    solution = p.solve(ad_hoc_solver=ClarabelSolver, primals=None)
    assert solution.info["clarabel_status"] == "PrimalInfeasible"
    assert solution.problemStatus == "infeasible"
    assert solution.primalStatus in {"infeasible", "empty"}
    with pytest.raises(picos.SolutionFailure):
        p.solve(ad_hoc_solver=ClarabelSolver)


def test_unbounded_lp_reports_unbounded() -> None:
    x = picos.RealVariable("x", 2)
    p = picos.Problem()
    p.set_objective("max", x[0])
    p += x[1] <= 0
    solution = p.solve(ad_hoc_solver=ClarabelSolver, primals=None)
    assert solution.info["clarabel_status"] == "DualInfeasible"
    assert solution.problemStatus == "unbounded"


def test_iteration_limit_reports_premature() -> None:
    rng = np.random.default_rng(1)
    m = rng.standard_normal((6, 6))
    t = picos.RealVariable("t")
    p = picos.Problem()
    p.set_objective("min", t)
    p += t * np.eye(6) >> m + m.T
    solution = p.solve(ad_hoc_solver=ClarabelSolver, primals=None, max_iterations=1)
    assert solution.info["clarabel_status"] == "MaxIterations"
    assert solution.info["clarabel_iterations"] == 1
    assert solution.primalStatus == "premature"


def test_status_table_covers_every_clarabel_status() -> None:
    import clarabel

    names = {n for n in dir(clarabel.SolverStatus) if not n.startswith("_")}
    assert names <= set(CLARABEL_CLAIMS)
    assert CLARABEL_CLAIMS["Solved"] == ("optimal", "optimal", "feasible")
    assert CLARABEL_CLAIMS["AlmostSolved"][0] == "feasible"
    assert CLARABEL_CLAIMS["NumericalError"][0] == "failure"


# --------------------------------------------------------------------------
# What Clarabel refuses, options and solver selection.
# --------------------------------------------------------------------------


def test_supports_rejects_an_integer_program() -> None:
    z = picos.IntegerVariable("z", 2)
    p = picos.Problem()
    p.set_objective("min", z[0] + z[1])
    p += z >= 0.5
    assert not ClarabelSolver.supports(p.footprint)
    supported, reason = ClarabelSolver.supports(p.footprint, explain=True)
    assert not supported and "IntegerVariable" in reason
    with pytest.raises(picos.SolutionFailure):
        p.solve(ad_hoc_solver=ClarabelSolver)


def test_supports_rejects_a_quadratic_objective_as_given() -> None:
    x = picos.RealVariable("x", 2)
    p = picos.Problem()
    p.set_objective("min", x[0] ** 2 + x[1])
    p += x >= 1
    supported, reason = ClarabelSolver.supports(p.footprint, explain=True)
    assert not supported and "QuadraticExpression" in reason
    # PICOS may still reformulate it into a cone program Clarabel takes.
    p.solve(ad_hoc_solver=ClarabelSolver)
    np.testing.assert_allclose(np.array(x.value).ravel(), [1.0, 1.0], atol=1e-6)


def test_unsupported_option_warns_or_raises_when_strict(capsys: pytest.CaptureFixture[str]) -> None:
    x = picos.RealVariable("x")
    p = picos.Problem()
    p.set_objective("min", x)
    p += x >= 1
    p.solve(ad_hoc_solver=ClarabelSolver, lp_root_method="psimplex")
    assert "lp_root_method" in capsys.readouterr().out
    with pytest.raises(picos.solvers.UnsupportedOptionError):
        p.solve(ad_hoc_solver=ClarabelSolver, lp_root_method="psimplex", strict_options=True)


def test_with_settings_applies_and_validates_clarabel_settings() -> None:
    x = picos.RealVariable("x", 2)
    p = picos.Problem()
    p.set_objective("min", x[0] + x[1])
    p += x >= 1
    limited = ClarabelSolver.with_settings(max_iter=1, presolve_enable=False)
    assert issubclass(limited, ClarabelSolver)
    assert ClarabelSolver._settings_overrides == {}
    solution = p.solve(ad_hoc_solver=limited, primals=None)
    assert solution.info["clarabel_iterations"] <= 1
    with pytest.raises(UsageError, match="not a Clarabel setting"):
        ClarabelSolver.with_settings(max_iterations=3)
    with pytest.raises(UsageError, match="refuses"):
        ClarabelSolver.with_settings(max_iter="many")


def test_picos_solver_options() -> None:
    assert picos_solver_options("clarabel") == {"ad_hoc_solver": ClarabelSolver}
    assert picos_solver_options("cvxopt") == {"solver": "cvxopt"}
    with pytest.raises(UsageError, match="clarabel") as error:
        picos_solver_options("no-such-solver")
    assert "cvxopt" in str(error.value)


def test_switching_solvers_on_one_problem() -> None:
    x = picos.RealVariable("x")
    p = picos.Problem()
    p.set_objective("min", x)
    p += x >= 2
    for name in ("clarabel", "cvxopt", "clarabel", "cvxopt"):
        solution = solve_with(p, solver=name)
        assert solution.solver == name
        assert x.value == pytest.approx(2.0, abs=TOL)


def test_status_claims_are_picos_status_words() -> None:
    """The table is written in plain strings; they are PICOS's SS_*/PS_* constants."""
    from picos.modeling import solution as picos_solution

    words = {
        getattr(picos_solution, name)
        for name in dir(picos_solution)
        if name.startswith(("SS_", "PS_"))
    }
    for primal, dual, problem in CLARABEL_CLAIMS.values():
        assert {primal, dual, problem} <= words
    assert picos_solution.SS_OPTIMAL == "optimal"
    assert picos_solution.PS_FEASIBLE == "feasible"
    assert picos_solution.PS_UNBOUNDED == "unbounded"
