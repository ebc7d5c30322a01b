"""Numbers and words that agree with what is proven (issue 23, section 4).

Rendering only: each test builds the few report keys it draws.
"""

from __future__ import annotations

import io
import re
from typing import Any

from rich.console import Console

from lpvtool.render.rates import frozen_peak_text, render_rates
from lpvtool.render.tables import summary_table, verdict_line


def _text(draw: Any) -> str:
    buf = io.StringIO()
    draw(Console(file=buf, width=200, color_system=None))
    return buf.getvalue()


def test_the_frozen_peak_line_says_proven_when_the_verdict_prints_its_bound() -> None:
    peak = {"lower_bound": 10.03745, "at": {"E": 2.0}}
    text = frozen_peak_text(peak, proven=10.0371)
    assert "≈ 10.0374 " in text and "proven" in text and "≥ 10.03 " in text
    assert "not proven" not in text
    report = {
        "verdict": "refuted",
        "summary": "",
        "tests": [{"name": "l2_gain", "status": "refuted", "gamma": 0.01, "gamma_min": 212.1}],
        "frozen": {"hinf": {"lower_bound": 10.0371}},
        "rate_bounded": {"rates_text": "|dE/dt| ≤ 1/s", "tests": [], "frozen_peak": peak},
    }
    assert "frozen ≥ 10.03" in verdict_line(report).plain
    body = _text(lambda c: render_rates(report, c))
    assert "proven" in body and "not proven" not in body
    # without a proven bound the verdict prints none, and the body says "not proven"
    alone = frozen_peak_text(peak)
    assert "an estimate" in alone and "not proven" in alone


def test_a_hidden_unstable_mode_is_named_not_called_gamma_impossible() -> None:
    report = {
        "verdict": "refuted",
        "summary": "",
        "tests": [{"name": "l2_gain", "status": "refuted", "gamma": 2.0, "gamma_min": None}],
        "frozen": {"stable": False, "unstable": True, "at": {"theta": 2.0}, "hinf": None},
    }
    line = verdict_line(report).plain
    assert "impossible" not in line and "unstable at frozen (theta=2)" in line


def test_a_refuted_row_prints_no_positive_margin() -> None:
    rows = [
        {"name": "a", "conditions": "vertex", "status": "refuted", "margin": 4.28e-10},
        {"name": "b", "conditions": "vertex", "status": "refuted", "margin": -0.5},
        {"name": "c", "conditions": "vertex", "status": "certified", "margin": 0.0174},
    ]
    text = _text(lambda c: c.print(summary_table(rows)))
    assert "4.28e-10" not in text and "margin -0.5" in text and "margin 0.0174" in text


def test_the_rate_tables_round_certified_bounds_up_and_print_none_for_the_rest() -> None:
    report = {
        "rate_bounded": {
            "rates_text": "|dE/dt| ≤ 1/s",
            "tests": [
                {
                    "name": "l2_gain.rate_bounded",
                    "lyapunov": "affine",
                    "status": "certified",
                    "gamma": 1.62701,
                    "theorem": "T",
                    "message": "m",
                },
                {
                    "name": "lq_cost.rate_bounded",
                    "lyapunov": "affine",
                    "status": "inconclusive",
                    "cost_bound": 0.0,
                    "theorem": "T",
                    "message": "m",
                },
            ],
        },
        "rate_sweep": {
            "points": [
                {
                    "scale": 1.0,
                    "rates_text": "x",
                    "status": "certified",
                    "gamma": 1.62701,
                    "cells": 3,
                },
                {
                    "scale": 2.0,
                    "rates_text": "x",
                    "status": "inconclusive",
                    "gamma": 0.0,
                    "cells": 3,
                },
            ]
        },
    }
    text = _text(lambda c: render_rates(report, c))
    assert "1.628" in text and "1.627" not in text  # up, as the verdict line's γ_min
    # an inconclusive row's γ = 0 is not a bound: its γ / β cell is empty
    rows = [line for line in text.splitlines() if "inconclusive" in line]
    assert len(rows) == 2 and all(re.search(r"inconclusive\W+–", line) for line in rows)


def test_the_rate_sweep_plot_of_a_flat_gamma_has_plain_tick_labels() -> None:
    import matplotlib

    from lpvtool.render.rates import rate_sweep_figure

    sweep = {
        "points": [
            {"scale": s, "status": "certified", "gamma": 0.2000001 + 1e-9 * k}
            for k, s in enumerate((0.0, 0.5, 1.0, 2.0))
        ]
        + [{"scale": "inf", "status": "certified", "gamma": 0.2000001}],
        "frozen_lower_bound": 0.2000001,
    }
    with matplotlib.rc_context({"svg.fonttype": "none"}):
        svg = rate_sweep_figure(sweep, fmt="svg").decode()
    assert "+2.000001" not in svg and "×10" not in svg and "1e−7" not in svg
    assert "0.21" in svg and "0.19" in svg  # round ticks of a ±5 % window
