"""``check`` and ``simulate`` with ``input_bounds``: the test under actuator limits (issue 21)."""

from __future__ import annotations

from pathlib import Path

from cli_helpers import assert_bad_input, flat, run, strict_json

SPEC = Path(__file__).parent.parent / "data" / "actuator" / "buck_tracking.yaml"


def test_check_reports_the_region_beside_the_verdict(tmp_path):
    out = tmp_path / "r.json"
    result = run("check", SPEC, "-o", out)
    assert result.exit_code == 0, result.output
    text = flat(result.stdout)
    assert "actuator limits, tracking2 (x_d = [15, 5]): certified" in text
    assert "x0 of far: OUTSIDE" in text and "x0 of tracking: inside" in text
    part = strict_json(out.read_text())["actuator_limits"]
    tracking = next(r for r in part["regions"] if r["scenarios"])
    assert tracking["status"] == "certified"
    assert tracking["verification"]["invariance"]["verified"]
    assert tracking["verification"]["input_limits"]["verified"]
    assert tracking["solver_claim"]["status"]  # the claim, kept apart from our checks
    assert 0 < tracking["size"]["volume_ratio"] < 1
    assert part["regions"][0]["status"] == "not_applicable"  # regulation: u_eq = 0 on its limit
    # far's x0 is outside the LQR gains' region: synthesis finds gains whose region holds both
    assert "gains whose region contains every x0: found and certified" in text
    syn = tracking["synthesis"]
    assert syn["status"] == "certified" and max(syn["x0_levels"]) <= 1
    assert len(syn["gains"]) == 2  # one K_i per vertex


def test_simulate_notes_where_x0_lies(tmp_path):
    result = run("simulate", SPEC)
    assert result.exit_code == 0, result.output
    err = flat(result.stderr)
    assert "far: x0 starts outside the certified region under the actuator limits" in err
    assert "x0 lies inside the certified region" in flat(result.output)


def test_bounds_excluding_the_equilibrium_input_are_exit_2(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text(
        SPEC.read_text().replace("input_bounds: {u: [0, 1]}", "input_bounds: {u: [0, 0.5]}")
    )
    assert_bad_input(run("check", spec), "input_bounds.u", "does not contain the equilibrium input")


def test_state_bounds_name_unknown_state_is_exit_2(tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text(SPEC.read_text().replace("i_L: [0, 10]}", "i_X: [0, 10]}"))
    assert_bad_input(run("check", spec), "state_bounds")


def test_export_names_the_region_in_its_identity_block(tmp_path):
    result = run("export", SPEC, "--format", "python", "-o", tmp_path)
    assert result.exit_code == 0, result.output
    text = (tmp_path / "buck_tracking_controller.py").read_text()
    assert "under limits   tracking2 (x_d = [15, 5]): certified, semi-axes" in text
    assert "def track(theta, x, x_d, u_d):" in text
