"""Verification of a returned certificate on the original, unscaled data.

With interval enclosures of the data (the normal path, from
:func:`lpvtool.lmi.data.closed_loop_enclosures`) every LMI matrix F(Q) is
enclosed rigorously, including the evaluation of the spec's expressions and
the subtraction A_i − B_i K_j (170-bit arb balls, for the pairs the conditions use);
with plain float data the data are taken as exact.  The LMI matrices are then
enclosed in float64 with outward rounding, for all LMIs at once
(:mod:`lpvtool.lmi.enclosure`, :mod:`lpvtool.numerics.interval64`).

A strict LMI F ≺ 0 counts as verified when a floating-point Cholesky
factorisation proves −D F D − ρI ≻ 0 for an exact diagonal scaling D by powers of
two (which preserves definiteness and costs no rounding) and ρ ≥ ‖D rad(F) D‖₂,
with Rump's a-priori shift for the rounding of the factorisation itself
(:func:`lpvtool.numerics.interval64.certify_positive_definite`; bounds derived in docs/numerics.md).
Q ≻ 0 is verified the same way.  Eigenvalues are computed for the report only: the
reported worst eigenvalue is λ_max(F) of the unscaled midpoint matrix.  Nothing is
certified on the solver's word alone.

A family with ``delta_form`` (the Stein inequality and the discrete bounded-real lemma)
whose LMI is not proven as it stands is tried once more as T F Tᵀ, T = [[I, I, 0],
[0, I, 0], [0, 0, I]] (the first block row plus the second; entries 0 and 1, so the
enclosure of T F Tᵀ is sums of intervals rounded outward): an exact congruence, so
T F Tᵀ ≺ 0 ⇔ F ≺ 0.  For a sampled plant A = I + Ts δ its leading block is
(A − I)Q + Q(A − I)ᵀ = Ts(δQ + Qδᵀ), and the exact diagonal scaling of the proof then
supplies the rest of the δ-operator form (:func:`lpvtool.lmi.families.delta_congruence`):
the proof sees the O(Ts) margin as a leading block instead of a difference of O(1) ones.
An LMI proven in either form is proven.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from lpvtool.lmi.enclosure import (
    LmiCheck,
    TermIntervals,
    check_dual,
    check_lmis,
    enclose_lmis,
    term_intervals,
)
from lpvtool.lmi.families import BY_BUILDER, LoopData
from lpvtool.numerics.arrays import eigenvalue_error_bounds, quiet_float
from lpvtool.numerics.interval64 import Interval

__all__ = [
    "DualCertificate",
    "Verification",
    "eigenvalue_error_bounds",
    "strictly_negative",
    "unstable_term",
    "verify_certificate",
    "verify_lyapunov_dual",
]

EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class Verification:
    """Result of the float64 check.

    ``worst_eigenvalue`` is the largest eigenvalue over all LMIs, unscaled
    (negative when they hold); ``worst_term`` is the LMI closest to failing after
    the exact diagonal scaling, ``rounding_bound`` the δ it had to beat;
    ``q_min_eigenvalue`` and ``q_condition`` describe Q.
    """

    verified: bool
    worst_eigenvalue: float
    worst_term: int
    rounding_bound: float
    q_min_eigenvalue: float
    q_condition: float
    message: str
    eigenvalues: tuple[float, ...] = ()  # λ_max of each LMI, unscaled, in term order

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "verified": self.verified,
            "worst_eigenvalue": self.worst_eigenvalue,
            "worst_term": self.worst_term,
            "rounding_bound": self.rounding_bound,
            "Q_min_eigenvalue": self.q_min_eigenvalue,
            "Q_condition": self.q_condition,
            "message": self.message,
            "lmi_max_eigenvalues": list(self.eigenvalues),
        }


Data = Mapping[tuple[int, int], LoopData] | TermIntervals


def _terms_data(
    terms: Sequence[Sequence[tuple[int, int]]], data: Data
) -> tuple[TermIntervals, bool]:
    """The summed interval data of every LMI, and whether they are enclosures (not floats)."""
    if isinstance(data, TermIntervals):
        return data, True
    return term_intervals(terms, data), _is_interval(data)


@quiet_float
def verify_certificate(
    builder: Callable[..., Any],
    Q: np.ndarray,
    terms: Sequence[Sequence[tuple[int, int]]],
    data: Data,
    *,
    Pi: np.ndarray | None = None,
    g: float | None = None,
) -> Verification:
    """Prove every LMI Σ_{(i,j) ∈ term} F(Q; data_ij) ≺ 0 and Q ≻ 0 (batched, float64).

    ``builder`` is a registered family's equation (``Family.lmi``: eq. 11, 22, or 23
    with ``g`` = γ²); the matrices are the same ones, enclosed by
    :func:`lpvtool.lmi.enclosure.enclose_lmis`.  Any other builder is run in interval
    arithmetic term by term.
    """
    family = BY_BUILDER.get(builder)
    if family is None:
        return _verify_any_builder(builder, Q, terms, data, Pi=Pi, g=g)
    Q = 0.5 * (Q + Q.T)
    tdata, interval = _terms_data(terms, data)
    F = enclose_lmis(family, Q, tdata, Pi=Pi, g=g)
    check = check_lmis(F, Q)
    if family.delta_form and not np.all(check.proven):
        check = _either(check, check_lmis(delta_rows(F, Q.shape[0]), Q))
    q_eigs = check.q_eigenvalues
    q_cond = float(q_eigs[-1] / q_eigs[0]) if q_eigs[0] > 0 else float("inf")
    per_lmi = tuple(float(v) for v in check.max_eigenvalue)
    worst_k = check.worst
    worst = max(per_lmi) if per_lmi else -np.inf
    worst_scaled = float(check.scaled_max_eigenvalue[worst_k]) if worst_k >= 0 else -np.inf
    worst_bound = float(check.shift[worst_k]) if worst_k >= 0 else 0.0
    finite = bool(
        np.all(np.isfinite(F.mid)) and np.all(np.isfinite(F.rad)) and np.all(np.isfinite(Q))
    )
    lmis_ok = bool(np.all(check.proven)) and finite
    verified = lmis_ok and check.q_proven
    if not finite:  # overflow in the LMI matrices: nothing is proven, and nothing refuted
        verified = False
        msg = (
            "the LMI matrices are not finite in float64 (an overflow in the data or in Q), "
            "so nothing is proven"
        )
    elif verified:
        where = (
            "on interval enclosures of the original data" if interval else "in float64 on the data"
        )
        msg = (
            f"verified: all {len(terms)} LMIs hold {where} "
            f"(worst eigenvalue {worst:.3e}; scaled {worst_scaled:.3e} < −{worst_bound:.1e})"
        )
    elif not check.q_proven:
        msg = f"Q is not positive definite in float64 (λ_min(Q) = {q_eigs[0]:.3e})"
    else:
        failing = np.flatnonzero(~check.proven)
        k = int(failing[np.argmax(check.scaled_max_eigenvalue[failing] + check.shift[failing])])
        worst_k, worst_scaled, worst_bound = (
            k,
            float(check.scaled_max_eigenvalue[k]),
            float(check.shift[k]),
        )
        msg = (
            f"LMI {worst_k + 1} fails verification: after exact diagonal scaling its largest "
            f"eigenvalue {worst_scaled:.3e} is not below −{worst_bound:.1e} (the error bound)"
        )
    return Verification(
        verified, worst, worst_k, worst_bound, float(q_eigs[0]), q_cond, msg, per_lmi
    )


def delta_rows(F: Interval, n: int) -> Interval:
    """An enclosure of T F Tᵀ, T = [[I, I, 0], [0, I, 0], [0, 0, I]] (n-blocks), batched.

    Only sums of intervals, each rounded outward (:class:`Interval`'s ``+``): every
    symmetric matrix of ``F`` has its congruence in the result.
    """
    if F.shape[-1] < 2 * n:
        raise ValueError(f"delta_rows: an LMI of order {F.shape[-1]} has no two {n}-blocks")

    def first_plus_second(X: Interval, axis: int) -> Interval:
        take = [slice(None)] * len(X.shape)
        parts = []
        for lo, hi in ((0, n), (n, 2 * n), (2 * n, X.shape[axis])):
            take[axis] = slice(lo, hi)
            parts.append(X[tuple(take)])
        head = parts[0] + parts[1]
        return Interval(
            np.concatenate([head.mid, parts[1].mid, parts[2].mid], axis=axis),
            np.concatenate([head.rad, parts[1].rad, parts[2].rad], axis=axis),
        )

    return first_plus_second(first_plus_second(F, -2), -1)


def _either(a: LmiCheck, b: LmiCheck) -> LmiCheck:
    """Per LMI, the check that proves it (``a`` where neither does); Q's from ``a``.

    The unscaled λ_max stays ``a``'s: the report's worst eigenvalue is that of F itself.
    """
    use_b = b.proven & ~a.proven
    return LmiCheck(
        a.proven | b.proven,
        a.max_eigenvalue,  # λ_max(F) as reported; T F Tᵀ has other eigenvalues
        np.where(use_b, b.scaled_max_eigenvalue, a.scaled_max_eigenvalue),
        np.where(use_b, b.shift, a.shift),
        a.q_proven,
        a.q_eigenvalues,
    )


def _verify_any_builder(
    builder: Callable[..., Any],
    Q: np.ndarray,
    terms: Sequence[Sequence[tuple[int, int]]],
    data: Data,
    *,
    Pi: np.ndarray | None,
    g: float | None,
) -> Verification:
    """The same proof for a builder the batched encloser does not know (e.g. synthesis).

    The builder runs in interval arithmetic (:data:`lpvtool.numerics.intervals.IV_OPS`) on
    interval data, so its value encloses every F(Q; data_ij); each −F is then proven
    ≻ 0 by the shifted Cholesky test of
    :func:`lpvtool.numerics.interval64.certify_positive_definite`.
    Float data cannot be enclosed here, so they are refused rather than trusted.
    """
    from lpvtool.numerics.interval64 import Interval, certify_positive_definite
    from lpvtool.numerics.intervals import IV_OPS, mid_rad, to_interval, working_precision

    if isinstance(data, TermIntervals) or not _is_interval(data):
        raise ValueError("verify_certificate: a custom builder needs interval enclosures")
    Q = 0.5 * (Q + Q.T)
    mids, rads = [], []
    g_iv = to_interval(g) if g is not None else None
    for term in terms:
        with working_precision():  # the balls at 170 bits (53 would be rigorous, looser)
            F_iv: Any = sum(builder(IV_OPS, Q, data[p], Pi=Pi, g=g_iv) for p in term)
        mid, rad = mid_rad(F_iv)
        mids.append(-mid)
        rads.append(rad)
    test = certify_positive_definite(Interval(np.stack(mids), np.stack(rads)))
    q_test = certify_positive_definite(Interval(Q[None], np.zeros((1, *Q.shape))))
    per_lmi = tuple(float(np.linalg.eigvalsh(-m)[-1]) for m in mids)
    q_eigs = np.linalg.eigvalsh(Q)
    q_cond = float(q_eigs[-1] / q_eigs[0]) if q_eigs[0] > 0 else float("inf")
    worst_k = int(np.argmax(per_lmi)) if per_lmi else -1
    worst = per_lmi[worst_k] if per_lmi else -np.inf
    bound = float(test.shift[worst_k]) if per_lmi else 0.0
    q_ok = bool(q_test.proven[0])
    verified = bool(np.all(test.proven)) and q_ok
    if verified:
        msg = (
            f"verified: all {len(terms)} LMIs hold on interval enclosures of the original "
            f"data (worst eigenvalue {worst:.3e}; shifted Cholesky proof)"
        )
    elif not q_ok:
        msg = f"Q is not proven positive definite (λ_min(Q) = {q_eigs[0]:.3e})"
    else:
        bad = int(np.flatnonzero(~test.proven)[0])
        msg = f"LMI {bad + 1} fails verification: −F ≻ 0 is not proven (λ_max ≈ {per_lmi[bad]:.3e})"
    return Verification(verified, worst, worst_k, bound, float(q_eigs[0]), q_cond, msg, per_lmi)


def _is_interval(data: Mapping[tuple[int, int], LoopData]) -> bool:
    """Whether the data are interval enclosures (object arrays or Intervals), not floats."""
    from lpvtool.numerics.interval64 import Interval

    first = next(iter(data.values()))
    return isinstance(first.A, Interval) or bool(np.asarray(first.A).dtype == object)


@dataclass(frozen=True)
class DualCertificate:
    """A checked certificate that the Lyapunov LMIs have no solution (theorem of alternatives).

    If Z_k ⪰ 0, not all zero, and M = Σ_k Σ_{(i,j) ∈ term k} (G_ijᵀ Z_k + Z_k G_ij) ⪰ 0,
    then no Q ≻ 0 makes every term ≺ 0: ⟨M, Q⟩ = Σ_k ⟨Z_k, F_k(Q)⟩ would be both ≥ 0 and
    < 0.  When M is only nearly PSD (λ_min(M) = −ε), the same identity bounds the best
    margin: no Q with trace Q = 1 has every term ⪯ −s I for s > ε / Σ tr Z_k.
    """

    proven: bool
    m_min_eigenvalue: float
    margin_bound: float
    message: str

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "proven": self.proven,
            "M_min_eigenvalue": self.m_min_eigenvalue,
            "margin_bound": self.margin_bound,
            "message": self.message,
        }


@quiet_float
def verify_lyapunov_dual(
    Z: Sequence[np.ndarray],
    terms: Sequence[Sequence[tuple[int, int]]],
    data: Data,
) -> DualCertificate:
    """Check dual matrices Z_k (original coordinates) as an infeasibility certificate."""
    tdata, _ = _terms_data(terms, data)
    n = tdata.A.shape[-1]
    Zp = []
    for z in Z:
        z = 0.5 * (z + z.T)
        w, V = np.linalg.eigh(z)
        z = (V * np.clip(w, 0.0, None)) @ V.T
        z = 0.5 * (z + z.T) + 64 * n * EPS * max(
            float(np.abs(w).max(initial=0.0)), 1e-300
        ) * np.eye(n)
        Zp.append(z)
    dual = check_dual(np.stack(Zp), tdata)
    if dual.proven and dual.exact:
        msg = (
            "proven infeasible by a dual certificate checked exactly: Z_k ⪰ 0 and "
            "Σ (G_ijᵀ Z_k + Z_k G_ij) ⪰ 0 in rational arithmetic on the exact data"
        )
    elif dual.proven:
        msg = (
            "proven infeasible by a dual certificate checked with error bounds: Z_k ⪰ 0 and "
            f"Σ (G_ijᵀ Z_k + Z_k G_ij) ≻ 0 (smallest scaled eigenvalue {dual.m_min_scaled:.3e}, "
            f"proven by a Cholesky factorisation shifted by {dual.shift:.1e})"
        )
    else:
        msg = (
            "the dual certificate, checked with error bounds, bounds the best margin: "
            f"no Q with trace 1 makes every LMI ⪯ −s I for s > {dual.margin_bound:.3e}"
        )
    return DualCertificate(dual.proven, float(dual.m_min_scaled), float(dual.margin_bound), msg)


@quiet_float
def unstable_term(terms: Sequence[Sequence[tuple[int, int]]], data: Data) -> str | None:
    """A proof that some Lyapunov LMI has no solution, or None.

    The LMI of a term is S Q + Q Sᵀ ≺ 0 with S = Σ G_ij over the term.  If every S of
    its interval enclosure (the rounding of the sum included) has an eigenvalue with
    Re λ > 0, proven by the inertia theorem (:func:`lpvtool.numerics.interval64.prove_unstable`),
    no Q ≻ 0 satisfies it (Lyapunov's theorem), so the test is infeasible.  The float
    eigenvalues only choose which terms to try.
    """
    from lpvtool.numerics.interval64 import prove_unstable

    tdata, _ = _terms_data(terms, data)
    for k in range(tdata.size):
        S = tdata.A[k]
        eigs = np.linalg.eigvals(S.mid)
        worst = eigs[np.argmax(eigs.real)]
        if not worst.real > 0:
            continue
        proof = prove_unstable(S)
        if proof.proven:
            return (
                f"proven infeasible: the matrix S of LMI {k + 1} is unstable (eigenvalue "
                f"≈ {worst.real:.4g}{worst.imag:+.4g}j in float64; proven: {proof.how}), "
                "so no Q ≻ 0 makes S Q + Q Sᵀ negative (Lyapunov's theorem)"
            )
    return None


@quiet_float
def strictly_negative(F: np.ndarray, E: np.ndarray) -> tuple[bool, float, float]:
    """Is every symmetric matrix within E (entrywise) of F ≺ 0?  (verified, λ, bound).

    The same proof as every verification here: −F ± E is proven ≻ 0 by the shifted
    Cholesky test of :func:`lpvtool.numerics.interval64.certify_positive_definite` (Rump 2006;
    Higham Thm 10.3). ``λ`` is λ_max(D F D) for its exact power-of-two scaling D and
    ``bound`` the shift c the proof had to survive, in the same units.
    """
    from lpvtool.numerics.interval64 import Interval, certify_positive_definite

    F = 0.5 * (F + F.T)
    test = certify_positive_definite(Interval(-F, np.abs(E)))
    d = test.scale[...] if test.scale.ndim == 1 else np.ones(F.shape[0])
    lam = float(np.linalg.eigvalsh(d[:, None] * F * d[None, :])[-1])
    return bool(test.proven), lam, float(test.shift)
