"""Plant specs: YAML → validated, frozen :class:`Spec` (see :func:`load_spec`).

The scenario types and :data:`DEFAULT_FUNCTIONS` are re-exported lazily (PEP 562):
they import sympy, and a spec's structural errors are reported before sympy is.
"""

from typing import Any

from lpvtool.spec.compose import decode_spec, read_spec_bytes
from lpvtool.spec.expr import ExpressionError, parse_expression
from lpvtool.spec.load import load_spec, parse_spec
from lpvtool.spec.schema import SPEC_SCHEMA
from lpvtool.spec.types import MATRIX_NAMES, AnalysisSpec, DesignSpec, Parameter, Spec

_SCENARIO_TYPES = ("ParameterSignals", "Scenario", "SolverSettings")

__all__ = [
    "DEFAULT_FUNCTIONS",  # noqa: F822 (lazy, see __getattr__)
    "MATRIX_NAMES",
    "SPEC_SCHEMA",
    "AnalysisSpec",
    "DesignSpec",
    "ExpressionError",
    "Parameter",
    "ParameterSignals",  # noqa: F822
    "Scenario",  # noqa: F822
    "SolverSettings",  # noqa: F822
    "Spec",
    "decode_spec",
    "load_spec",
    "parse_expression",
    "parse_spec",
    "read_spec_bytes",
]


def __getattr__(name: str) -> Any:
    if name == "DEFAULT_FUNCTIONS":
        from lpvtool.spec import expr

        return expr.DEFAULT_FUNCTIONS
    if name in _SCENARIO_TYPES:
        from lpvtool.spec import scenarios

        return getattr(scenarios, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
