"""γ_min in the Schur complement of eq. (23): the same LMIs, the same optimum, verified on (23).

See docs/theory.md, "γ_min in the Schur complement of eq. (23)", for the equivalence.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np
import pytest
from conic_helpers import assert_same_conic_data, random_sizes
from hypothesis import given, settings
from hypothesis import strategies as st

from lpvtool.lmi import LoopData, SolverOptions, solve_lmi
from lpvtool.lmi.conic.assemble import assemble
from lpvtool.lmi.conic.clarabel import ClarabelSolver
from lpvtool.lmi.conic.direct import stack_terms
from lpvtool.lmi.conic.problem import ScaledProblem
from lpvtool.lmi.conic.solve import picos_problem, sqrt_up, summed_term
from lpvtool.lmi.families import BRL, NUMPY, bounded_real, bounded_real_schur


def _loops(rng, n, nw, nz, widths, *, stable=True):
    data, terms, k = {}, [], 0
    A0 = rng.normal(size=(n, n)) * 0.3 - 2.0 * np.eye(n)
    for w in widths:
        term = []
        for _ in range(w):
            A = A0 + 0.2 * rng.normal(size=(n, n)) if stable else rng.normal(size=(n, n))
            data[(k, k)] = LoopData(
                A, rng.normal(size=(n, nw)), rng.normal(size=(nz, n)), rng.normal(size=(nz, nw))
            )
            term.append((k, k))
            k += 1
        terms.append(tuple(term))
    return terms, data


def _picos_data(terms, data) -> dict[str, Any]:
    captured: dict[str, Any] = {}

    class Capture(ClarabelSolver):
        def _import_problem(self) -> None:
            super()._import_problem()
            captured.update(self.int)

    sp = ScaledProblem(BRL, tuple(map(tuple, terms)), data, None, None, True, schur=True)
    problem, *_ = picos_problem(sp)
    problem.solve(ad_hoc_solver=Capture, primals=None, duals=None, verbosity=0)  # type: ignore[attr-defined]
    return captured


@pytest.mark.parametrize("seed", range(4))
def test_schur_assembly_matches_the_picos_formulation(seed):
    rng = np.random.default_rng(seed)
    n, nw, nz, widths = random_sizes(rng)
    terms, data = _loops(rng, n, nw, nz, widths)
    ref = _picos_data(terms, data)
    stack, count = stack_terms(terms, data)
    mine = assemble(BRL, stack, count, schur=True, minimise_gamma=True)
    assert_same_conic_data(mine, ref)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("formulation", ["direct", "picos"])
def test_schur_and_symmetric_forms_give_the_same_certified_gamma_min(seed, formulation):
    rng = np.random.default_rng(100 + seed)
    n, nw, nz, widths = random_sizes(rng)
    terms, data = _loops(rng, n, nw, nz, widths)
    schur = solve_lmi(
        "brl", terms, data, minimise_gamma=True, options=SolverOptions(formulation=formulation)
    )
    symmetric = solve_lmi(
        "brl",
        terms,
        data,
        minimise_gamma=True,
        options=SolverOptions(formulation=formulation, gamma_form="symmetric"),
    )
    assert schur.status == symmetric.status == "certified"
    assert schur.gamma == pytest.approx(symmetric.gamma, rel=1e-4)
    # the certificate is one of (23) itself: re-check Q = P⁻¹ in plain float64
    for term in terms:
        F = sum(bounded_real(NUMPY, schur.Q, data[p], g=schur.gamma**2) for p in term)
        assert np.linalg.eigvalsh(F)[-1] < 0


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(1, 3), st.integers(1, 4))
def test_schur_complement_holds_exactly_when_eq_23_does(seed, width, n):
    """Per LMI: Σ (23)(Q; d_p) ≺ 0 ⇔ bounded_real_schur(Q⁻¹; Σ d_p, c) ≺ 0 (off the boundary)."""
    rng = np.random.default_rng(seed)
    nw, nz = int(rng.integers(1, 3)), int(rng.integers(1, 3))
    terms, data = _loops(rng, n, nw, nz, [width], stable=bool(rng.integers(0, 2)))
    M = rng.normal(size=(n, n))
    Q = M @ M.T + 0.1 * np.eye(n)
    g = float(rng.uniform(0.1, 20.0))
    full = sum(bounded_real(NUMPY, Q, data[p], g=g) for p in terms[0])
    schur = bounded_real_schur(
        NUMPY, np.linalg.inv(Q), summed_term(terms[0], data), g=g, count=width
    )
    a, b = np.linalg.eigvalsh(full)[-1], np.linalg.eigvalsh(schur)[-1]
    if min(abs(a), abs(b)) > 1e-6 * (1 + np.abs(full).max() + np.abs(schur).max()):
        assert (a < 0) == (b < 0)


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=1e-300, max_value=1e300, allow_nan=False, allow_infinity=False))
def test_sqrt_up_rounds_outwards(g):
    r = sqrt_up(g)
    assert Fraction(r) ** 2 >= Fraction(g)
    assert r <= np.nextafter(np.sqrt(g), np.inf)
