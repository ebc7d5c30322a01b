"""Simulation output as the paper's Section 4 shows it (issue 9).

The transient is visible (zoom column, log time), the controllers of Figs. 9–11 are
overlaid, runs that cannot do what they are meant to are warned about with the reason,
inputs that leave their declared range get limits and a warning, the CSV carries units,
references and controller states with one row per time, and no text leaves its axes.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.text import Text
from typer.testing import CliRunner

from lpvtool.cli import app
from lpvtool.cli.simulate import register
from lpvtool.errors import SpecError
from lpvtool.pipeline.run import prepare
from lpvtool.pipeline.simulate import simulate_spec
from lpvtool.render.plots import overlay_figure, render_plot, simulation_figure, zoom_windows
from lpvtool.report.build import csv_columns, simulation_report, trajectory_csv
from lpvtool.simulate.compare import overlays
from lpvtool.simulate.metrics import transient_end
from lpvtool.spec import SPEC_SCHEMA, load_spec, parse_spec

ROOT = Path(__file__).resolve().parents[2]
_BUCK = (ROOT / "specs" / "buck.yaml").read_text()
#: specs/buck.yaml up to its simulations, with its input_bounds {u: [0, 1]}.
BUCK = _BUCK[: _BUCK.index("\nsimulations:")]
UNITS = '  units: {t: s, v_c: V, i_L: A, u: "-", E: V, R: Ohm}\n'

if not any(c.name == "simulate" for c in app.registered_commands):
    register(app)

# Section 4.2's scenario (x(0) = 0, the steps at 5 ms), shortened to 6 ms.
STEPS = '{E: "15 - 2*step(t - 0.005)", R: "3 - step(t - 0.005)"}'
TRACKING = f"""
  tracking1:
    t_final: 0.006
    parameters: {STEPS}
    compare: [measured, estimated]
    controller: tracking1
    reference: {{x_d: [15, 5]}}
  tracking2:
    t_final: 0.006
    parameters: {STEPS}
    controller: tracking2
    reference: {{x_d: [15, 5]}}
  other:
    t_final: 0.006
    parameters: {STEPS}
    controller: tracking2
    reference: {{x_d: [12, 4]}}
"""
REGULATION = """
  regulation:
    t_final: 0.02
    x0: [10, 0.5]
    parameters: {E: 20, R: 1.5}
"""


def simulate(section: str, base: str = BUCK, names: list[str] | None = None):
    spec = parse_spec(base + "\nsimulations:\n" + UNITS + section, file="t.yaml")
    return simulate_spec(prepare(spec, spec.file), names=names)


@pytest.fixture(scope="module")
def tracking():
    return simulate(TRACKING)


@pytest.fixture(scope="module")
def regulation():
    (result,) = simulate(REGULATION)
    return result


def assert_no_text_spills(fig: Figure) -> None:
    """Every text inside its axes (annotations, tags) or at least inside the figure."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    figure_box = fig.bbox
    checked = 0
    for ax in fig.axes:
        for legend in ax.findobj(Legend):  # tags and the α legend: placed inside the axes
            box = legend.get_window_extent(renderer)
            assert ax.bbox.x0 - 1 <= box.x0 and box.x1 <= ax.bbox.x1 + 1, legend
            assert ax.bbox.y0 - 1 <= box.y0 and box.y1 <= ax.bbox.y1 + 1, legend
    # tick labels: only those matplotlib draws (ticks inside the view interval)
    drawn, ticks = [], set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                ticks.update({id(tick.label1), id(tick.label2)})
                loc = tick.get_loc()
                if loc is not None and lo - 1e-9 * abs(hi - lo) <= loc <= hi + 1e-9 * abs(hi - lo):
                    drawn += [tick.label1, tick.label2]
    texts = [t for t in fig.findobj(Text) if id(t) not in ticks] + drawn
    for text in texts:
        if not text.get_visible() or not text.get_text().strip():
            continue
        box = text.get_window_extent(renderer)
        ax = text.axes
        outer = ax.bbox if ax is not None and text in ax.texts else figure_box
        assert outer.x0 - 1 <= box.x0 and box.x1 <= outer.x1 + 1, text.get_text()[:60]
        assert outer.y0 - 1 <= box.y0 and box.y1 <= outer.y1 + 1, text.get_text()[:60]
        checked += 1
    assert checked > 20


# ---------------------------------------------------------------------------
# the time axis shows the transient


def test_transient_end_of_an_exponential() -> None:
    t = np.linspace(0.0, 1.0, 100001)
    tau = 0.01
    end = transient_end(t, np.exp(-t / tau), until=1.0)
    # |y − y(1)| ≤ 2 % of the range from t = τ ln 50 on
    assert end == pytest.approx(tau * math.log(50.0), rel=1e-3)
    assert transient_end(t, np.ones_like(t), until=1.0) == 0.0


def test_zoom_column_covers_the_regulation_transient(regulation) -> None:
    T = regulation.scenario.t_final
    windows = zoom_windows(regulation)
    assert windows is not None and len(windows) == 3
    ends = [
        max(transient_end(r.t, y, until=T) for r in regulation.runs for y in [col(r)])
        for col in (lambda r: r.x[:, 0], lambda r: r.x[:, 1], lambda r: r.u[:, 0])
    ]
    for w, end in zip(windows, ends, strict=True):
        assert end < w <= 0.25 * T
    assert zoom_windows(regulation, "off") is None
    assert zoom_windows(regulation, 0.001) == [0.001] * 3
    fig = simulation_figure(regulation)
    zoomed = [ax for ax in fig.axes if ax.get_title(loc="left").startswith("zoom")]
    assert len(zoomed) == 3
    assert all(ax.get_xlim()[1] == pytest.approx(w) for ax, w in zip(zoomed, windows, strict=True))
    assert not [ax for ax in simulation_figure(regulation, zoom="off").axes if ax.get_title("left")]
    log = simulation_figure(regulation, time="log")
    assert log.axes[0].get_xscale() == "log" and log.axes[0].get_xlim()[0] > 0


def test_no_zoom_when_the_transient_fills_the_window(tracking) -> None:
    # LPV control 1 takes about 2 ms of the 6 ms: the full window already shows it
    assert zoom_windows(tracking[0]) is None


# ---------------------------------------------------------------------------
# one figure overlays the controllers of Figs. 9–11


def test_overlay_groups_lpv_controls_1_2_and_the_proposed_one(tracking) -> None:
    (group,) = overlays(tracking)  # 'other' has another reference
    assert group.scenarios == ("tracking1", "tracking2")
    assert [label.split(" (")[0] for label in group.labels] == [
        "LPV control 1",
        "proposed LPV control",
        "LPV control 2",
    ]
    fig = overlay_figure(tracking, group)
    lines = [ln for ln in fig.axes[0].get_lines() if np.size(ln.get_xdata()) > 2]
    assert len(lines) == 3  # v_c of the three controllers in one panel
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert all(label in legend for label in group.labels)
    assert_no_text_spills(fig)
    report = simulation_report(tracking, "t.yaml")
    assert report["overlays"][0]["scenarios"] == ["tracking1", "tracking2"]
    assert [r["label"] for r in report["overlays"][0]["runs"]] == list(group.labels)


# ---------------------------------------------------------------------------
# runs that cannot do what they are meant to


def test_estimated_lpv_control_1_is_warned_with_the_reason(tracking) -> None:
    measured, estimated = tracking[0].runs
    assert measured.goal is not None and measured.goal.met is True
    assert "goal" not in measured.flags
    assert estimated.goal is not None and estimated.goal.met is False
    assert estimated.goal.failed == ("v_c", "i_L") and "goal" in estimated.flags
    (text,) = [w for w in estimated.warnings if "does not track" in w]
    assert "v_c never approaches 15 V" in text
    assert "B_i = 0" in text and "vertex 1 (E=0" in text and "eq. (28)" in text
    run = simulation_report(tracking, "t.yaml")["scenarios"][0]["runs"][1]
    assert run["goal"]["met"] is False and run["goal"]["failed"] == ["v_c", "i_L"]
    assert run["goal"]["closest_relative"]["v_c"] > 0.9  # never got near 15 V
    assert "goal" in run["flags"]
    fig = simulation_figure(tracking[0])
    tags = [t.get_text() for ax in fig.axes for lg in ax.findobj(Legend) for t in lg.get_texts()]
    assert "⚠ estimated: does not reach its reference" in tags
    above = [t.get_text() for t in fig.findobj(Text) if "does not track" in t.get_text()]
    assert above and "Why:" in above[0]
    assert_no_text_spills(fig)


def test_regulation_and_an_admissible_tracking_meet_their_goal(regulation) -> None:
    (result,) = simulate(
        "  ok:\n    t_final: 0.01\n    parameters: {E: 30, R: 2}\n"
        "    controller: tracking2\n    reference: {x_d: [12, 6]}\n    saturation: [0, 1]\n"
    )
    (run,) = result.runs
    assert run.goal is not None and run.goal.met and run.goal.goal == "track"
    assert all(r.goal is not None and r.goal.met for r in regulation.runs)


def test_the_simulate_table_shows_the_flags(tmp_path: Path) -> None:
    path = tmp_path / "buck.yaml"
    path.write_text(BUCK + "\nsimulations:\n" + UNITS + TRACKING)
    args = ["simulate", str(path), "-s", "tracking1"]
    out = CliRunner().invoke(app, args, env={"COLUMNS": "200"})
    assert out.exit_code == 0, out.output
    assert "goal, u-range" in out.stdout and "x does not reach its target" in out.stdout
    assert "does not track the reference" in out.stderr


# ---------------------------------------------------------------------------
# inputs that leave their declared range


def test_input_bounds_warn_and_draw_limits(tracking) -> None:
    (run,) = tracking[1].runs  # LPV control 2: u_d − K(x − x_d) starts at 6.79
    assert run.input_range is not None and run.input_range.left == (True,)
    assert run.input_range.maximum[0] == pytest.approx(6.79, abs=0.01)
    assert "u-range" in run.flags
    (text,) = [w for w in run.warnings if "declared range" in w]
    assert "u leaves its declared range [0, 1] (up to 6.79" in text and "saturation" in text
    report = simulation_report(tracking, "t.yaml")["scenarios"][1]
    assert report["settings"]["input_bounds"] == [[0.0, 1.0]]
    assert report["runs"][0]["input_range"]["u"]["left_range"] is True
    fig = simulation_figure(tracking[1])
    u_axes = fig.axes[2]
    limits = {ln.get_ydata()[0] for ln in u_axes.get_lines() if np.size(ln.get_ydata()) == 2}
    assert {0.0, 1.0} <= limits
    assert_no_text_spills(fig)


def test_a_saturated_run_stays_in_range() -> None:
    (result,) = simulate(
        "  sat:\n    t_final: 0.004\n    parameters: {E: 15, R: 3}\n    controller: tracking2\n"
        "    reference: {x_d: [15, 5]}\n    saturation: {u: [0, 1]}\n"
    )
    (run,) = result.runs
    assert run.input_range is not None and run.input_range.left == (False,)
    assert not [w for w in run.warnings if "declared range" in w]


@pytest.mark.parametrize(
    ("text", "path", "words"),
    [
        ("{v: [0, 1]}", "input_bounds.v", "unknown input 'v'"),
        ("{u: [1, 0]}", "input_bounds.u", "lower < upper"),
        ("{u: [0, one]}", "input_bounds.u[1]", "unknown name 'one'"),
        ("7", "input_bounds", "expected [lower, upper]"),
    ],
)
def test_bad_input_bounds_are_located(text: str, path: str, words: str) -> None:
    spec_text = re.sub(r"input_bounds:[^\n]*", f"input_bounds: {text}", BUCK)
    with pytest.raises(SpecError) as info:
        parse_spec(spec_text, file="b.yaml")
    assert info.value.path == path and words in str(info.value)
    assert info.value.line == 19 and info.value.column is not None


def test_input_bounds_in_the_spec_and_the_schema() -> None:
    spec = load_spec(ROOT / "specs" / "buck.yaml")
    for scenario in spec.simulations:
        assert scenario.input_bounds is not None
        assert [b.tolist() for b in scenario.input_bounds] == [[0.0], [1.0]]
    assert "input_bounds" in SPEC_SCHEMA["properties"]
    validator = jsonschema.Draft202012Validator(SPEC_SCHEMA)
    validator.validate({**_minimal(), "input_bounds": {"u": [0, None]}})
    with pytest.raises(jsonschema.ValidationError):
        validator.validate({**_minimal(), "input_bounds": {"u": [0]}})
    # open sides: null
    half = re.sub(r"input_bounds:[^\n]*", "input_bounds: {u: [0, null]}", BUCK)
    (scenario,) = parse_spec(half + "\nsimulations:\n" + REGULATION, file="h.yaml").simulations
    assert scenario.input_bounds is not None and scenario.input_bounds[1][0] == math.inf


def _minimal() -> dict[str, object]:
    return {
        "name": "m",
        "parameters": {"a": [0, 1]},
        "states": ["x"],
        "inputs": ["u"],
        "model": {"A": [[-1]], "B": [[1]]},
        "design": {"method": "lqr"},
    }


# ---------------------------------------------------------------------------
# the CSV


def rows_of(text: str) -> tuple[list[str], np.ndarray]:
    lines = text.splitlines()
    return lines[0].split(","), np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])


def test_csv_has_units_references_and_controller_states(tracking) -> None:
    measured, estimated = tracking[0].runs
    header, rows = rows_of(trajectory_csv(tracking[0], measured))
    assert header[:6] == ["t [s]", "v_c [V]", "i_L [A]", "u [-]", "E [V]", "R [Ohm]"]
    assert header[10:12] == ["x_d.v_c [V]", "x_d.i_L [A]"]
    assert header[12:] == [f"xi_{i}.{s}" for i in range(1, 5) for s in ("v_c", "i_L")]
    assert np.all(rows[:, 10] == 15.0) and np.all(rows[:, 11] == 5.0)
    assert np.allclose(rows[-1, 12:], measured.controller_states[-1])
    header, _ = rows_of(trajectory_csv(tracking[0], estimated))
    assert header[-1] == "loop_4.i_L [A]" and header == csv_columns(tracking[0], estimated)
    header, rows = rows_of(trajectory_csv(tracking[1], tracking[1].runs[0]))
    assert header[-1] == "u_d.u [-]"
    # eq. (34): u_d = v_d / E, 15/15 before the step and 15/13 after it
    assert rows[0, -1] == pytest.approx(1.0) and rows[-1, -1] == pytest.approx(15 / 13)


def test_csv_has_one_row_per_time_the_right_limit_at_a_step(tracking) -> None:
    run = tracking[1].runs[0]
    assert np.count_nonzero(np.diff(run.t) == 0) >= 1  # the trajectory keeps both limits
    header, rows = rows_of(trajectory_csv(tracking[1], run))
    assert np.all(np.diff(rows[:, 0]) > 0)
    at = np.flatnonzero(rows[:, 0] == 0.005)
    assert at.size == 1 and rows[at[0], header.index("E [V]")] == 13.0  # step(0) = 1


def test_csv_names_the_integral_states_of_lpv_control_3() -> None:
    (result,) = simulate(
        "  t3:\n    t_final: 0.5\n    parameters: {E: 15, R: 3}\n    controller: tracking3\n"
        "    reference: {x_d: [15, 5]}\n"
    )
    header = csv_columns(result, result.runs[0])
    assert header[-2:] == ["x_o.v_c [V·s]", "x_o.i_L [A·s]"]


# ---------------------------------------------------------------------------
# the command line


def test_cli_overlay_zoom_and_time_options(tmp_path: Path) -> None:
    short = "t_final: 0.001, parameters: {E: 15, R: 3}, reference: {x_d: [15, 5]}"
    path = tmp_path / "buck.yaml"
    path.write_text(
        BUCK + "\nsimulations:\n" + UNITS + f"  a: {{controller: tracking1, {short}}}\n"
        f"  b: {{controller: tracking2, {short}}}\n"
    )
    runner = CliRunner()
    plot = tmp_path / "fig.png"
    ok = runner.invoke(app, ["simulate", str(path), "--plot", str(plot), "--json"])
    assert ok.exit_code == 0, ok.output
    assert (tmp_path / "fig_overlay_a_b.png").read_bytes().startswith(b"\x89PNG")
    assert json.loads(ok.stdout)["overlays"][0]["scenarios"] == ["a", "b"]
    none = tmp_path / "none" / "f.svg"
    none.parent.mkdir()
    args = ["simulate", str(path), "--plot", str(none), "--zoom", "0.0002"]
    off = runner.invoke(app, [*args, "--no-overlay", "--time", "log"])
    assert off.exit_code == 0, off.output
    assert sorted(p.name for p in none.parent.iterdir()) == ["f_a.svg", "f_b.svg"]
    bad = runner.invoke(app, ["simulate", str(path), "--zoom", "soon"])
    assert bad.exit_code == 2 and "--zoom soon" in bad.stderr
    bad = runner.invoke(app, ["simulate", str(path), "--time", "sqrt"])
    assert bad.exit_code == 2 and "linear or log" in bad.stderr


def test_a_stop_near_the_end_is_annotated_inside_the_axes(tmp_path: Path) -> None:
    # R reaches 0 at t ≈ 0.032 of 0.034: the 'singular plant' note sits at the right edge
    (result,) = simulate(
        "  late:\n    t_final: 0.034\n    x0: [10, 0.5]\n"
        '    parameters: {E: 20, R: "1 + 1.3*sin(40*pi*t)"}\n'
    )
    (run,) = result.runs
    assert run.stopped is not None and run.t_end > 0.9 * result.scenario.t_final
    fig = simulation_figure(result)
    notes = [t for t in fig.axes[0].texts if "singular plant" in t.get_text()]
    assert notes and notes[0].get_ha() == "right"
    assert_no_text_spills(fig)
    assert render_plot(result, "svg").lstrip().startswith(b"<?xml")
