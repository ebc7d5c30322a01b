"""``lpvtool simulate``: closed-form checks, box exits, singular plants, files, CLI.

Each scenario is short so that the whole module runs in a few seconds. Specs are the
shipped ones with a ``simulations:`` section appended as text, so that the tests do
not depend on specs/buck.yaml staying as it is (one test loads that file).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from typer.testing import CliRunner

from lpvtool.cli import app
from lpvtool.cli.simulate import register
from lpvtool.design import design_at_vertices
from lpvtool.design.augment import augmented_model_vertices
from lpvtool.errors import SpecError
from lpvtool.pipeline.run import prepare
from lpvtool.pipeline.simulate import simulate_spec
from lpvtool.plant.model import build_model
from lpvtool.report.build import csv_columns, simulation_report, trajectory_csv
from lpvtool.simulate.closed_loop import assemble
from lpvtool.simulate.dynamics import Dynamics, plant_functions
from lpvtool.spec import load_spec, parse_spec

ROOT = Path(__file__).resolve().parents[2]
SPECS = ROOT / "specs"
# specs/buck.yaml without its own simulations section (the tests append theirs).
_FULL_BUCK = (SPECS / "buck.yaml").read_text()
BUCK_BOUNDED = _FULL_BUCK[: _FULL_BUCK.index("\nsimulations:")]
# ... and without its input_bounds, for the tests that are not about them
BUCK_TEXT = re.sub(r"\ninput_bounds:[^\n]*", "", BUCK_BOUNDED)
assert BUCK_TEXT != BUCK_BOUNDED
MASS_TEXT = (SPECS / "mass_spring.yaml").read_text()

if not any(c.name == "simulate" for c in app.registered_commands):
    register(app)  # what cli.py will do; until then the tests add the command themselves


def scenarios(base: str, section: str, name: str = "test.yaml"):
    text = base + "\nsimulations:\n" + section
    spec = parse_spec(text, file=name)
    return spec, {s.name: s for s in spec.simulations}


def run(spec, name: str):
    (result,) = simulate_spec(prepare(spec, spec.file), names=[name])
    return result


def run_one(base: str, section: str):
    spec, found = scenarios(base, section)
    (sc,) = found.values()
    return spec, run(spec, sc.name)


# ---------------------------------------------------------------------------
# closed-form results


@pytest.mark.parametrize("method", ["LSODA", "Radau"])
def test_example1_closed_loop_is_lti_and_matches_expm(method: str) -> None:
    # K(θ) = [m − θ, 2m − b] makes A(θ) − B K(θ) = [[0, 1], [−1, −2]] for every θ(t).
    _, result = run_one(
        MASS_TEXT,
        f"""
  lti:
    t_final: 8
    x0: [1, -0.5]
    parameters: {{theta: "2 + 0.9*sin(3*t)"}}
    method: {method}
    rtol: 1e-10
    atol: 1e-12
""",
    )
    (run,) = result.runs
    assert run.stopped is None and not result.all_warnings
    A_cl = np.array([[0.0, 1.0], [-1.0, -2.0]])
    exact = np.array([scipy.linalg.expm(A_cl * t) @ np.array([1.0, -0.5]) for t in run.t])
    assert np.max(np.abs(run.x - exact)) < 1e-6
    # and u = −K(θ(t)) x with the measured θ
    theta = 2 + 0.9 * np.sin(3 * run.t)
    assert np.allclose(run.u[:, 0], -((2 - theta) * run.x[:, 0] + 3.5 * run.x[:, 1]), atol=1e-9)


def test_tracking2_reaches_an_admissible_x_d() -> None:
    # 0 = A x_d + B u_d is solvable iff i_d = v_d / R: x_d = [12, 6] at R = 2, u_d = v_d / E.
    _, result = run_one(
        BUCK_TEXT,
        """
  track:
    t_final: 0.01
    parameters: {E: 30, R: 2}
    controller: tracking2
    reference: {x_d: [12, 6]}
    rtol: 1e-9
    atol: 1e-11
""",
    )
    (run,) = result.runs
    assert not result.all_warnings
    assert np.allclose(run.x[-1], [12.0, 6.0], atol=1e-6)
    assert run.u[-1, 0] == pytest.approx(12.0 / 30.0, rel=1e-6)  # eq. (34)
    assert np.allclose(run.metrics.steady_state_error, 0.0, atol=1e-6)


def test_tracking2_warns_when_x_d_is_not_a_steady_state() -> None:
    _, result = run_one(
        BUCK_TEXT,
        """
  track:
    t_final: 0.005
    parameters: {E: 30, R: 2}
    controller: tracking2
    reference: {x_d: [15, 5]}
""",
    )
    (warning,) = result.all_warnings
    assert "no exact u_d" in warning and "least-squares" in warning
    assert abs(result.runs[0].x[-1, 0] - 15.0) > 0.1


def test_box_exit_times_match_the_analytic_crossings() -> None:
    # θ = 2 + 1.5 sin t leaves [1, 3] where sin t = ±2/3.
    _, result = run_one(
        MASS_TEXT,
        """
  box:
    t_final: 10
    x0: [1, 0]
    parameters: {theta: "2 + 1.5*sin(t)"}
""",
    )
    (run,) = result.runs
    a = math.asin(2 / 3)
    exact = [a, math.pi - a, math.pi + a, 2 * math.pi - a, 2 * math.pi + a, 3 * math.pi - a]
    assert np.allclose(run.crossing_times, exact, atol=1e-6)
    assert np.allclose(np.ravel(run.box_intervals), exact, atol=1e-6)
    assert not any("scanning" in note for note in run.notes)  # solve_ivp's events found them
    assert run.metrics.time_outside_box == pytest.approx(3 * (math.pi - 2 * a), abs=1e-6)
    (warning,) = result.all_warnings
    assert "leaves the parameter box" in warning and "not cover" in warning
    # the measured α uses θ clipped to the box outside it
    inside = (run.theta[:, 0] >= 1) & (run.theta[:, 0] <= 3)
    assert np.all(run.alpha >= 0) and np.allclose(run.alpha.sum(axis=1), 1)
    assert np.allclose(run.alpha[run.theta[:, 0] > 3], [0.0, 1.0])
    assert inside.any() and (~inside).any()


def test_nearest_equals_measured_at_a_vertex() -> None:
    # θ fixed at vertex 4 (E=40, R=3): x_4(t) = x(t), so α_4 = 1 (Prop. 3.3) and, once the
    # tie at t = 0 (all vertex loops start at x0) goes to vertex 4, α is e_4 for all t.
    _, result = run_one(
        BUCK_TEXT,
        """
  vertex:
    t_final: 0.005
    x0: [10, 0.5]
    parameters: {E: 40, R: 3}
    compare: [measured, nearest]
    initial_vertex: 4
    samples: 401
    rtol: 1e-10
    atol: 1e-12
""",
    )
    measured, nearest = result.runs
    assert np.allclose(measured.alpha, [0, 0, 0, 1]) and np.allclose(nearest.alpha, [0, 0, 0, 1])
    assert nearest.alpha_estimate is not None
    assert np.allclose(nearest.alpha_estimate[:, 3], 1.0, atol=1e-9)
    assert np.array_equal(measured.t, nearest.t)  # samples: the same 401 output times
    assert np.max(np.abs(measured.x - nearest.x)) < 1e-6
    assert np.max(np.abs(measured.u - nearest.u)) < 1e-6


def test_the_estimate_can_lock_onto_a_wrong_vertex() -> None:
    # Same scenario, ties to vertex 1 (E=0, K_1 = 0): the plant then follows vertex 3's
    # open loop, which eq. (29) reads as "nearest" for ever. Reported, not hidden.
    _, result = run_one(
        BUCK_TEXT,
        """
  vertex:
    t_final: 0.005
    x0: [10, 0.5]
    parameters: {E: 40, R: 3}
    scheduling: nearest
""",
    )
    (run,) = result.runs
    assert np.allclose(run.alpha[-1], [0, 0, 1, 0])
    assert any("vertices [1, 3]" in note for note in run.notes)


def test_step_switches_theta_exactly_at_the_breakpoint() -> None:
    _, result = run_one(
        BUCK_TEXT,
        """
  steps:
    t_final: 0.01
    parameters: {E: "15 - 2*step(t - 0.005)", R: "3 - step(t - 0.005)"}
    controller: tracking1
    reference: {x_d: [15, 5]}
""",
    )
    (run,) = result.runs
    at = np.flatnonzero(run.t == 0.005)
    assert at.size == 2  # left and right limit, integration restarted there
    assert np.allclose(run.theta[at], [[15, 3], [13, 2]])
    assert run.stats.segments == 2
    assert any("Hurwitz at every vertex" in note for note in result.notes)


# ---------------------------------------------------------------------------
# singular plants


def test_singular_plant_stops_cleanly_with_the_reason() -> None:
    # R = 1 + 1.3 sin(40πt) reaches 0 where sin(40πt) = −1/1.3.
    _, result = run_one(
        BUCK_TEXT,
        """
  singular:
    t_final: 0.05
    x0: [10, 0.5]
    parameters: {E: "20 + 18*sin(40*pi*t)", R: "1 + 1.3*sin(40*pi*t)"}
""",
    )
    (run,) = result.runs
    t_star = (math.pi + math.asin(1 / 1.3)) / (40 * math.pi)
    assert run.stopped is not None
    assert f"{t_star:.6g}"[:7] in run.stopped
    assert "R = 0" in run.stopped and "A[0][0] = -1/(R*C)" in run.stopped
    assert run.t_end < t_star and run.t_end == pytest.approx(t_star, abs=1e-6)
    for array in (run.t, run.x, run.u, run.theta, run.alpha, run.controller_states):
        assert np.all(np.isfinite(array))
    assert any("singular" in w for w in result.all_warnings)
    json.dumps(simulation_report([result], "x.yaml"), allow_nan=False)


def test_singular_at_t0_returns_the_initial_point() -> None:
    # The paper's literal R(t) = 1.3 sin(40πt) is 0 at t = 0.
    _, result = run_one(
        BUCK_TEXT,
        """
  literal:
    t_final: 0.05
    x0: [10, 0.5]
    parameters: {E: "18*sin(40*pi*t)", R: "1.3*sin(40*pi*t)"}
    plant: true
""",
    )
    (run,) = result.runs
    assert run.t.tolist() == [0.0] and run.stopped is not None
    assert np.all(np.isfinite(run.u)) and np.allclose(run.x[0], [10, 0.5])


# ---------------------------------------------------------------------------
# internals: analytic Jacobian and the vectorised output law


SECTIONS = {
    "estimated": "compare: [estimated], alpha: normalised",
    "raw": "compare: [estimated], alpha: raw",
    "tracking2": "compare: [estimated], controller: tracking2, reference: {x_d: [15, 5]}",
    "tracking1": "compare: [measured], controller: tracking1, reference: {x_d: [15, 5]}, "
    "saturation: [0, 0.5]",
    "tracking3": "compare: [estimated], controller: tracking3, reference: {x_d: [15, 5]}, "
    "alpha: raw",
}


@pytest.mark.parametrize("kind", sorted(SECTIONS))
def test_analytic_jacobian_and_output_law(kind: str) -> None:
    spec, found = scenarios(
        BUCK_TEXT,
        f"  s: {{t_final: 0.01, parameters: {{E: '20 + 18*sin(40*pi*t)', R: 2}}, "
        f"{SECTIONS[kind]}}}\n",
    )
    sc = found["s"]
    model = build_model(spec)
    gains = design_at_vertices(model, spec.design)  # fmt: skip
    mode = sc.scheduling[0]
    system = assemble(model, gains, spec.design, sc, mode)
    dyn = Dynamics(model, system, sc, mode, plant_functions(model))
    rng = np.random.default_rng(1)
    size = model.polytope.n_vertices and 2 + system.F.shape[0]
    for _ in range(3):
        s = rng.normal(size=size) * 0.3 + np.r_[3.0, 1.0, np.zeros(size - 2)]
        t = float(rng.uniform(0, 0.01))
        J = dyn.jac(t, s)
        fd = np.zeros_like(J)
        for k in range(size):
            h = 1e-7 * max(1.0, abs(s[k]))
            e = np.zeros(size)
            e[k] = h
            fd[:, k] = (dyn.fun(t, s + e) - dyn.fun(t, s - e)) / (2 * h)
        assert np.max(np.abs(J - fd)) <= 1e-6 * max(1.0, np.max(np.abs(J)))
        # the batch output law gives the u that the right-hand side integrates
        u = dyn.signals(np.array([t]), s[None, :])["u"][0]
        T = dyn.at(t)
        assert T.A is not None and T.B is not None
        dx = T.A @ s[:2] + T.B @ u + system.E_pz @ s[2:]
        assert np.allclose(dyn.fun(t, s)[:2], dx, rtol=1e-10, atol=1e-8)


def test_augmented_vertices_have_the_structure_of_eq35() -> None:
    model = build_model(load_spec(SPECS / "buck.yaml"))
    aug = augmented_model_vertices(model, 1e-3)
    A = model.at_vertices("A")
    assert aug.A.shape == (4, 4, 4) and aug.B.shape == (4, 4, 1)
    assert np.allclose(aug.A[:, :2, 2:], -np.eye(2)) and np.allclose(
        aug.A[:, 2:, :2], 1e-3 * np.eye(2)
    )
    assert np.allclose(aug.A[:, 2:, 2:], A) and np.allclose(aug.B[:, :2], 0)
    assert aug.K_o.shape == (4, 1, 2) and aug.K.shape == (4, 1, 2)
    for i in range(4):
        closed = aug.A[i] - aug.B[i] @ aug.gains.K[i]
        assert np.max(np.linalg.eigvals(closed).real) < 0
    # The ε-only integrator directions (poles near −5e-9 against ‖A_cl‖ ≈ 2e5) pass the
    # design's absolute Hurwitz tolerance now (issue 13, item 5): no relaxed retry, no note.
    assert not aug.notes


# ---------------------------------------------------------------------------
# bad input


@pytest.mark.parametrize(
    ("section", "expected"),
    [
        ("  a: {t_final: 1, parameters: {theta: 2}, controler: regulation}\n", "did you mean"),
        ("  a: {t_final: 1, parameters: {theta: \"__import__('os')\"}}\n", "parameters.theta"),
        ('  a: {t_final: 1, parameters: {theta: "2 + t.real"}}\n', "not allowed"),
        ("  a: {t_final: 1, parameters: {}}\n", "missing theta"),
        ("  a: {t_final: 1, parameters: {theta: 2}, scheduling: guessed}\n", "expected one of"),
        ("  a: {t_final: 1, parameters: {theta: 2}, controller: tracking2}\n", "needs reference"),
        ("  a: {t_final: -1, parameters: {theta: 2}}\n", "t_final > 0"),
        ("  a: {t_final: 1, parameters: {theta: 2}, x0: [1]}\n", "expected 2 numbers"),
        ("  a: {t_final: 1, parameters: {theta: 2}, rtol: 1e-300}\n", "rtol ≥ 2.22e-14"),
        ("  a: {t_final: 1, parameters: {theta: 2}, atol: -1e-9}\n", "atol > 0"),
    ],
)
def test_bad_scenarios_name_the_key_path(section: str, expected: str) -> None:
    with pytest.raises(SpecError) as info:
        scenarios(MASS_TEXT, section)
    message = str(info.value)
    assert expected in message and "simulations.a" in message
    assert "test.yaml:" in message  # the line number from re-composing the YAML


def test_tracking1_needs_an_lqr_design() -> None:
    spec, found = scenarios(
        MASS_TEXT,
        "  a: {t_final: 1, parameters: {theta: 2}, controller: tracking1, "
        "reference: {x_d: [1, 0]}}\n",
    )
    with pytest.raises(SpecError, match="design.method: lqr"):
        run(spec, found["a"].name)


# ---------------------------------------------------------------------------
# files and the command line


SHORT = """
  units: {v_c: V, i_L: A, u: "-", E: V, R: Ohm}
  first:
    t_final: 0.004
    x0: [10, 0.5]
    parameters: {E: "20 + 18*sin(400*pi*t)", R: "1.55 + 1.7*sin(400*pi*t)"}
    compare: [measured, estimated]
  second:
    t_final: 0.003
    parameters: {E: 30, R: 2}
    controller: tracking2
    reference: {x_d: [12, 6]}
"""


@pytest.fixture
def buck_file(tmp_path: Path) -> Path:
    path = tmp_path / "buck.yaml"
    path.write_text(BUCK_TEXT + "\nsimulations:\n" + SHORT)
    return path


def test_cli_writes_plots_csv_and_json(buck_file: Path, tmp_path: Path) -> None:
    runner = CliRunner()
    result = runner.invoke(
        app,
        ["simulate", str(buck_file), "--plot", str(tmp_path / "fig.png"), "--csv",
         str(tmp_path / "run.csv"), "--json"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert [s["name"] for s in report["scenarios"]] == ["first", "second"]
    first = report["scenarios"][0]
    assert first["runs"][0]["box"]["left_box"]  # R dips below 0.1
    metrics = first["runs"][0]["metrics"]
    assert set(metrics) >= {"peak_abs_u", "settling_time", "overshoot_percent",
                            "steady_state_error", "time_outside_box"}  # fmt: skip
    assert set(first["runs"][0]["solver"]) >= {"nfev", "njev", "nlu", "status", "message"}
    for name in ("fig_first.png", "fig_second.png"):
        data = (tmp_path / name).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 10_000
    header = "t [s],v_c [V],i_L [A],u [-],E [V],R [Ohm],alpha_1,alpha_2,alpha_3,alpha_4"
    loops = ",".join(f"loop_{i}.v_c [V],loop_{i}.i_L [A]" for i in range(1, 5))
    expected = {
        "run_first_measured.csv": header,
        "run_first_estimated.csv": f"{header},{loops}",
        "run_second.csv": f"{header},x_d.v_c [V],x_d.i_L [A],u_d.u [-]",
    }
    for name, head in expected.items():
        lines = (tmp_path / name).read_text().splitlines()
        assert lines[0] == head and len(lines) > 100
        assert all(len(line.split(",")) == head.count(",") + 1 for line in lines)
    assert "leaves the parameter box" in result.stderr


def test_cli_one_scenario_svg_and_bad_usage(buck_file: Path, tmp_path: Path) -> None:
    runner = CliRunner()
    svg = tmp_path / "one.svg"
    ok = runner.invoke(app, ["simulate", str(buck_file), "-s", "second", "--plot", str(svg)])
    assert ok.exit_code == 0, ok.output
    assert svg.read_text().lstrip().startswith("<?xml") and "second" in ok.stdout
    bad = runner.invoke(app, ["simulate", str(buck_file), "--plot", str(tmp_path / "x.jpg")])
    assert bad.exit_code == 2 and ".png or .svg" in bad.stderr
    missing = runner.invoke(app, ["simulate", str(buck_file), "-s", "secnd"])
    assert missing.exit_code == 2 and "did you mean 'second'" in missing.stderr


def test_csv_columns_follow_the_spec_names() -> None:
    spec, found = scenarios(MASS_TEXT, "  a: {t_final: 0.5, parameters: {theta: 2}}\n")
    result = run(spec, found["a"].name)
    assert csv_columns(result) == ["t [s]", "z", "z_dot", "u", "theta", "alpha_1", "alpha_2"]
    text = trajectory_csv(result, result.runs[0])
    rows = np.loadtxt(text.splitlines()[1:], delimiter=",")
    assert rows.shape[1] == 7 and np.all(np.isfinite(rows))


def test_shipped_section4_spec_loads_and_parses() -> None:
    spec = load_spec(SPECS / "buck.yaml")
    found = spec.simulations
    assert [s.name for s in found] == [
        "regulation_paper", "regulation", "tracking1", "tracking2", "tracking3",
    ]  # fmt: skip
    by_name = {s.name: s for s in found}
    assert by_name["regulation"].scheduling == ("measured", "estimated")
    assert by_name["tracking3"].t_final == 20 and by_name["tracking3"].epsilon == 1e-3


# ---------------------------------------------------------------------------
# declared scheduling variables reach the controller (as in check)


def test_declared_scheduling_variables_schedule_the_controller() -> None:
    text = (SPECS / "buck_inv_r.yaml").read_text() + (
        "\nsimulations:\n  a: {t_final: 0.002, x0: [10, 0.5], parameters: {E: 20, R: 0.5},"
        " rtol: 1e-10, atol: 1e-12}\n"
    )
    spec = parse_spec(text, file="inv_r.yaml")
    prepared = prepare(spec, "inv_r.yaml")
    (result,) = simulate_spec(prepared)
    (run,) = result.runs
    # α of eq. (8) over the covering's box (E, rho = 1/R), not over (E, R)
    alpha = prepared.model.polytope.alpha(np.array([[20.0, 2.0]]))[0]
    assert result.parameters == ("E", "R") and len(result.vertex_labels) == 4
    assert np.allclose(run.alpha, alpha, atol=1e-12)
    on_r = build_model(spec).polytope.alpha(np.array([[20.0, 0.5]]))[0]
    assert not np.allclose(alpha, on_r, atol=1e-3)
    assert any("scheduled on (E, rho)" in note for note in result.notes)
    # the true plant A(θ), B(θ) under K(α) = Σ α_i K_i designed on the covering
    gains = design_at_vertices(prepared.model, spec.design)
    K = np.tensordot(alpha, gains.K, axes=1)
    plant = build_model(spec)
    theta = np.array([20.0, 0.5])
    A_cl = plant.evaluate("A", theta) - plant.evaluate("B", theta) @ K
    expected = scipy.linalg.expm(A_cl * run.t[-1]) @ np.array([10.0, 0.5])
    assert np.allclose(run.x[-1], expected, rtol=1e-6, atol=1e-8)
    report = simulation_report([result], "inv_r.yaml")
    assert report["vertices"] == list(prepared.model.polytope.labels)


# ---------------------------------------------------------------------------
# resource limits: refused up front, with the location (issue 13, item 10)


@pytest.mark.parametrize(
    ("extra", "key", "words"),
    [
        ("samples: 1000000000", "samples", "at most 1000000 samples"),
        ("max_step: 1.0e-12", "max_step", "more than the 1e+06 allowed"),
        ("x0: [1.0e308, 0]", "x0[0]", "expected |entries| ≤ 1e+150"),
        ("controller: tracking2, reference: {x_d: [1.0e200, 0]}", "reference.x_d[0]", "≤ 1e+150"),
    ],
)
def test_resource_limits_are_located_spec_errors(
    extra: str, key: str, words: str, tmp_path: Path
) -> None:
    section = f"  a: {{t_final: 1, parameters: {{theta: 2}}, {extra}}}\n"
    with pytest.raises(SpecError) as info:
        scenarios(MASS_TEXT, section)
    err = info.value
    assert err.path == f"simulations.a.{key}" and words in str(err)
    assert err.line is not None and err.column is not None
    path = tmp_path / "limits.yaml"
    path.write_text(MASS_TEXT + "\nsimulations:\n" + section)
    result = CliRunner().invoke(app, ["simulate", str(path), "--json"])
    assert result.exit_code == 2 and f"simulations.a.{key}" in result.stderr
    assert "Warning" not in result.stderr and ".py" not in result.stderr


def test_a_diverging_loop_stops_with_a_reason() -> None:
    # K = 0 on an unstable plant: the state grows until the divergence bound stops it.
    design = MASS_TEXT[MASS_TEXT.index("design:") :].split("\n\n")[0]
    text = MASS_TEXT.replace(design, "design:\n  method: gains\n  gains: [[[-5, 0]], [[-5, 0]]]")
    _, result = run_one(text, "  a: {t_final: 1000, x0: [1.0e100, 0], parameters: {theta: 2}}\n")
    (run,) = result.runs
    assert run.stopped is not None and "diverged" in run.stopped
    assert np.all(np.isfinite(run.x))
