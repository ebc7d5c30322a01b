"""What every table of a report shares: the style of a status and the text of a number.

:mod:`~lpvtool.render.tables` and :mod:`~lpvtool.render.rates` both import it, so
neither imports the other's module for it.
"""

from __future__ import annotations

from typing import Any

__all__ = ["STATUS_STYLE", "number_text"]

STATUS_STYLE = {
    "certified": "bold green",
    "conditions_infeasible": "bold red",
    "refuted": "bold red",
    "inconclusive": "bold yellow",
    "not_applicable": "dim",
    "vertex_only": "yellow",
}


def number_text(x: Any, fmt: str = ".4g") -> str:
    """A number of a report (a complex one as ``{"re", "im"}``) as text; None as ``–``."""
    if x is None:
        return "–"
    if isinstance(x, dict) and "re" in x:
        re, im = x["re"], x["im"]
        if im is None or abs(im) < 1e-12 * max(1.0, abs(re or 0)):
            return format(re, fmt)
        return f"{re:{fmt}}{im:+{fmt}}j"
    return format(x, fmt)
