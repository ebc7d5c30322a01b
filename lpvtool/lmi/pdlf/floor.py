"""The floor of a rate-bounded (PDLF) test: its conditions at grid points × rate vertices.

The PDLF conditions of :mod:`lpvtool.lmi.pdlf.solve` — (LQ) A_clᵀP + P A_cl + Ṗ + Π ≺ 0
with P(θ) ⪯ β I, and (L2) the bounded-real lemma with P(θ) and Ṗ — hold, for a
certificate, at every θ of the box and every θ̇ of the rate box, with P(θ) ≻ 0.  Imposed
only at the points θ_m of the validation grid and the vertices of the rate box, with a
P(θ) of the same form (constant, affine or multi-affine in the rate-bounded parameters)
and the true closed loop there, and minimised, they give a floor: no P(θ) of that form
proves a smaller β or γ, since every certificate satisfies these LMIs (P_b ⪯ β I at the
vertices implies P(θ_m) ⪯ β I, a convex combination).  It is a necessary condition, the
solver's optimum of the non-strict LMIs, never a proof (issue 19, item 4).

The SDP, with P̂ = γ P for (L2) so that it is linear in (P̂, γ):

    [[A_mᵀP̂_m + P̂_m A_m + Ṗ̂_mr, P̂_m B_w,m, C_mᵀ], [·, −γ I, D_w,mᵀ], [·, ·, −γ I]] ⪯ 0,
    A_mᵀP_m + P_m A_m + Ṗ_mr + Π ⪯ 0,  0 ⪯ P_m ⪯ β I                             (LQ)

for every grid point m and rate vertex r, P_m = Σ_b w_b(θ_m) P_b and Ṗ_mr = Σ_b
(Σ_k ρ_rk ∂w_b/∂θ_k)(θ_m) P_b, with the multilinear weights of
:class:`lpvtool.lmi.pdlf.types.ParameterDependentP`.  It is solved on the data scaled by
:func:`lpvtool.lmi.conic.scaling.choose_scaling` (x = T x̃, t = c τ), as the PDLF test is.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lpvtool.lmi.conic.scaling import choose_scaling
from lpvtool.lmi.conic.solve import SolverOptions
from lpvtool.lmi.families import Family, LoopData
from lpvtool.lmi.pdlf.types import LyapunovForm, ParameterDependentP, RateBox
from lpvtool.plant.model import LPVModel

__all__ = ["FLOOR_NOTE", "pdlf_floor"]

#: What the floor is, in every report that shows it.
FLOOR_NOTE = (
    "PDLF floor: the same conditions with a P(θ) of the same form, at the validation "
    "grid's points × the rate box's vertices only, minimised; a necessary condition (no "
    "such P(θ) proves less), not a proof"
)


def _weights(
    model: LPVModel, depends: tuple[int, ...], theta: np.ndarray, rv: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """W (B, M) and the rate weights dw (R, B, M): P_m = Σ_b w_bm P_b, Ṗ_mr = Σ_b dw_rbm P_b."""
    nb = 2 ** len(depends)
    lo, hi = np.asarray(model.polytope.lower), np.asarray(model.polytope.upper)
    w = np.zeros((nb, len(theta)))
    dw = np.zeros((len(rv), nb, len(theta)))
    for b in range(nb):
        V = np.zeros((nb, 1, 1))
        V[b] = 1.0
        P = ParameterDependentP(model.parameter_names, lo, hi, depends, V, "multiaffine")
        w[b] = P.at(theta)[:, 0, 0]
        for r, rate in enumerate(rv):
            dw[r, b] = P.rate_term(theta, np.broadcast_to(rate, theta.shape))[:, 0, 0]
    return w, dw


def pdlf_floor(
    model: LPVModel,
    theta: np.ndarray,
    closed_loop: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    family: Family,
    rates: RateBox,
    *,
    form: LyapunovForm,
    Pi: np.ndarray | None = None,
    solver: SolverOptions | None = None,
) -> float | None:
    """The floor of a PDLF test (β for (LQ), γ for (L2)), see the module; None if none.

    ``theta`` (M, q) and ``closed_loop`` (A_cl, B_w, C_cl, D_w) at those points are what
    :func:`lpvtool.analysis.grid.grid_data` gives.  A stability test (S) has no value to
    bound: None.
    """
    import picos  # as the rate-bounded tests: PICOS only where they run

    from lpvtool.lmi.conic.clarabel import picos_solver_options

    if family.bound is None:
        return None
    solver = solver or SolverOptions()
    depends = () if form == "common" else rates.bounded
    if not depends:
        form = "common"
    rv = rates.vertices(depends)
    A, Bw, C, Dw = (np.asarray(x, dtype=float) for x in closed_loop)
    n = A.shape[1]
    data = [LoopData(A[m], Bw[m], C[m], Dw[m]) for m in range(len(theta))]
    scaling = choose_scaling(data, enabled=solver.scale)
    T, c = scaling.T, scaling.time_scale
    sd = [scaling.data(d) for d in data]
    w, dw = _weights(model, depends, theta, rv / c)
    nfree = 2 ** len(depends) if form == "multiaffine" else 1 + len(depends)
    X = [picos.SymmetricVariable(f"X{i}", n) for i in range(nfree)]
    if form == "multiaffine":
        Pb: list[Any] = list(X)
    else:
        Pb = [
            X[0] + sum((X[j + 1] for j in range(len(depends)) if (b >> j) & 1), 0 * X[0])
            for b in range(2 ** len(depends))
        ]
    g = picos.RealVariable("g")
    problem = picos.Problem()
    pi = 1.0
    if family.uses_Pi:
        P0 = T.T @ (np.eye(n) if Pi is None else Pi) @ T / c
        pi = float(np.linalg.norm(P0, 2)) or 1.0
        Pi_s = picos.Constant(P0 / pi)
        TtT = picos.Constant(T.T @ T)
    for m, d in enumerate(sd):
        Pm = sum((w[b, m] * Pb[b] for b in range(len(Pb))), 0 * Pb[0])
        problem.add_constraint(Pm >> 0)
        if family.uses_Pi:
            problem.add_constraint(Pm << g * TtT)
        Am = picos.Constant(d.A)
        for r in range(len(rv)):
            Pdot = sum((dw[r, b, m] * Pb[b] for b in range(len(Pb))), 0 * Pb[0])
            F11 = Am.T * Pm + Pm * Am + Pdot
            if family.uses_Pi:
                problem.add_constraint(F11 + Pi_s << 0)
                continue
            nw, nz = d.Bw.shape[1], d.C.shape[0]
            F = picos.block(
                [
                    [F11, Pm * picos.Constant(d.Bw), picos.Constant(d.C.T)],
                    [picos.Constant(d.Bw.T) * Pm, -g * np.eye(nw), picos.Constant(d.Dw.T)],
                    [picos.Constant(d.C), picos.Constant(d.Dw), -g * np.eye(nz)],
                ]
            )
            problem.add_constraint(0.5 * (F + F.T) << 0)
    problem.set_objective("min", g)
    extra = picos_solver_options(solver.solver)
    try:
        problem.solve(primals=None, duals=False, verbosity=0, **extra)
    except Exception:  # solver trouble: no floor, which claims nothing
        return None
    if g.value is None or not np.isfinite(float(g.value)) or float(g.value) <= 0:
        return None
    return float(g.value) * pi
