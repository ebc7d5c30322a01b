"""lpvtool: gain-scheduled (LPV) state feedback from a YAML spec, with verified LMI certificates."""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__"]
