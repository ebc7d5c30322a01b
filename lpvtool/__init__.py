"""lpvtool: gain-scheduled (LPV) state feedback from a YAML spec, with verified LMI certificates.

The public API is re-exported here lazily (PEP 562), so that ``lpvtool --version``
and the CLI's start-up do not pay for PICOS, sympy and scipy until they are used.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "load_spec": "lpvtool.spec",
    "parse_spec": "lpvtool.spec",
    "Spec": "lpvtool.spec.types",
    "LPVModel": "lpvtool.plant.model",
    "build_model": "lpvtool.plant.model",
    "Polytope": "lpvtool.plant.polytope",
    "design_gains": "lpvtool.design",
    "VertexGains": "lpvtool.design",
    "CheckOptions": "lpvtool.analysis",
    "CheckResult": "lpvtool.analysis",
    "run_check": "lpvtool.analysis",
    "prepare": "lpvtool.pipeline.run",
    "check_spec": "lpvtool.pipeline.run",
    "check_options": "lpvtool.pipeline.run",
    "auto_cover": "lpvtool.plant.cover",
    "schedule_model": "lpvtool.plant.cover",
    "hinf_norm": "lpvtool.numerics.hinf",
    "LpvError": "lpvtool.errors",
    "SpecError": "lpvtool.errors",
}

__all__ = ["__version__", *sorted(_EXPORTS)]


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'lpvtool' has no attribute {name!r}")
