"""Numbers printed as bounds: a lower bound rounded down, an upper bound rounded up.

A report's numbers are exact floats; the tables and messages print a few digits. A
proven lower bound of 10.0374 printed to nearest as 10.04 would claim more than was
proven, so bounds are rounded toward the side where they stay true.
"""

from __future__ import annotations

import math
from decimal import ROUND_CEILING, ROUND_FLOOR, Decimal
from typing import Literal

__all__ = ["bound_text"]


def bound_text(x: float, digits: int, toward: Literal["down", "up"] | None) -> str:
    """``x`` to ``digits`` significant digits: to nearest, or rounded down or up.

    A lower bound is printed rounded down and an upper bound rounded up, so that the
    printed number is still a bound (10.0374 as a lower bound prints as 10.03, not 10.04).
    """
    text = format(x, f".{digits}g")
    if toward is None or not math.isfinite(x):
        return text
    if digits > 15:  # a decimal of 16 or 17 digits may not read back: the float's own text
        return text if float(text) == x else repr(float(x))
    # A text stands for the float it reads back as (0.01 is the float 0.01).
    if (toward == "down" and float(text) <= x) or (toward == "up" and float(text) >= x):
        return text
    step = Decimal(1).scaleb(Decimal(text).adjusted() - digits + 1)
    moved = Decimal(x).quantize(step, rounding=ROUND_FLOOR if toward == "down" else ROUND_CEILING)
    return format(float(moved), f".{digits}g")
