"""Witnesses: the admissible θ(t) behind a refutation, replayable by ``simulate --witness``.

A refuted test names the trajectory that refutes it:

- **frozen instability** (``frozen_unstable``): θ(t) ≡ θ* is admissible for every test, and the
  frozen closed loop A(θ*) − B(θ*)K(θ*) has an eigenvalue with Re λ > 0, proven on interval
  enclosures (:func:`lpvtool.analysis.grid.refute_frozen_stability`). Its growth rate is that
  Re λ (float64).
- **frozen L2 gain** (``frozen_l2``): at θ* and ω*, ‖G(jω*)‖ ≥ a bound > γ, proven by interval
  arithmetic (:func:`lpvtool.analysis.grid.frozen_hinf_lower_bound`). The input that attains it
  is w(t) = v cos(ω* t) with the real direction v of the bound: in steady state the RMS ratio
  ‖z‖/‖w‖ over a period is ‖G(jω*) v‖ / ‖v‖ (for a real v and a complex a = G v, the mean of
  ‖Re(a e^{jωt})‖² is ‖a‖²/2, that of ‖v cos ωt‖² is ‖v‖²/2).
- **switching** (``switching``): for a test of arbitrarily fast θ(t) (Lemma 3.1 and Theorem 3.2
  assume none of θ's rates), a periodic θ(t) that holds θ_a for τ_a, then θ_b for τ_b. Its
  monodromy matrix Φ = e^{A_b τ_b} e^{A_a τ_a} maps x(kT) to x((k+1)T), T = τ_a + τ_b, so
  ρ(Φ) > 1 means that some x(0) grows like ρ(Φ)^{t/T}: the loop is not stable for this θ(t),
  and no certificate for arbitrary θ(t) can exist. The proof encloses Φ in arb balls
  (python-flint) from interval enclosures of A_cl at θ_a and θ_b, and bounds ρ(Φ) below by
  ρ(Φ) ≥ (|tr Φ^k| / n)^{1/k} (because |tr Φ^k| = |Σ λ_i^k| ≤ n ρ(Φ)^k). Found only in
  float64 and not so proven, the switching is reported as *measured*, never as a refutation.

Nothing here decides a status alone: :func:`witness_for` turns a proven switching into
``refuted`` and leaves every other status as the tests decided it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal, Protocol, TypeVar

import numpy as np
import scipy.linalg

from lpvtool.analysis.grid import FrozenRefutation, GridData, frozen_closed_loop_enclosure
from lpvtool.analysis.witness_discrete import monodromy_lower_bound
from lpvtool.lmi.families import Family
from lpvtool.numerics.rounding import bound_text
from lpvtool.plant.cover import Covering
from lpvtool.plant.model import LPVModel, admissible_point
from lpvtool.plant.polytope import Polytope

if TYPE_CHECKING:  # annotations only: the check of a flint-read spec imports no sympy
    import sympy

__all__ = [
    "Piece",
    "Witness",
    "WitnessKind",
    "Witnesses",
    "schedule_expressions",
    "monodromy_lower_bound",
    "switching_search",
    "witness_for",
]

WitnessKind = Literal["frozen_unstable", "frozen_l2", "switching", "rate_switching"]

#: Dwell times tried by the switching search, as multiples of 1/max|λ(A_cl)| of the point.
DWELL_FACTORS: tuple[float, ...] = tuple(float(x) for x in np.geomspace(0.05, 30.0, 24))
#: How many frozen points the switching search pairs (the box's vertices first).
SEARCH_POINTS = 8
#: A switching is kept only if ρ(Φ) exceeds 1 by this much: below it, float64's error in the
#: eigenvalues of a product of matrix exponentials (an integrator's eigenvalue 1, a lightly
#: damped loop) can make a neutral loop look unstable, and the claim would be noise.
GROWTH_FLOOR = 1e-3


@dataclass(frozen=True)
class Piece:
    """One piece of θ(t): θ held for ``duration`` seconds (inf: for ever), or a ramp.

    With ``to``, θ moves linearly from ``theta`` to ``to`` over ``duration``.
    """

    theta: dict[str, float]
    duration: float
    to: dict[str, float] | None = None

    def at(self, s: float) -> dict[str, float]:
        """θ at the fraction ``s`` ∈ [0, 1] of the piece."""
        if self.to is None:
            return dict(self.theta)
        return {k: (1 - s) * v + s * self.to[k] for k, v in self.theta.items()}

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form (an infinite duration is the string ``inf``)."""
        d = self.duration if np.isfinite(self.duration) else "inf"
        out: dict[str, object] = {"theta": dict(self.theta), "duration": d}
        if self.to is not None:
            out["to"] = dict(self.to)
        return out

    @classmethod
    def from_dict(cls, data: Any) -> Piece:
        """Read :meth:`as_dict`'s form back (KeyError/TypeError/ValueError when malformed)."""
        theta = {str(k): float(v) for k, v in dict(data["theta"]).items()}
        to = data.get("to")
        end = None if to is None else {str(k): float(v) for k, v in dict(to).items()}
        if end is not None and set(end) != set(theta):
            raise ValueError("a ramp's 'to' names other parameters than its 'theta'")
        return cls(theta, float(data["duration"]), end)


@dataclass(frozen=True)
class Witness:
    """An admissible θ(t) (and w(t)) that refutes a property, or is measured to.

    ``pieces``: θ(t), one piece held for ever (frozen) or repeated periodically (switching);
    ``omega`` and ``direction``: w(t) = direction · cos(ω t) for an L2 refutation;
    ``growth_rate`` (1/s): the float64 Re λ of the frozen loop, or log ρ(Φ)/T;
    ``gain_lower``: the proven lower bound on ‖G(jω)‖ and ``gamma`` the γ it exceeds;
    ``spectral_radius``: ρ(Φ) of a switching, a proven lower bound when ``proven``.
    ``proven``: the claim is a proof (interval or arb arithmetic); else it is measured in
    float64 only, and refutes nothing.
    """

    kind: WitnessKind
    proven: bool
    claim: str
    how: str
    pieces: tuple[Piece, ...]
    omega: float | None = None
    direction: tuple[float, ...] | None = None
    growth_rate: float | None = None
    gain_lower: float | None = None
    gamma: float | None = None
    spectral_radius: float | None = None

    @property
    def period(self) -> float:
        """T = Σ τ of the pieces (inf for a frozen θ)."""
        return float(sum(p.duration for p in self.pieces))

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form, read back by :meth:`from_dict`."""
        return {
            "kind": self.kind,
            "proven": self.proven,
            "claim": self.claim,
            "how": self.how,
            "theta": [p.as_dict() for p in self.pieces],
            "periodic": self.kind in ("switching", "rate_switching"),
            "omega": self.omega,
            "direction": list(self.direction) if self.direction is not None else None,
            "growth_rate": self.growth_rate,
            "gain_lower": self.gain_lower,
            "gamma": self.gamma,
            "spectral_radius": self.spectral_radius,
        }

    @classmethod
    def from_dict(cls, data: Any) -> Witness:
        """Read :meth:`as_dict`'s form (KeyError/TypeError/ValueError when malformed)."""
        kind = str(data["kind"])
        if kind not in ("frozen_unstable", "frozen_l2", "switching", "rate_switching"):
            raise ValueError(f"unknown witness kind {kind!r}")

        def num(key: str) -> float | None:
            v = data.get(key)
            return None if v is None else float(v)

        direction = data.get("direction")
        return cls(
            kind=kind,  # type: ignore[arg-type]
            proven=bool(data["proven"]),
            claim=str(data["claim"]),
            how=str(data["how"]),
            pieces=tuple(Piece.from_dict(p) for p in data["theta"]),
            omega=num("omega"),
            direction=None if direction is None else tuple(float(x) for x in direction),
            growth_rate=num("growth_rate"),
            gain_lower=num("gain_lower"),
            gamma=num("gamma"),
            spectral_radius=num("spectral_radius"),
        )


class _Truth(Protocol):
    """The real plant of a covering (:class:`lpvtool.analysis.results.TruePlant`)."""

    @property
    def model(self) -> LPVModel: ...

    @property
    def covering(self) -> Covering: ...


class _Refuted(Protocol):
    """The refutations a check found (``_Refutations`` of :mod:`lpvtool.analysis.run`)."""

    @property
    def frozen(self) -> FrozenRefutation | None: ...

    @property
    def hinf_at(self) -> dict[str, float] | None: ...

    @property
    def hinf_lower(self) -> float | None: ...

    @property
    def hinf_omega(self) -> float | None: ...

    @property
    def witnesses(self) -> Witnesses | None: ...


class _Planned(Protocol):
    @property
    def role(self) -> str: ...

    @property
    def family(self) -> Family | None: ...


class _Settled(Protocol):
    @property
    def gamma(self) -> float | None: ...

    @property
    def fixed_gamma(self) -> bool: ...


R = TypeVar("R", bound=_Refuted)
S = TypeVar("S", bound=str)


def schedule_expressions(plant: LPVModel, covering: Covering) -> tuple[sympy.Expr, ...]:
    """ξ(θ) as expressions of the plant's parameters: kept θ, then the fictitious ones."""
    from lpvtool.numerics.exact import Exact, exact_symbol

    fictitious = tuple(f.expression for f in covering.fictitious)
    exact = fictitious or plant.exact is not None  # no ξ: the plant's own reading decides
    if exact and all(isinstance(e, Exact) for e in fictitious):  # python-flint: no sympy
        names = plant.parameter_names
        return tuple(exact_symbol(k, names) for k in covering.kept) + fictitious
    by_name = {str(s): s for s in plant.symbols}
    kept = tuple(by_name[k] for k in covering.kept)
    return kept + fictitious


def _theta_text(at: dict[str, float]) -> str:
    return ", ".join(f"{k}={v:g}" for k, v in at.items())


def _frozen_unstable(ref: FrozenRefutation, sample_time: float | None = None) -> Witness:
    """θ ≡ θ*: the growth rate is Re λ (1/s), or log ρ / Ts for a discrete plant (Ts given)."""
    rate = float(ref.max_real_part)
    if ref.spectral_radius is not None:  # a discrete plant: x[k] grows like ρ^k
        grows = f"x[k] grows like ρ^k with ρ ≈ {ref.spectral_radius:.4g} per step"
        if sample_time is not None and ref.spectral_radius > 0:
            rate = float(np.log(ref.spectral_radius) / sample_time)  # x[k] ~ e^(rate·k·Ts)
    else:
        grows = f"x(t) grows like e^(λt) with Re λ ≈ {ref.max_real_part:.4g} /s"
    return Witness(
        kind="frozen_unstable",
        proven=True,
        claim=f"θ(t) ≡ ({_theta_text(ref.at)}) for all t: the frozen closed loop is unstable, "
        f"{grows}",
        how=f"proven on interval enclosures of the plant and controller: {ref.how}",
        pieces=(Piece(dict(ref.at), float("inf")),),
        growth_rate=rate,
    )


def _frozen_l2(
    enc: dict[str, np.ndarray],
    at: dict[str, float],
    omega: float,
    lower: float,
    gamma: float,
    sample_time: float | None = None,
) -> Witness:
    """The L2 witness: the real input direction v of the proven bound on ‖G(jω) v‖/‖v‖.

    A discrete plant (``sample_time`` Ts) has G(e^{jωTs}) = C(e^{jωTs}I − A)⁻¹B_w + D_w, the
    frequency response of x[k+1] = A x[k] + B_w w[k] to w[k] = v cos(ω k Ts).
    """
    from lpvtool.numerics.intervals import mid_rad

    A, Bw, C, Dw = (mid_rad(enc[n])[0] for n in ("A", "Bw", "C", "Dw"))
    n = A.shape[0]
    s = 1j * omega if sample_time is None else np.exp(1j * omega * sample_time)
    G = C @ np.linalg.solve(s * np.eye(n) - A, Bw) + Dw
    _, _, vh = np.linalg.svd(G)
    parts = [p for p in (vh[0].real, vh[0].imag) if np.linalg.norm(p) > 0]
    v = max(parts, key=lambda p: float(np.linalg.norm(G @ p) / np.linalg.norm(p)))
    v = v / np.linalg.norm(v)
    return Witness(
        kind="frozen_l2",
        proven=True,
        claim=f"θ(t) ≡ ({_theta_text(at)}) and w(t) = v·cos({omega:.6g} t): in steady state "
        f"‖z‖/‖w‖ (RMS over a period) = ‖G(jω)v‖ ≥ {bound_text(lower, 6, 'down')} > "
        f"γ = {gamma:.6g}",
        how="‖G(jω)v‖ bounded below by interval arithmetic on enclosures of the plant and "
        "controller (the real unit vector v is the one of that bound)",
        pieces=(Piece(dict(at), float("inf")),),
        omega=float(omega),
        direction=tuple(float(x) for x in v),
        gain_lower=float(lower),
        gamma=float(gamma),
    )


def switching_search(
    A: np.ndarray, candidates: Sequence[int], factors: Sequence[float] = DWELL_FACTORS
) -> tuple[int, int, float, float, float] | None:
    """The most destabilising two-point periodic switching found among ``candidates``.

    ``A`` (M, n, n) are frozen closed loops; each pair (a, b) of candidate indices is tried
    with the dwell times ``factors`` / max|λ(A_a)| (and likewise for b). Returns
    (a, b, τ_a, τ_b, ρ(Φ)) of the largest growth rate log ρ(Φ)/(τ_a + τ_b), float64, or None
    when no pair gives ρ(Φ) > 1.
    """
    cand = [int(i) for i in dict.fromkeys(candidates)]
    exps: dict[int, tuple[list[float], np.ndarray]] = {}
    for i in cand:
        scale = float(np.max(np.abs(np.linalg.eigvals(A[i]))))
        if not (np.isfinite(scale) and scale > 0):
            continue
        taus = [f / scale for f in factors]
        exps[i] = (taus, np.stack([scipy.linalg.expm(A[i] * t) for t in taus]))
    best: tuple[int, int, float, float, float] | None = None
    best_rate = 0.0
    for ia, a in enumerate(cand):
        for b in cand[ia + 1 :]:
            if a not in exps or b not in exps:
                continue
            (tas, Ea), (tbs, Eb) = exps[a], exps[b]
            # every Φ = E_b[kb] E_a[ka] at once, [ka, kb]: the same products and the same
            # LAPACK eigenvalues as one by one; only ρ(Φ) > 1 + floor can give a rate > 0
            rhos = np.abs(np.linalg.eigvals(Eb[None, :] @ Ea[:, None])).max(axis=-1)
            for ka, kb in np.argwhere(rhos > 1 + GROWTH_FLOOR).tolist():
                rho, ta, tb = float(rhos[ka, kb]), tas[ka], tbs[kb]
                rate = np.log(rho) / (ta + tb)
                if rate > best_rate:
                    best_rate, best = rate, (a, b, ta, tb, rho)
    return best


def _arb_expm(enc: np.ndarray, tau: float) -> Any:
    """e^{A τ} as an arb matrix enclosing it for every A of the interval enclosure ``enc``."""
    from flint import arb, arb_mat

    from lpvtool.numerics.intervals import mid_rad

    mid, rad = mid_rad(enc)
    A = arb_mat(
        [
            [arb(float(m), float(r)) for m, r in zip(*row, strict=True)]
            for row in zip(mid, rad, strict=True)
        ]
    )
    return (A * arb(tau)).exp()


@dataclass(frozen=True)
class Witnesses:
    """What a check knows of witnesses: the frozen refutations, and a switching search.

    The search (:attr:`switching`) runs only when a test asks for it, once per check.
    """

    plant: LPVModel
    K: np.ndarray
    controller: Polytope
    schedule: tuple[sympy.Expr, ...] | None = None
    grid: GridData | None = None
    frozen: FrozenRefutation | None = None
    hinf_at: dict[str, float] | None = None
    hinf_lower: float | None = None
    hinf_omega: float | None = None
    rate_limited: tuple[str, ...] = ()  # parameters whose declared rates are finite

    @classmethod
    def attach(
        cls,
        refutations: R,
        plant: LPVModel,
        K: np.ndarray,
        controller: Polytope,
        truth: _Truth | None,
        grid: GridData | None,
        *,
        rate_limited: tuple[str, ...] = (),
    ) -> R:
        """``refutations`` with their :class:`Witnesses` (the plant is the true one)."""
        schedule = schedule_expressions(truth.model, truth.covering) if truth else None
        found = cls(
            plant,
            K,
            controller,
            schedule,
            grid,
            refutations.frozen,
            refutations.hinf_at,
            refutations.hinf_lower,
            refutations.hinf_omega,
            rate_limited,
        )
        return replace(refutations, witnesses=found)  # type: ignore[type-var]

    def _enclosure(self, at: dict[str, float]) -> dict[str, np.ndarray]:
        theta = np.array([at[n] for n in self.plant.parameter_names])
        return frozen_closed_loop_enclosure(
            self.plant, theta, self.K, controller=self.controller, schedule=self.schedule
        )

    def frozen_l2(self, gamma: float) -> Witness | None:
        """The L2 witness at γ, when the proven frozen bound exceeds γ."""
        if self.hinf_at is None or self.hinf_lower is None or not self.hinf_lower > gamma:
            return None
        omega = self.hinf_omega or 0.0
        Ts = None if self.plant.domain.is_continuous else self.plant.domain.sample_time
        return _frozen_l2(
            self._enclosure(self.hinf_at), self.hinf_at, omega, self.hinf_lower, gamma, Ts
        )

    @cached_property
    def switching(self) -> Witness | None:
        """A two-point periodic switching with ρ(Φ) > 1, proven if arb proves it; else None."""
        g = self.grid
        if g is None or (self.frozen is not None and self.frozen.proven):
            return None
        if not np.all(np.isfinite(g.A)):
            return None
        discrete = not self.plant.domain.is_continuous
        eig = np.linalg.eigvals(g.A)
        growth = np.abs(eig).max(axis=1) - 1.0 if discrete else eig.real.max(axis=1)
        if np.any(growth >= 0):
            return None  # a frozen point already decides (or the grid cannot tell)
        lo, hi = g.theta.min(axis=0), g.theta.max(axis=0)
        corner = np.all((g.theta == lo) | (g.theta == hi), axis=1)
        order = [int(i) for i in (*np.flatnonzero(corner), *np.argsort(-growth))]
        chosen = list(dict.fromkeys(order))[:SEARCH_POINTS]
        found: tuple[int, int, float, float, float] | None
        if discrete:  # products of the steps A_cl(θ_k) (lpvtool.analysis.witness_discrete)
            from lpvtool.analysis.witness_discrete import switching_search_discrete

            found = switching_search_discrete(g.A, chosen, floor=GROWTH_FLOOR)
        else:
            found = switching_search(g.A, chosen)
        if found is None:
            return None
        a, b, ta, tb, rho = found
        Ts = float(self.plant.domain.sample_time or 1.0) if discrete else 1.0
        pieces = []
        for i, tau in ((a, ta), (b, tb)):
            point = admissible_point(self.plant, g.theta[i])
            if point is None:
                return None
            at = {n: float(v) for n, v in zip(self.plant.parameter_names, point, strict=True)}
            pieces.append(Piece(at, float(tau) * Ts))  # a discrete hold: its steps · Ts
        if discrete:
            return self._prove_discrete(tuple(pieces), (int(ta), int(tb)), rho, Ts)
        return self._prove_switching(tuple(pieces), rho)

    def _prove_discrete(
        self, pieces: tuple[Piece, ...], steps: tuple[int, ...], rho: float, Ts: float
    ) -> Witness:
        from lpvtool.analysis.witness_discrete import prove_product

        low = prove_product([p.theta for p in pieces], steps, lambda at: self._enclosure(at)["A"])
        proven = low > 1
        where = " then ".join(
            f"({_theta_text(p.theta)}) for {k} step{'s' if k > 1 else ''}"
            for p, k in zip(pieces, steps, strict=True)
        )
        period = sum(steps)
        shown = (
            f"ρ(Φ) ≥ {bound_text(low, 6, 'down')} > 1, proven"
            if proven
            else f"ρ(Φ) ≈ {rho:.6g} > 1 in float64 (not proven)"
        )
        return Witness(
            kind="switching",
            proven=proven,
            claim=f"θ[k] periodic, holding {where} (Ts = {Ts:g} s): the monodromy matrix "
            f"Φ = A_b^(k_b) A_a^(k_a) has {shown}, so x[k] grows like ρ(Φ)^(k/p), p = {period} "
            "steps",
            how="Φ enclosed in arb balls from interval enclosures of A_cl at both θ (the "
            "product of the discrete steps, exact), and ρ(Φ) ≥ (|tr Φ^j|/n)^(1/j)"
            if proven
            else "float64 matrix powers only; arb could not prove ρ(Φ) > 1",
            pieces=pieces,
            growth_rate=float(np.log(low if proven else rho) / (period * Ts)),
            spectral_radius=float(low if proven else rho),
        )

    def _prove_switching(self, pieces: tuple[Piece, ...], rho: float) -> Witness:
        from flint import ctx

        old = ctx.prec
        ctx.prec = 128
        try:
            factors = [_arb_expm(self._enclosure(p.theta)["A"], p.duration) for p in pieces]
            low = monodromy_lower_bound(factors)
        finally:
            ctx.prec = old
        T = sum(p.duration for p in pieces)
        proven = low > 1
        where = " then ".join(f"({_theta_text(p.theta)}) for {p.duration:.4g} s" for p in pieces)
        shown = (
            f"ρ(Φ) ≥ {bound_text(low, 6, 'down')} > 1, proven"
            if proven
            else f"ρ(Φ) ≈ {rho:.6g} > 1 in float64 (not proven)"
        )
        return Witness(
            kind="switching",
            proven=proven,
            claim=f"θ(t) periodic, holding {where}: the monodromy matrix Φ = e^(A_b τ_b) "
            f"e^(A_a τ_a) has {shown}, so x(t) grows like ρ(Φ)^(t/T), T = {T:.4g} s",
            how="Φ enclosed in arb balls from interval enclosures of A_cl at both θ, and "
            "ρ(Φ) ≥ (|tr Φ^k|/n)^(1/k)"
            if proven
            else "float64 matrix exponentials only; arb could not prove ρ(Φ) > 1",
            pieces=pieces,
            growth_rate=float(np.log(low if proven else rho) / T),
            spectral_radius=float(low if proven else rho),
        )


def witness_for(
    plan: _Planned, solved: _Settled, status: S, message: str, refutations: _Refuted
) -> tuple[S | Literal["refuted"], str, Witness | None]:
    """A test's final (status, message) and its witness, from the refutations a check found.

    A refuted test gets the witness of its refutation. A closed-loop test of arbitrarily
    fast θ(t) that is not certified gets the switching search's witness: ``refuted`` when
    it is proven, named as measured (and the status kept) when not.
    """
    witnesses, family, gamma = refutations.witnesses, plan.family, solved.gamma
    if witnesses is None or family is None:
        return status, message, None
    if status == "refuted":
        ref = witnesses.frozen
        if plan.role == "closed_loop" and ref is not None and ref.proven:
            return status, message, _frozen_unstable(ref, witnesses.plant.domain.sample_time)
        if family.has_gamma and solved.fixed_gamma and gamma is not None:
            return status, message, witnesses.frozen_l2(gamma)
        return status, message, None
    if plan.role != "closed_loop" or status in ("certified", "not_applicable"):
        return status, message, None
    found = witnesses.switching
    if found is None:
        return status, message, None
    jumps = [n for n in witnesses.rate_limited if len({p.theta.get(n) for p in found.pieces}) > 1]
    if found.proven and jumps:
        return (
            status,
            f"{message}; a switching θ(t) is proven to destabilise the loop under arbitrarily "
            f"fast θ(t) ({found.claim}), but it jumps in {', '.join(jumps)}, whose declared "
            "rates exclude jumps: not a refutation of this plant (the rate-bounded rows test "
            "the declared rates)",
            found,
        )
    if found.proven:
        return (
            "refuted",
            f"refuted: a switching θ(t), admissible for this test of arbitrarily fast θ(t), "
            f"destabilises the closed loop: {found.claim} ({found.how}), so no certificate "
            f"can exist; the LMI test: {message}",
            found,
        )
    return status, f"{message}; measured, not a refutation: {found.claim}", found
