"""``scheduling: nearest`` with real switching, the evaluation budget and ``--timeout``.

Issue 23, section 4: 1 s of a mass-spring simulation with ``nearest`` ran for 11
minutes (LSODA chattered on the nearest-vertex switch). Budgets here are counts;
the ``--timeout`` test uses a limit that no run can meet, so it does not depend on timing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lpvtool.cli import app
from lpvtool.errors import UsageError
from lpvtool.pipeline.run import prepare
from lpvtool.pipeline.simulate import simulate_spec
from lpvtool.simulate import MAX_EVALUATIONS, RunBudget
from lpvtool.simulate.dynamics import NEAREST_HYSTERESIS
from lpvtool.spec import parse_spec

# LQR gains differ between the two vertices, so the vertex loops of eq. (28) part and
# the nearest vertex (eq. 29) changes while θ(t) sweeps the box: real switching.
SWITCHING = """\
name: ms_nearest
constants: {m: 2, b: 0.5}
parameters:
  theta: [1, 3]
states: [z, z_dot]
inputs: [u]
model:
  A: [[0, 1], ["-theta/m", "-b/m"]]
  B: [[0], ["1/m"]]
design:
  method: lqr
  Q: identity
  R: 1
simulations:
  near:
    t_final: 1
    x0: [1, 0]
    parameters: {theta: "2 + sin(5*t)"}
    scheduling: nearest
"""


def _run(budget: RunBudget | None = None):
    spec = parse_spec(SWITCHING, file="ms_nearest.yaml")
    (result,) = simulate_spec(prepare(spec, spec.file), budget=budget)
    (run,) = result.runs
    return run


def test_nearest_switches_as_events_and_finishes_within_a_small_budget() -> None:
    # Before the fix this run did not finish (hours of chatter inside LSODA's steps).
    run = _run(RunBudget(max_evaluations=200_000))
    assert run.stopped is None and run.t[-1] == pytest.approx(1.0)
    assert np.all(np.isin(run.alpha, (0.0, 1.0))) and np.allclose(run.alpha.sum(axis=1), 1)
    held = np.argmax(run.alpha, axis=1)
    switches = int(np.count_nonzero(np.diff(held)))
    assert switches >= 2 and set(held) == {0, 1}
    # the rule: the vertex held is never farther than (1 − h)⁻¹ × the nearest one (+ ties)
    assert run.alpha_estimate is not None
    dist = 1.0 - run.alpha_estimate
    held_dist = dist[np.arange(held.size), held]
    slack = 1e-6 * (1.0 + np.abs(run.x).max(axis=1))
    assert np.all(held_dist * (1.0 - NEAREST_HYSTERESIS) <= dist.min(axis=1) + slack)
    assert any("hysteresis" in note for note in run.notes)


def test_a_run_over_its_evaluation_budget_stops_with_a_partial_trajectory() -> None:
    run = _run(RunBudget(max_evaluations=40))
    assert run.stopped is not None and "budget of 40" in run.stopped
    assert run.t[-1] < 1.0
    assert any("budget of 40" in w for w in run.warnings)


def test_a_stop_request_stops_the_run() -> None:
    run = _run(RunBudget(should_stop=lambda: True))
    assert run.stopped is not None and "time limit" in run.stopped


def test_the_budget_is_a_positive_count() -> None:
    with pytest.raises(UsageError):
        RunBudget(max_evaluations=0)
    assert RunBudget().max_evaluations == MAX_EVALUATIONS


def test_simulate_timeout_stops_the_runs_and_exits_3(tmp_path: Path) -> None:
    spec = tmp_path / "ms.yaml"
    spec.write_text(SWITCHING)
    # 1 ns: past before the first check (every 64 evaluations); no timing is assumed
    result = CliRunner().invoke(app, ["simulate", str(spec), "--timeout", "1e-9", "--json"])
    assert result.exit_code == 3, result.output
    assert "time limit" in result.stderr
    bad = CliRunner().invoke(app, ["simulate", str(spec), "--timeout", "0"])
    assert bad.exit_code == 2
    usage = CliRunner().invoke(app, ["simulate", "--help"], terminal_width=200)
    assert "--timeout" in usage.output and f"{MAX_EVALUATIONS:,}" in usage.output
