"""The direct numpy assembly of Clarabel's data against PICOS's own conversion.

PICOS builds the same problems from the readable builders of lpvtool.lmi.families;
lpvtool.lmi.conic.clarabel converts them into (P, q, A, b, cones). The direct
assembler must hand Clarabel the same data, on random plants and on every shipped spec.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cvxopt
import numpy as np
import picos
import pytest
from conic_helpers import assert_same_conic_data, random_sizes
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from picos.expressions.vectorizations import SymmetricVectorization

from lpvtool.design import design_at_vertices
from lpvtool.lmi.conic.assemble import assemble
from lpvtool.lmi.conic.clarabel import ClarabelSolver
from lpvtool.lmi.conic.cones import smat, svec, svec_basis, svec_rows
from lpvtool.lmi.conic.scaling import choose_scaling
from lpvtool.lmi.data import closed_loop_data
from lpvtool.lmi.families import BRL, PICOS, LoopData, bounded_real_symmetric, get
from lpvtool.lmi.relaxations.bernstein import bernstein_data
from lpvtool.lmi.relaxations.conditions import choose_conditions
from lpvtool.plant.model import build_model
from lpvtool.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
SPECS = sorted((ROOT / "specs").glob("*.yaml"))


def picos_conic_data(
    kind: str,
    terms: list[list[LoopData]],
    *,
    Pi: np.ndarray | None = None,
    gamma: float | None = None,
    minimise_gamma: bool = False,
) -> dict[str, Any]:
    """The problem of lpvtool.lmi.conic.solve written with PICOS, converted by ClarabelSolver."""
    captured: dict[str, Any] = {}

    class Capture(ClarabelSolver):
        def _import_problem(self) -> None:
            super()._import_problem()
            captured.update(self.int)

    n = terms[0][0].A.shape[0]
    problem = picos.Problem()
    Q = picos.SymmetricVariable("Q", n)
    y = picos.RealVariable("g" if minimise_gamma else "t")
    builder = get(kind).solve_form
    g = y if minimise_gamma else gamma
    for term in terms:
        F = None
        for d in term:
            Fp = builder(PICOS, Q, d, Pi=Pi, g=g)
            F = Fp if F is None else F + Fp
        assert F is not None
        eye = picos.Constant(np.eye(F.shape[0]))
        problem.add_constraint(F << (-1e-7 * eye if minimise_gamma else -y * eye))
    problem.add_constraint(Q >> (1e-7 if minimise_gamma else y) * picos.Constant(np.eye(n)))
    if kind == "lyapunov":
        problem.add_constraint(picos.trace(Q) <= n)
    elif kind == "lq":
        problem.add_constraint(picos.trace(Q) <= 1e6 * n)
    problem.set_objective("min" if minimise_gamma else "max", y)
    problem.solve(ad_hoc_solver=Capture, primals=None, duals=None, verbosity=0)
    return captured


def summed(terms: list[list[LoopData]]) -> tuple[LoopData, np.ndarray]:
    """The stacked data the assembler takes: Σ over each term's pairs, and the counts."""
    fields = [
        np.stack([sum(getattr(d, f) for d in term) for term in terms])
        for f in ("A", "Bw", "C", "Dw")
    ]
    return LoopData(*fields), np.array([len(t) for t in terms])


def assert_same_data(kind: str, terms: list[list[LoopData]], **kw: Any) -> None:
    ref = picos_conic_data(kind, terms, **kw)
    stack, count = summed(terms)
    bound = {"lyapunov": stack.A.shape[1], "lq": 1e6 * stack.A.shape[1]}.get(kind)
    mine = assemble(get(kind), stack, count, trace_bound=bound, **kw)
    assert_same_conic_data(mine, ref)


def random_terms(rng: np.random.Generator, n: int, nw: int, nz: int, widths: list[int]):
    def loop() -> LoopData:
        return LoopData(
            rng.normal(size=(n, n)) - 2 * np.eye(n),
            rng.normal(size=(n, nw)),
            rng.normal(size=(nz, n)),
            rng.normal(size=(nz, nw)),
        )

    return [[loop() for _ in range(w)] for w in widths]


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize(
    ("kind", "kw"),
    [
        ("lyapunov", {}),
        ("lq", {"Pi": "pi"}),
        ("brl", {"minimise_gamma": True}),
        ("brl", {"gamma": 2.5}),
    ],
)
def test_assembler_matches_picos_on_random_plants(seed, kind, kw):
    rng = np.random.default_rng(seed)
    n, nw, nz, widths = random_sizes(rng)
    terms = random_terms(rng, n, nw, nz, widths)
    if kw.get("Pi") == "pi":
        M = rng.normal(size=(n, n))
        kw = {"Pi": M @ M.T + np.eye(n)}
    assert_same_data(kind, terms, **kw)


def shipped_spec_loops():
    """(path, model, K, qs, l2, Bernstein data) of every shipped spec with vertex gains.

    qs and l2 are the conditions check chooses for closed_loop_qs (A, B) and l2_gain (all
    six matrices); the Bernstein data are (data, enclosure) of the coefficients, per
    coordinates. A synthesis spec's gains come from an SDP: tests/unit/test_synth.py.
    """
    for path in SPECS:
        spec = load_spec(path)
        if spec.design.method == "synthesis":
            continue
        model = build_model(spec)
        if not model.domain.is_continuous:
            continue  # the peer formulations below are the continuous families' (eq. 11, 22, 23)
        K = design_at_vertices(model, spec.design).K
        qs = choose_conditions(model, K, matrices=("A", "B"), gain_matrices=("B",))
        l2 = choose_conditions(
            model, K, matrices=("A", "B", "C", "D", "Bw", "Dw"), gain_matrices=("B", "D")
        )
        bern = bernstein_data(model, K, [qs, l2])  # the coefficients' own data
        yield path, model, K, qs, l2, bern


def spec_problems():
    for path, model, K, qs, l2, bern in shipped_spec_loops():
        data = closed_loop_data(model, K)
        for label, choice in (("qs", qs), ("l2", l2)):
            if not choice.terms:
                continue
            own = bern[choice.coordinates.matrices][0] if choice.kind == "bernstein" else data
            used = sorted({p for t in choice.terms for p in t})
            scaling = choose_scaling(own[p] for p in used)
            terms = [[scaling.data(own[p]) for p in t] for t in choice.terms]
            yield pytest.param(label, terms, id=f"{path.stem}-{label}")


@pytest.mark.parametrize(("label", "terms"), list(spec_problems()))
def test_assembler_matches_picos_on_shipped_specs(label, terms):
    if label == "qs":
        assert_same_data("lyapunov", terms)
        n = terms[0][0].A.shape[0]
        assert_same_data("lq", terms, Pi=np.eye(n) / 3)
    else:
        assert_same_data("brl", terms, minimise_gamma=True)
        assert_same_data("brl", terms, gamma=3.0)


def test_the_direct_solve_gives_picos_optimum():
    rng = np.random.default_rng(7)
    terms = random_terms(rng, 3, 1, 2, [1, 1, 2])
    stack, count = summed(terms)
    sol = assemble(BRL, stack, count, minimise_gamma=True).solve()
    problem = picos.Problem()
    Q = picos.SymmetricVariable("Q", 3)
    g = picos.RealVariable("g")
    for term in terms:
        F = sum(bounded_real_symmetric(PICOS, Q, d, g=g) for d in term)
        problem.add_constraint(F << -1e-7 * picos.Constant(np.eye(6)))
    problem.add_constraint(Q >> 1e-7 * picos.Constant(np.eye(3)))
    problem.set_objective("min", g)
    problem.solve(ad_hoc_solver=ClarabelSolver, verbosity=0)
    assert sol.status == "Solved"
    assert sol.value == pytest.approx(float(problem.value), rel=1e-9)
    # Q at the γ optimum is accurate to about √(solver tolerance) only (module docstring
    # of clarabel_solver), so it is compared loosely.
    np.testing.assert_allclose(sol.Q(), np.array(Q.value), rtol=1e-2, atol=1e-3)


# -- svec, both directions, against PICOS's own symmetric vectorisation --------------


def symmetric(n: int):
    el = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
    return arrays(np.float64, (n, n), elements=el).map(lambda m: (m + m.T) / 2)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 7).flatmap(symmetric))
def test_svec_matches_picos_vectorisation(M):
    n = M.shape[0]
    vec = SymmetricVectorization((n, n))
    theirs = np.array(vec.vectorize(cvxopt.matrix(M))).ravel()
    rows, cols, scale = svec_rows(n)
    np.testing.assert_allclose(scale * M[rows, cols], theirs, rtol=1e-15, atol=1e-12)
    np.testing.assert_allclose(svec(M), theirs, rtol=1e-15, atol=1e-12)
    back = np.array(vec.devectorize(cvxopt.matrix(theirs)))
    np.testing.assert_allclose(smat(theirs), back, rtol=1e-15, atol=1e-12)
    E = svec_basis(n)
    np.testing.assert_allclose(np.einsum("k,kij->ij", theirs, E), M, rtol=1e-13, atol=1e-10)


@pytest.mark.parametrize("n", range(1, 6))
def test_svec_basis_is_orthonormal_and_maps_to_unit_vectors(n):
    E = svec_basis(n)
    gram = np.einsum("aij,bij->ab", E, E)
    np.testing.assert_allclose(gram, np.eye(E.shape[0]), atol=1e-15)
    for k in range(E.shape[0]):
        np.testing.assert_allclose(svec(E[k]), np.eye(E.shape[0])[k], atol=1e-15)


def spec_lmi_cases():
    from lpvtool.lmi.data import closed_loop_enclosures

    for path, model, K, qs, l2, bern in shipped_spec_loops():
        enclosure = closed_loop_enclosures(model, K)
        data = closed_loop_data(model, K)
        n = len(model.states)
        for family, choice, kw in (
            ("lyapunov", qs, {}),
            ("lq", qs, {"Pi": np.eye(n)}),
            ("brl", l2, {"minimise_gamma": True}),
            ("brl", l2, {"gamma": 5.0}),
        ):
            own, own_enclosure = data, enclosure
            if choice.kind == "bernstein":
                own, own_enclosure = bern[choice.coordinates.matrices]
            if choice.terms:
                yield pytest.param(
                    family, choice.terms, own, own_enclosure, kw, id=f"{path.stem}-{family}-{kw}"
                )


@pytest.mark.parametrize(("family", "terms", "data", "enclosure", "kw"), list(spec_lmi_cases()))
def test_direct_and_picos_paths_give_the_same_verdict_and_optimum(
    family, terms, data, enclosure, kw
):
    from lpvtool.lmi.conic.solve import SolverOptions, solve_lmi

    results = [
        solve_lmi(
            family,
            terms,
            data,
            options=SolverOptions(formulation=formulation),
            enclosure=enclosure,
            **kw,
        )
        for formulation in ("direct", "picos")
    ]
    direct, via_picos = results
    assert direct.status == via_picos.status
    assert direct.claim.status == via_picos.claim.status
    assert direct.claim.vendor_status == via_picos.claim.vendor_status
    if via_picos.gamma is not None:
        assert direct.gamma == pytest.approx(via_picos.gamma, rel=1e-6)
    if via_picos.margin is not None:
        assert direct.margin == pytest.approx(via_picos.margin, rel=1e-5, abs=1e-9)
