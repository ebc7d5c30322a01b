"""The LMI family registry (issue 18): one module names the families, and every
registered family's equation gives the same matrix in float and in interval arithmetic."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

import numpy as np
import pytest

import lpvtool
from lpvtool.lmi.enclosure import enclose_lmis, term_intervals
from lpvtool.lmi.families import BY_BUILDER, FAMILIES, NUMPY, Family, LoopData, get
from lpvtool.numerics.intervals import IV_OPS, mid_rad, to_interval

PACKAGE = Path(lpvtool.__file__).parent
REGISTRY = PACKAGE / "lmi" / "families" / "__init__.py"


def test_only_the_registry_names_the_families():
    """No module but the registry holds a family name as a string literal: code
    dispatches on Family fields, and JSON values come from ``family.name``."""
    names = {f.name for f in FAMILIES.values()}
    assert names == {"lyapunov", "lq", "brl", "stein", "dlq", "dbrl"}
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path == REGISTRY:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Constant) and node.value in names:
                found.append(f"{path.relative_to(PACKAGE)}:{node.lineno}: {node.value!r}")
    assert not found, "family names outside the registry:\n" + "\n".join(found)


def test_the_registry_looks_families_up_by_name_and_by_builder():
    for name, family in FAMILIES.items():
        assert get(name) is family
        assert get(family) is family
        assert BY_BUILDER[family.lmi] is family
        assert family.name in repr(family)
        assert set(family.domain) <= {"continuous", "discrete"}
        assert family.settles_through is None or family.settles_through in FAMILIES.values()
    with pytest.raises(ValueError, match="unknown LMI family"):
        get("h2")


def _random_case(seed: int) -> tuple[LoopData, np.ndarray, np.ndarray, float]:
    rng = np.random.default_rng(seed)
    n, nw, nz = (int(k) for k in rng.integers(1, 4, size=3))
    d = LoopData(
        rng.normal(size=(n, n)) - 2 * np.eye(n),
        rng.normal(size=(n, nw)),
        rng.normal(size=(nz, n)),
        rng.normal(size=(nz, nw)),
    )
    M = rng.normal(size=(n, n))
    Q = M @ M.T + n * np.eye(n)
    R = rng.normal(size=(n, n))
    Pi = R @ R.T + np.eye(n)
    return d, Q, Pi, float(rng.uniform(0.5, 3.0))


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("family", list(FAMILIES.values()), ids=lambda f: f.name)
def test_every_family_gives_one_matrix_in_float_and_interval_arithmetic(
    family: Family, seed: int
) -> None:
    """family.lmi on numpy, on mpmath intervals (the any-builder verification) and the
    batched interval64 enclosure of family.tail (the default verification) agree: the
    float matrix lies in both enclosures, up to its own rounding."""
    d, Q, Pi, g = _random_case(seed)
    F = np.asarray(family.lmi(NUMPY, Q, d, Pi=Pi, g=g), dtype=float)
    slack = 1e-12 * max(1.0, float(np.abs(F).max()))

    d_iv = LoopData(*(IV_OPS.const(x) for x in (d.A, d.Bw, d.C, d.Dw)))
    mid, rad = mid_rad(family.lmi(IV_OPS, Q, d_iv, Pi=Pi, g=to_interval(g)))
    assert mid.shape == F.shape
    assert np.all(np.abs(F - mid) <= rad + slack)

    enc = enclose_lmis(family, Q, term_intervals([[(0, 0)]], {(0, 0): d}), Pi=Pi, g=g)
    assert enc.mid.shape == (1, *F.shape)
    assert np.all(np.abs(F - enc.mid[0]) <= enc.rad[0] + slack)


# -- a family from outside the registry ----------------------------------------------------
# The discrete-time Stein inequality A Q Aᵀ − Q ≺ 0, as [[−Q, A Q], [Q Aᵀ, −Q]] ≺ 0 (Schur
# complement, Q ≻ 0): one builder, one core and one tail, and no change anywhere else for
# the batched enclosure, the conic assembly and the solve to handle it.


def _stein(ops, Q, d, *, Pi=None, g=None):
    AQ = ops.mm(ops.const(d.A), Q)
    return ops.block([[-Q, AQ], [AQ.T, -Q]])


def _stein_core(arith):
    return arith.product("A"), None, None, None


def _stein_tail(arith, AQ, X12, W, Dw, *, Pi=None, g=None, symmetric=False):
    minus_Q = arith.decision(-1.0)
    return arith.block([[minus_Q, AQ], [arith.T(AQ), minus_Q]])


STEIN = Family(
    name="stein_test",
    test_name="stein_test",
    theorem="Stein inequality (test only)",
    pdlf_theorem="",
    domain=("discrete",),
    lmi=_stein,
    solve_form=_stein,
    tail=_stein_tail,
    core=_stein_core,
    matrices=("A", "B"),
    gain_matrices=("B",),
    trace_scale=1.0,
)


@pytest.mark.parametrize("seed", range(3))
def test_a_new_family_needs_no_change_to_the_batched_evaluations(seed):
    d, Q, _, _ = _random_case(seed)
    F = np.asarray(STEIN.lmi(NUMPY, Q, d), dtype=float)
    enc = enclose_lmis(STEIN, Q, term_intervals([[(0, 0), (0, 0)]], {(0, 0): d}))
    np.testing.assert_allclose(enc.mid[0], 2 * F, rtol=1e-12, atol=1e-12)
    assert np.all(np.abs(2 * F - enc.mid[0]) <= enc.rad[0] + 1e-12 * np.abs(F).max())


def test_a_new_discrete_time_family_is_solved_and_verified_as_registered_ones_are():
    from lpvtool.lmi.conic.problem import LmiProblem
    from lpvtool.lmi.conic.solve import SolverOptions, solve_lmi

    A = np.array([[0.5, 0.4], [0.0, -0.7]])  # Schur stable; not Hurwitz
    d = LoopData(A, np.zeros((2, 1)), np.zeros((1, 2)), np.zeros((1, 1)))
    enclosure = {(0, 0): LoopData(*(IV_OPS.const(x) for x in (d.A, d.Bw, d.C, d.Dw)))}
    for formulation in ("direct", "picos"):
        res = solve_lmi(
            LmiProblem(STEIN, (((0, 0),),), {(0, 0): d}, enclosure),
            options=SolverOptions(formulation=formulation),
        )
        assert res.status == "certified", res.message
        assert res.Q is not None
        assert np.max(np.linalg.eigvalsh(A @ res.Q @ A.T - res.Q)) < 0


def test_a_family_without_its_own_proof_never_settles_infeasible():
    """Stein has no infeasibility proof and settles through nothing: an unstable plant
    is inconclusive, not "infeasible" on the solver's word."""
    from lpvtool.lmi.conic.problem import LmiProblem
    from lpvtool.lmi.conic.settle import solve_settled
    from lpvtool.lmi.conic.solve import SolverOptions

    A = np.array([[1.5, 0.0], [0.0, 0.2]])  # an eigenvalue outside the unit circle
    d = LoopData(A, np.zeros((2, 1)), np.zeros((1, 2)), np.zeros((1, 1)))
    res = solve_settled(LmiProblem(STEIN, (((0, 0),),), {(0, 0): d}), options=SolverOptions())
    assert res.status != "infeasible" and res.status != "certified", res.message


def test_the_continuous_time_proofs_are_refused_to_a_discrete_time_family():
    with pytest.raises(ValueError, match="continuous-time"):
        dataclasses.replace(STEIN, wants_duals=True)


def test_the_pdlf_tests_refuse_a_family_without_a_parameter_dependent_form():
    from lpvtool.lmi.pdlf.solve import solve_pdlf

    with pytest.raises(ValueError, match="no parameter-dependent"):
        solve_pdlf(None, None, None, family=STEIN)  # type: ignore[arg-type]
