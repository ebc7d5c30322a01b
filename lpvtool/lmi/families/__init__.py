"""The LMI families of the paper, registered once: the only module that names them.

Each family is a :class:`~lpvtool.lmi.families.family.Family`: its equation (one builder
for PICOS, float, interval and exact data), its solved and Schur forms, its policy in
the solve and verify chain, its result and report fields, and its theorem.

- :data:`LYAPUNOV` — Theorem 2.1, eq. (3): A_i Q + Q A_iᵀ ≺ 0; closed loop,
  Lemma 3.1, eq. (11), with A_cl,i = A_i − B_i K_i (:mod:`.lyapunov`).
- :data:`LQ` — eq. (4) and Theorem 3.2, eq. (22): A_cl,i Q + Q A_cl,iᵀ + Π ≺ 0 (:mod:`.lq`).
- :data:`BRL` — eq. (6) and Theorem 3.2, eq. (23):
  [[A Q + Q Aᵀ, B_w, Q Cᵀ], [B_wᵀ, −γ² I, D_wᵀ], [C Q, D_w, −I]] ≺ 0, solved in the
  form linear in γ, or for γ_min in its Schur complement in P = Q⁻¹; certificates are
  always verified on (23) itself (:mod:`.bounded_real`).

Every builder is affine in the data (A, B_w, C, D_w) for fixed Q and γ², with
constant blocks (Π, −γ² I, −I).  Hence for weights w_ij ≥ 0 with Σ w_ij = 1,
Σ w_ij F(Q; data_ij) = F(Q; Σ w_ij data_ij): this is what makes the vertex,
pairwise and all-pairs conditions of :mod:`lpvtool.lmi.relaxations.conditions` proofs.

The discrete-time families (:mod:`.discrete`), for x[k+1] = A_cl x[k] + B_w w[k]:

- :data:`STEIN` — the Stein inequality in Schur form, [[−Q, A Q], [Q Aᵀ, −Q]] ≺ 0;
- :data:`DLQ` — its LQ criterion, [[−Q, A Q], [Q Aᵀ, −Q + Π]] ≺ 0;
- :data:`DBRL` — the discrete bounded-real lemma (de Souza–Xie 1992), γ_min in the form
  linear in γ.

``check`` routes by the model's time domain through :func:`checked` and
:func:`stability`, never by name.  A new family is one module beside these, with its
builder and tail, and one :class:`Family` entry here.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Literal

from lpvtool.lmi.families.bounded_real import (
    bounded_real,
    bounded_real_core,
    bounded_real_layout,
    bounded_real_schur,
    bounded_real_schur_coefficients,
    bounded_real_symmetric,
    bounded_real_tail,
)
from lpvtool.lmi.families.discrete import (
    DLQ_MEANING,
    delta_congruence,
    discrete_bounded_real,
    discrete_bounded_real_core,
    discrete_bounded_real_symmetric,
    discrete_bounded_real_tail,
    discrete_lq,
    discrete_lq_tail,
    schur_stable,
    stein_core,
    stein_lmi,
    stein_tail,
)
from lpvtool.lmi.families.family import Builder, Family
from lpvtool.lmi.families.lq import LQ_MEANING, lq_criterion, lq_tail
from lpvtool.lmi.families.lyapunov import lyapunov_core, lyapunov_lmi, lyapunov_tail
from lpvtool.lmi.families.ops import NUMPY, PICOS, Arith, LoopData, Ops
from lpvtool.numerics.rounding import bound_text
from lpvtool.plant.time import DomainKind, TimeDomain

__all__ = [
    "BRL",
    "BY_BUILDER",
    "CHECKED",
    "DBRL",
    "DLQ",
    "FAMILIES",
    "FORM_KEY",
    "LQ",
    "LYAPUNOV",
    "STEIN",
    "NUMPY",
    "PICOS",
    "Arith",
    "Family",
    "FamilyName",
    "LoopData",
    "Ops",
    "bounded_real",
    "bounded_real_layout",
    "bounded_real_schur",
    "bounded_real_symmetric",
    "checked",
    "delta_congruence",
    "get",
    "lq_criterion",
    "lyapunov_lmi",
    "stability",
]

#: The registered names: the JSON values of ``"family"``.
FamilyName = Literal["lyapunov", "lq", "brl", "stein", "dlq", "dbrl"]

#: The JSON key of a PDLF result's P(θ) form (the Lyapunov function's form, not a family).
FORM_KEY = "lyapunov"

_CONTINUOUS: tuple[DomainKind, ...] = ("continuous",)
_DISCRETE: tuple[DomainKind, ...] = ("discrete",)


def _up(value: float) -> str:
    """A certified γ or β as printed: 6 digits, rounded up (a larger bound holds too)."""
    return bound_text(float(value), 6, "up")


_LOOP = ("A", "B")

LYAPUNOV = Family(
    name="lyapunov",
    test_name="closed_loop_qs",
    theorem="Lemma 3.1, eq. (11)",
    pdlf_theorem="Lemma 3.1 in Lyapunov form with P(θ): A_clᵀP + P A_cl + Ṗ ≺ 0 "
    "(Gahinet–Apkarian–Chilali 1996)",
    domain=_CONTINUOUS,
    lmi=lyapunov_lmi,
    solve_form=lyapunov_lmi,
    tail=lyapunov_tail,
    core=lyapunov_core,
    matrices=_LOOP,
    gain_matrices=("B",),
    certified_head=lambda value: "certified stable",
    wants_duals=True,
    trace_scale=1.0,
)

LQ = Family(
    name="lq",
    test_name="lq_cost",
    theorem="Theorem 3.2, eq. (22)",
    pdlf_theorem="Theorem 3.2 eq. (22) in Lyapunov form with P(θ): A_clᵀP + P A_cl + Ṗ + Π ≺ 0, "
    "J ≤ x₀ᵀP(θ₀)x₀ (Wu–Packard 1996)",
    domain=_CONTINUOUS,
    lmi=lq_criterion,
    solve_form=lq_criterion,
    tail=lq_tail,
    core=lyapunov_core,
    matrices=_LOOP,
    gain_matrices=("B",),
    uses_Pi=True,
    bound="cost_bound",
    bound_symbol="β",
    certified_head=lambda value: f"certified J ≤ {_up(value)}·‖x₀‖²" if value is not None else "",
    trace_scale=1e6,
    settles_through=LYAPUNOV,
    meaning=LQ_MEANING,
)

BRL = Family(
    name="brl",
    test_name="l2_gain",
    theorem="Theorem 3.2, eq. (23)",
    pdlf_theorem="Theorem 3.2 eq. (23), bounded-real lemma with P(θ) and Ṗ "
    "(Wu–Yang–Packard–Becker 1996; Apkarian–Adams 1998)",
    domain=_CONTINUOUS,
    lmi=bounded_real,
    solve_form=bounded_real_symmetric,
    tail=bounded_real_tail,
    core=bounded_real_core,
    matrices=("A", "B", "C", "D", "Bw", "Dw"),
    gain_matrices=("B", "D"),
    schur=bounded_real_schur,
    schur_coefficients=bounded_real_schur_coefficients,
    has_gamma=True,
    bound="gamma",
    bound_symbol="γ",
    certified_head=lambda value: f"certified γ = {_up(value)}" if value is not None else "",
    settles_through=LYAPUNOV,
)

_SCHUR = ("Schur stable", schur_stable)

STEIN = Family(
    name="stein",
    test_name="closed_loop_qs",
    theorem="Stein inequality in Schur form, [[−Q, A_cl Q], [Q A_clᵀ, −Q]] ≺ 0 "
    "(discrete Lyapunov; Kalman–Bertram 1960)",
    pdlf_theorem="",  # no rate-bounded (PDLF) discrete form yet
    domain=_DISCRETE,
    lmi=stein_lmi,
    solve_form=stein_lmi,
    tail=stein_tail,
    core=stein_core,
    matrices=_LOOP,
    gain_matrices=("B",),
    certified_head=lambda value: "certified stable",
    trace_scale=1.0,
    handles_remainder=True,
    open_loop_theorem="Stein inequality in Schur form on the open loop, "
    "[[−Q, A Q], [Q Aᵀ, −Q]] ≺ 0 (discrete-time Theorem 2.1)",
    stable_text=_SCHUR[0],
    is_stable=_SCHUR[1],
    delta_form=True,
)

DLQ = Family(
    name="dlq",
    test_name="lq_cost",
    theorem="discrete LQ criterion, [[−Q, A_cl Q], [Q A_clᵀ, −Q + Π]] ≺ 0 "
    "(the discrete-time eq. (22))",
    pdlf_theorem="",
    domain=_DISCRETE,
    lmi=discrete_lq,
    solve_form=discrete_lq,
    tail=discrete_lq_tail,
    core=stein_core,
    matrices=_LOOP,
    gain_matrices=("B",),
    uses_Pi=True,
    bound="cost_bound",
    bound_symbol="β",
    certified_head=lambda value: f"certified J ≤ {_up(value)}·‖x₀‖²" if value is not None else "",
    trace_scale=1e6,
    settles_through=STEIN,
    meaning=DLQ_MEANING,
    handles_remainder=True,
    stable_text=_SCHUR[0],
    is_stable=_SCHUR[1],
)

DBRL = Family(
    name="dbrl",
    test_name="l2_gain",
    theorem="discrete bounded-real lemma, [[−Q, A Q, B_w, 0], [·, −Q, 0, Q Cᵀ], "
    "[·, ·, −γ² I, D_wᵀ], [·, ·, ·, −I]] ≺ 0 (de Souza–Xie 1992; the discrete-time eq. (23))",
    pdlf_theorem="",
    domain=_DISCRETE,
    lmi=discrete_bounded_real,
    solve_form=discrete_bounded_real_symmetric,
    tail=discrete_bounded_real_tail,
    core=discrete_bounded_real_core,
    matrices=("A", "B", "C", "D", "Bw", "Dw"),
    gain_matrices=("B", "D"),
    has_gamma=True,
    bound="gamma",
    bound_symbol="γ",
    certified_head=lambda value: f"certified γ = {_up(value)}" if value is not None else "",
    settles_through=STEIN,
    handles_remainder=True,
    stable_text=_SCHUR[0],
    is_stable=_SCHUR[1],
    delta_form=True,
)

#: The families whose closed-loop tests ``check`` runs, in report order (continuous time).
CHECKED: tuple[Family, ...] = (LYAPUNOV, LQ, BRL)

#: Per time-domain kind: the closed-loop families ``check`` runs, in report order; the
#: first is the stability test (the open-loop test and the central point use it too).
_BY_DOMAIN: Mapping[DomainKind, tuple[Family, ...]] = MappingProxyType(
    {"continuous": CHECKED, "discrete": (STEIN, DLQ, DBRL)}
)

#: Every registered family by name.
FAMILIES: Mapping[str, Family] = MappingProxyType(
    {f.name: f for f in (LYAPUNOV, LQ, BRL, STEIN, DLQ, DBRL)}
)

#: The family of each equation builder (:func:`lpvtool.lmi.verify.verify_certificate`).
BY_BUILDER: Mapping[Builder, Family] = MappingProxyType({f.lmi: f for f in FAMILIES.values()})


def checked(domain: TimeDomain) -> tuple[Family, ...]:
    """The closed-loop families ``check`` runs on a plant of ``domain``, in report order."""
    return _BY_DOMAIN[domain.kind]


def stability(domain: TimeDomain) -> Family:
    """The quadratic-stability family of ``domain`` (eq. 11, or the Stein inequality)."""
    return _BY_DOMAIN[domain.kind][0]


def get(name: str | Family) -> Family:
    """The registered family of that name (a :class:`Family` is returned as it is)."""
    if isinstance(name, Family):
        return name
    try:
        return FAMILIES[name]
    except KeyError:
        raise ValueError(
            f"unknown LMI family {name!r}; expected one of {', '.join(FAMILIES)}"
        ) from None
