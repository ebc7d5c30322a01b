"""The central point: Lemma 3.1 eq. (12), Theorem 3.2 eqs. (24)–(25), in either time domain.

The paper's results at the centre θ_c of the box, each under the hypotheses it states (B,
D θ-free, the plant multi-affine), so that A_cl(θ_c) = A_s / 2^q with A_s = Σ A_cl,i:

- eq. (12): A_s is Hurwitz (continuous time); in discrete time the frozen centre
  A_s / 2^q must be Schur stable (spectral radius < 1) — the scale matters there;
- eq. (24): the LQ criterion at the centre; in continuous time (22) for (A_s, 2^q Π),
  which is 2^q times (22) for (A_s / 2^q, Π); in discrete time the discrete LQ
  criterion for (A_s / 2^q, Π) (:mod:`lpvtool.lmi.families.discrete`);
- eq. (25): the L2 test at the centre, 2^q times eq. (23) for (A_s/2^q, B, C_s/2^q, D);
  in discrete time the discrete bounded-real lemma for the same data.

They concern θ frozen at the centre only.  The family of each comes from the registry
by the model's time domain (:func:`lpvtool.lmi.families.checked`).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial

import numpy as np

from lpvtool.analysis.results import CentralPoint, CheckOptions, TestResult, TestStatus
from lpvtool.design import VertexGains
from lpvtool.lmi.conic.settle import solve_settled
from lpvtool.lmi.data import ALL_MATRICES, closed_loop_enclosures
from lpvtool.lmi.families import LoopData, checked
from lpvtool.lmi.relaxations.conditions import Hypothesis
from lpvtool.plant.model import LPVModel, common_coordinates

__all__ = ["central_point"]


def _total(arrays: Sequence[np.ndarray]) -> np.ndarray:
    """Σ of same-shaped arrays (float or interval object arrays)."""
    return np.sum(np.stack(list(arrays)), axis=0)


def central_point(
    model: LPVModel, gains: VertexGains, options: CheckOptions, Pi: np.ndarray
) -> TestResult:
    """Lemma 3.1 eq. (12), Theorem 3.2 eqs. (24)–(25) at the central point."""
    stab, lq_family, l2_family = checked(model.domain)
    continuous = stab.time_scalable
    N = model.polytope.n_vertices
    K = gains.K
    mats = {n: model.at_vertices(n) for n in ALL_MATRICES}
    b_free = not model.depends_on_theta("B")
    d_free = not model.depends_on_theta("D")
    coords_a = common_coordinates(model, ("A",))
    coords_all = common_coordinates(model, ("C", "Bw", "Dw"))
    hyps = (
        Hypothesis("B does not depend on θ (Lemma 3.1, Theorem 3.2)", b_free),
        Hypothesis("D does not depend on θ (eq. 25)", d_free),
        Hypothesis("A is multi-affine, so A(θ_c) = (1/2^q) Σ A_i", coords_a.kind == "alpha"),
        Hypothesis("C, Bw, Dw are multi-affine (eq. 25)", coords_all.kind == "alpha"),
    )
    A_s = _total([mats["A"][i] - mats["B"][i] @ K[i] for i in range(N)])
    C_s = _total([mats["C"][i] - mats["D"][i] @ K[i] for i in range(N)])
    eig = np.linalg.eigvals(A_s)
    stable = stab.is_stable(A_s / N)
    eigenvalues = tuple(complex(e) for e in eig)
    theorem = "Lemma 3.1 eq. (12); Theorem 3.2 eqs. (24)–(25)"
    if not continuous:
        theorem = (
            f"the discrete-time analogue of {theorem}: A_s/2^q {stab.stable_text}, "
            f"{lq_family.theorem} and {l2_family.theorem} at the centre"
        )
    central_test = partial(
        TestResult,
        name="central_point",
        theorem=theorem,
        role="central",
        family=None,
        conditions="vertex",
        hypotheses=hyps,
    )
    if not (b_free and coords_a.kind == "alpha"):
        failed = "; ".join(h.statement for h in (hyps[0], hyps[2]) if not h.holds)
        return central_test(
            proof=False,
            status="not_applicable",
            message=f"the paper's central-point results need: {failed}",
            central=CentralPoint(np.asarray(A_s), eigenvalues, stable),
        )
    which = "A_s" if continuous else "A_s/2^q"
    parts = [f"{which} is {'' if stable else 'not '}{stab.stable_text} (eq. 12)"]
    enc = closed_loop_enclosures(model, K)  # widened by the model's remainder, if any
    encB, encD = model.enclose_at_vertices("B"), model.enclose_at_vertices("D")
    A_s_iv = _total([enc[(i, i)].A for i in range(N)])
    C_s_iv = _total([enc[(i, i)].C for i in range(N)])
    one = [((0, 0),)]
    # (22) is invariant under A → A/c, Π → Π/c in continuous time only.
    scale, Pi_c = (1, N * Pi) if continuous else (N, Pi)
    center_data = {(0, 0): LoopData(A_s / scale, mats["B"][0], C_s / scale, mats["D"][0])}
    center_enc = {(0, 0): LoopData(A_s_iv / scale, encB[0], C_s_iv / scale, encD[0])}
    lq = solve_settled(
        lq_family, one, center_data, Pi=Pi_c, options=options.solver, enclosure=center_enc
    )
    eq_24: dict[str, object] = {"status": lq.status, "message": lq.message}
    parts.append(f"eq. (24): {lq.status}")
    statuses: list[str] = ["certified" if stable else "infeasible", lq.status]
    if d_free and coords_all.kind == "alpha":
        # (25) is 2^q times eq. (23) for (A_s/2^q, B, C_s/2^q, D): same sign.
        center = {
            (0, 0): LoopData(
                A_s / N, np.mean(mats["Bw"], axis=0), C_s / N, np.mean(mats["Dw"], axis=0)
            )
        }
        Bw_iv = _total([enc[(i, i)].Bw for i in range(N)])
        Dw_iv = _total([enc[(i, i)].Dw for i in range(N)])
        center_iv = {(0, 0): LoopData(A_s_iv / N, Bw_iv / N, C_s_iv / N, Dw_iv / N)}
        l2 = solve_settled(
            l2_family,
            one,
            center,
            gamma=options.gamma,
            minimise_gamma=options.gamma is None,
            options=options.solver,
            enclosure=center_iv,
        )
        eq_25: dict[str, object] = {"status": l2.status, "gamma": l2.gamma, "message": l2.message}
        parts.append(f"eq. (25): {l2.status}" + (f", γ = {l2.gamma:.4g}" if l2.gamma else ""))
        statuses.append(l2.status)
    else:
        eq_25 = {"status": "not_applicable", "message": "needs D, C, Bw, Dw as stated"}
        parts.append("eq. (25): not applicable")
    status: TestStatus = "certified"
    if "inconclusive" in statuses:
        status = "inconclusive"
    elif "infeasible" in statuses:
        status = "conditions_infeasible"  # A_s not stable, or (24)/(25) infeasible
    return central_test(
        proof=True,
        status=status,
        message="; ".join(parts),
        n_lmis=1,
        lmi=lq,
        central=CentralPoint(np.asarray(A_s), eigenvalues, stable, eq_24, eq_25),
    )
