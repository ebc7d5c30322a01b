r"""Clarabel's conic data for the LMIs of :mod:`lpvtool.lmi.conic.solve`, assembled with numpy.

The problems of :func:`lpvtool.lmi.conic.solve.solve_lmi` (Lemma 3.1 eq. 11, Theorem 3.2
eqs. 22–23, via the builders of :mod:`lpvtool.lmi.families`) are, for every LMI l
and the decision vector x = (svec Q, y) with y = t (the margin) or y = γ,

.. math::  F_l(x) = F_{l,0} + \sum_k x_k F_{l,k} \preceq -\eta I,

with η = t for the margin problems and η = 10⁻⁷ for γ_min.  Clarabel solves
min qᵀx s.t. b − Ax ∈ 𝒦; a PSD cone of order k holds svec(M) (the upper triangle
column by column, off-diagonals × √2, so ⟨svec X, svec Y⟩ = tr XY).  The slack of
LMI l is svec(−F_l(x) − ηI), so its rows of A are the svec(F_{l,k}) and b holds
−svec(F_{l,0}).  The F_{l,k} are the images of the svec basis
E_k = (e_i e_jᵀ + e_j e_iᵀ)/√2 (E_k = e_i e_iᵀ on the diagonal) under the affine
maps of :mod:`lpvtool.lmi.families`, computed for every LMI and basis matrix at once
with ``einsum``: A E_k + E_k Aᵀ, E_k Cᵀ and C E_k.

γ_min is solved by default in the **Schur complement of eq. (23)** (``schur=True``,
:func:`lpvtool.lmi.families.bounded_real_schur`): x = (svec P̃, γ²) with P̃ = Q̃⁻¹, and
LMIs of order n + n_w instead of n + n_w + n_z, with F_{l,0} = [S_C S_D]ᵀ[S_C S_D]/c.

Variables, constraints and their order are those of the PICOS formulation
(:func:`lpvtool.lmi.conic.solve.picos_problem`), so both paths hand Clarabel the same
problem; tests compare the data with what PICOS's conversion produces
(:mod:`lpvtool.lmi.conic.clarabel`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.sparse

from lpvtool.lmi.conic.cones import (
    CERTIFICATE_STATUSES,
    CLARABEL_CLAIMS,
    svec_basis,
    svec_batch,
    svec_rows,
)
from lpvtool.lmi.families import Family, LoopData, delta_congruence
from lpvtool.numerics.arrays import quiet_float

__all__ = [
    "ConicProblem",
    "ConicSolution",
    "assemble",
]


@dataclass(frozen=True)
class ConicProblem:
    """Clarabel's data (P = 0) and how to read x and z back.

    x = (svec Q̃, y); ``extra`` names y: ``"t"`` (maximised margin) or ``"g"`` (the
    minimised γ; in the Schur complement of eq. 23 it is γ², with x = (svec P̃, γ²), the Schur
    complement of eq. 23).  ``lmi_order`` is the order of every LMI cone, the first
    ``n_lmis`` cones of ``cones``.
    """

    P: scipy.sparse.csc_matrix
    q: np.ndarray
    A: scipy.sparse.csc_matrix
    b: np.ndarray
    cones: tuple[tuple[str, int], ...]
    n: int
    extra: Literal["t", "g"]
    n_lmis: int
    lmi_order: int

    def clarabel_cones(self) -> list[Any]:
        """The cones as Clarabel objects."""
        import clarabel

        make = {
            "psd": clarabel.PSDTriangleConeT,
            "nonneg": clarabel.NonnegativeConeT,
            "zero": clarabel.ZeroConeT,
        }
        return [make[kind](size) for kind, size in self.cones]

    def solve(self, settings: Any | None = None) -> ConicSolution:
        """Solve with Clarabel (default settings unless given)."""
        import clarabel

        if settings is None:
            settings = clarabel.DefaultSettings()
            settings.verbose = False
        solver = clarabel.DefaultSolver(
            self.P, self.q, self.A, self.b, self.clarabel_cones(), settings
        )
        result = solver.solve()
        return ConicSolution(
            self,
            str(result.status),
            np.asarray(result.x, dtype=np.float64),
            np.asarray(result.z, dtype=np.float64),
            float(result.obj_val),
            int(result.iterations),
            float(result.solve_time),
        )


@dataclass(frozen=True)
class ConicSolution:
    """Clarabel's answer, mapped back: Q̃, y and the LMI duals."""

    problem: ConicProblem
    status: str
    x: np.ndarray
    z: np.ndarray
    obj_val: float
    iterations: int
    solve_time: float

    @property
    def meaningful(self) -> bool:
        """x, z are points, not an infeasibility certificate."""
        return self.status not in CERTIFICATE_STATUSES

    @property
    def claims(self) -> tuple[str, str, str]:
        """(primal, dual, problem) claims in PICOS's words."""
        return CLARABEL_CLAIMS.get(self.status, ("unknown", "unknown", "unknown"))

    def claimed_status(self, *, duals: bool) -> str:
        """The status PICOS would claim for this answer (``Solution.claimedStatus``)."""
        primal, dual, _ = self.claims
        has_x = self.meaningful and bool(np.all(np.isfinite(self.x)))
        has_z = duals and self.meaningful and bool(np.all(np.isfinite(self.z)))
        if has_x and has_z:
            return primal if primal == dual else f"primal {primal} and dual {dual}"
        if has_x:
            return primal
        if has_z:
            return dual
        return "empty"

    @property
    def value(self) -> float | None:
        """The objective in the problem's own sense (t maximised, γ minimised)."""
        if not self.meaningful or not math.isfinite(self.obj_val):
            return None
        return -self.obj_val if self.problem.extra == "t" else self.obj_val

    def Q(self) -> np.ndarray | None:  # noqa: N802 - the paper's symbol
        """Q̃ = smat(x[:m]), or None when Clarabel returned no point."""
        if not self.meaningful or not np.all(np.isfinite(self.x)):
            return None
        n = self.problem.n
        rows, cols, scale = svec_rows(n)
        v = self.x[: rows.size] / scale
        Q = np.zeros((n, n))
        Q[rows, cols] = v
        Q[cols, rows] = v
        return Q

    @property
    def y(self) -> float | None:
        """The extra variable: t or γ."""
        if not self.meaningful or not np.all(np.isfinite(self.x)):
            return None
        return float(self.x[-1])

    def lmi_duals(self) -> np.ndarray | None:
        """Z_l = smat(z_l) of every LMI cone (l, k, k), the multipliers of ⟨Z, −F − ηI⟩."""
        if not self.meaningful or not np.all(np.isfinite(self.z)):
            return None
        k, L = self.problem.lmi_order, self.problem.n_lmis
        rows, cols, scale = svec_rows(k)
        s = rows.size
        z = self.z[: L * s].reshape(L, s) / scale
        Z = np.zeros((L, k, k))
        Z[:, rows, cols] = z
        Z[:, cols, rows] = z
        return Z


class _CoefficientArith:
    """The :class:`~lpvtool.lmi.families.Arith` of one coefficient of the solved form.

    F_Q (batch (L, m), one per svec basis matrix E_k) holds the Q-linear blocks, F_0 the
    constant ones (the data, Π and, at a fixed γ, the γ blocks), F_y the coefficient of γ.
    """

    def __init__(
        self,
        part: Literal["Q", "0", "y"],
        d: LoopData,
        E: np.ndarray,
        cnt: np.ndarray,
        *,
        eye: bool,
    ) -> None:
        self.part, self.d, self.E, self.cnt, self.eye = part, d, E, cnt, eye
        L = np.shape(d.A)[0]
        self.prefix: tuple[int, ...] = (L, E.shape[0]) if part == "Q" else (L,)

    def _field(self, name: str) -> np.ndarray:
        return np.asarray(getattr(self.d, name), dtype=np.float64)

    def T(self, x: np.ndarray) -> np.ndarray:  # noqa: N802 - numpy's name
        return np.swapaxes(x, -1, -2)

    def block(self, rows: list[list[np.ndarray]]) -> np.ndarray:
        return np.block(rows)

    def weighted(self, X11: np.ndarray, Pi: np.ndarray) -> np.ndarray:
        return self.cnt * np.asarray(Pi)[None] if self.part == "0" else X11

    def eye_block(self, size: int, weight: float | None) -> np.ndarray:
        out = np.zeros((*self.prefix, size, size))
        if self.eye:
            idx = np.arange(size)
            out[..., idx, idx] = -self.cnt[:, :, 0] * float(1.0 if weight is None else weight)
        return out

    def data(self, name: str) -> np.ndarray:
        M = self._field(name)
        return M if self.part == "0" else np.zeros((*self.prefix, *M.shape[1:]))

    def product(self, name: str) -> np.ndarray:
        M = self._field(name)
        if self.part == "Q":
            return np.einsum("lij,kjm->lkim", M, self.E)
        return np.zeros((*self.prefix, M.shape[1], self.E.shape[-1]))

    def sym(self, X: np.ndarray) -> np.ndarray:
        return X + np.swapaxes(X, -1, -2)

    def decision(self, weight: float) -> np.ndarray:
        n = self.E.shape[-1]
        if self.part != "Q":
            return np.zeros((*self.prefix, n, n))
        return (weight * self.cnt[:, :, :, None]) * self.E[None]

    def zeros(self, rows: int, cols: int) -> np.ndarray:
        return np.zeros((*self.prefix, rows, cols))


@quiet_float
def _lmi_coefficients(
    family: Family,
    schur: bool,
    d: LoopData,
    count: np.ndarray,
    *,
    Pi: np.ndarray | None,
    gamma: float | None,
    minimise_gamma: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F_Q (L, m, k, k), F_y (L, k, k), F_0 (L, k, k)) of the solved form.

    A family with γ is solved in its form linear in γ (``Family.solve_form``,
    :func:`lpvtool.lmi.families.bounded_real_symmetric`); each coefficient is the
    family's matrix (``Family.batched``) in the arithmetic of that coefficient.  F_y is
    the coefficient of y: the margin's identity is added by the caller.
    """
    E = svec_basis(np.shape(d.A)[-1])
    if schur:
        if family.schur_coefficients is None:
            raise ValueError(f"{family!r} has no Schur-complement form")
        return family.schur_coefficients(d, count, E)
    cnt = count.astype(np.float64)[:, None, None]
    g_fixed = 1.0 if minimise_gamma or gamma is None else float(gamma)
    kw: dict[str, Any] = dict(Pi=Pi, symmetric=True)
    FQ = family.batched(_CoefficientArith("Q", d, E, cnt, eye=False), g=1.0, **kw)
    Fy = family.batched(_CoefficientArith("y", d, E, cnt, eye=minimise_gamma), g=1.0, **kw)
    F0 = family.batched(_CoefficientArith("0", d, E, cnt, eye=not minimise_gamma), g=g_fixed, **kw)
    return FQ, Fy, F0


def _delta_form(
    family: Family,
    FQ: np.ndarray,
    Fy: np.ndarray,
    F0: np.ndarray,
    n: int,
    sample_time: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The coefficients of S F Sᵀ in (Q_δ, y), Q̃ = Ts Q_δ: an exact congruence (δ-BRL)."""
    if not family.delta_form:
        raise ValueError(f"{family!r} has no δ-operator form")
    S = delta_congruence(n, FQ.shape[-1], sample_time)

    def cong(F: np.ndarray) -> np.ndarray:
        return np.asarray(S @ F @ S.T)

    return float(sample_time) * cong(FQ), cong(Fy), cong(F0)


def assemble(
    family: Family,
    d: LoopData,
    count: np.ndarray,
    *,
    schur: bool = False,
    Pi: np.ndarray | None = None,
    gamma: float | None = None,
    minimise_gamma: bool = False,
    margin: float = 1e-7,
    trace_bound: float | None = None,
    delta_sample_time: float | None = None,
) -> ConicProblem:
    """Conic data of Σ F(Q̃; d_l) ⪯ −ηI for all L LMIs, Q̃ ⪰ ηI, and the objective.

    Parameters
    ----------
    family
        The registered family (eq. 11, eq. 22, or eq. 23 in the form linear in γ).
    d
        Stacked (scaled) data summed over each LMI's pairs: A (L, n, n), Bw (L, n, nw),
        C (L, nz, n), Dw (L, nz, nw).
    count
        Pairs per LMI (the constant blocks Π, −γ I are counted that often).
    schur
        Solve the family's Schur complement in P = Q⁻¹ instead (eq. 23: linear in γ²;
        γ² is always minimised).
    Pi, gamma, minimise_gamma
        Π̃ for a family with Π; γ (fixed) or ``minimise_gamma`` for a family with γ.
    margin
        η of the γ_min problem; the other problems maximise η = t.
    trace_bound
        tr Q̃ ≤ this bound (the normalisation of the Lyapunov and LQ tests), or None.
    delta_sample_time
        Ts: every LMI is the δ-operator congruence S F Sᵀ of the family's F, and the
        variable is Q_δ = Q̃/Ts (:func:`lpvtool.lmi.families.delta_congruence`; a family
        with ``delta_form`` only), so x = (svec Q_δ, y).  None: F as it is.
    """
    minimise_gamma = minimise_gamma or schur
    FQ, Fy, F0 = _lmi_coefficients(
        family, schur, d, count, Pi=Pi, gamma=gamma, minimise_gamma=minimise_gamma
    )
    if delta_sample_time is not None:
        FQ, Fy, F0 = _delta_form(family, FQ, Fy, F0, np.shape(d.A)[-1], delta_sample_time)
    L, m, k, _ = FQ.shape
    n = d.A.shape[-1]
    eye_k = svec_batch(np.eye(k))
    eye_n = svec_batch(np.eye(n))
    sq = svec_batch(FQ)  # (L, m, s)
    s = sq.shape[-1]
    lmi_cols = np.concatenate([np.swapaxes(sq, 1, 2), np.zeros((L, s, 1))], axis=2)
    b_lmi = -svec_batch(F0)
    extra: Literal["t", "g"] = "g" if minimise_gamma else "t"
    if minimise_gamma:
        lmi_cols[:, :, m] = svec_batch(Fy)
        b_lmi = b_lmi - margin * eye_k[None]
    else:
        lmi_cols[:, :, m] = eye_k[None]  # + t I
    # Q̃ ⪰ ηI: s = svec(Q̃) − η svec(I)
    q_rows = np.concatenate([-np.eye(m), np.zeros((m, 1))], axis=1)
    if minimise_gamma:
        b_q = -margin * eye_n
    else:
        q_rows[:, m] = eye_n
        b_q = np.zeros(m)
    blocks = [lmi_cols.reshape(L * s, m + 1), q_rows]
    bs = [b_lmi.reshape(L * s), b_q]
    cones: list[tuple[str, int]] = [("psd", k)] * L + [("psd", n)]
    if trace_bound is not None and not minimise_gamma:
        blocks.append(np.concatenate([eye_n, [0.0]])[None])
        bs.append(np.array([float(trace_bound)]))
        cones.append(("nonneg", 1))
    A = scipy.sparse.csc_matrix(np.concatenate(blocks, axis=0))
    A.eliminate_zeros()
    q = np.zeros(m + 1)
    q[m] = 1.0 if minimise_gamma else -1.0
    P = scipy.sparse.csc_matrix((m + 1, m + 1))
    return ConicProblem(P, q, A, np.concatenate(bs), tuple(cones), n, extra, L, k)
