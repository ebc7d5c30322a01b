"""LMI formulations (one module per theorem family), the Clarabel bridge, and verification."""

from lpvtool.lmi.conic.solve import LmiResult, SolverClaim, SolverOptions, solve_lmi
from lpvtool.lmi.families import (
    LoopData,
    bounded_real,
    bounded_real_symmetric,
    lq_criterion,
    lyapunov_lmi,
)
from lpvtool.lmi.relaxations.bernstein import BernsteinForm, BernsteinLoop, closed_loop_bernstein
from lpvtool.lmi.relaxations.conditions import (
    ConditionChoice,
    Hypothesis,
    choose_conditions,
    elevation_for,
    terms_for,
)
from lpvtool.lmi.verify import Verification, verify_certificate

__all__ = [
    "BernsteinForm",
    "BernsteinLoop",
    "ConditionChoice",
    "Hypothesis",
    "LmiResult",
    "LoopData",
    "SolverClaim",
    "SolverOptions",
    "Verification",
    "bounded_real",
    "bounded_real_symmetric",
    "choose_conditions",
    "closed_loop_bernstein",
    "elevation_for",
    "lq_criterion",
    "lyapunov_lmi",
    "solve_lmi",
    "terms_for",
    "verify_certificate",
]
