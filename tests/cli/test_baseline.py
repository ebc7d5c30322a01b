"""Regression baselines (issue 23 §1): the comparison, stale baselines, and the CLI.

- :func:`lpvtool.report.baseline.compare` fails a certified status that regresses, a
  γ_min that grows beyond the tolerance, a margin that shrinks beyond it, and a changed
  verdict; improvements are reported and pass.
- ``check --baseline`` exits 1 on a regression and 0 otherwise, refuses a stale or
  missing baseline (exit 2), and ``--update-baseline`` writes it whole.
- ``batch --baseline DIR`` does the same per spec, with a JUnit failure of its own.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
from cli_helpers import BASE, assert_bad_input, flat, run

from lpvtool.report.baseline import (
    baseline_document,
    baseline_report,
    compare,
    spec_sha256,
    staleness,
)

REPORT: dict[str, Any] = {
    "version": "0.1.0",
    "verdict": "certified",
    "tests": [
        {"name": "closed_loop_qs", "status": "certified", "margin": 0.5},
        {"name": "l2_gain", "status": "certified", "margin": 2.0, "gamma_min": 10.0},
        {"name": "lq_cost", "status": "inconclusive", "margin": None},
    ],
}


def changed(test: str, **fields: Any) -> dict[str, Any]:
    report = copy.deepcopy(REPORT)
    for t in report["tests"]:
        if t["name"] == test:
            t.update(fields)
    return report


def test_the_same_report_passes() -> None:
    result = compare(REPORT, REPORT)
    assert result.passed and not result.improvements
    assert "unchanged" in result.summary()


@pytest.mark.parametrize(
    ("new", "what"),
    [
        (changed("closed_loop_qs", status="inconclusive"), "status"),
        (changed("l2_gain", gamma_min=10.2), "gamma_min"),
        (changed("l2_gain", gamma_min=None), "gamma_min"),
        (changed("closed_loop_qs", margin=0.49), "margin"),
        ({**REPORT, "verdict": "inconclusive"}, "verdict"),
        ({**REPORT, "tests": REPORT["tests"][1:]}, "presence"),
    ],
)
def test_regressions_fail(new: dict[str, Any], what: str) -> None:
    result = compare(REPORT, new)
    assert not result.passed
    assert [c.what for c in result.regressions] == [what]


def test_changes_within_the_tolerance_pass() -> None:
    assert compare(REPORT, changed("l2_gain", gamma_min=10.09)).passed
    assert compare(REPORT, changed("closed_loop_qs", margin=0.496)).passed
    assert not compare(REPORT, changed("l2_gain", gamma_min=10.09), tolerance=0.001).passed


def test_improvements_are_reported_and_pass() -> None:
    new = changed("l2_gain", gamma_min=5.0)
    new = changed("lq_cost", status="certified", margin=1.0) | {"tests": new["tests"]}
    new["tests"][2].update(status="certified", margin=1.0)
    result = compare(REPORT, new)
    assert result.passed
    assert sorted(c.what for c in result.improvements) == ["gamma_min", "status"]
    assert "2 improvements" in result.summary()


def test_a_refuted_row_is_no_certified_regression() -> None:
    old = changed("lq_cost", status="refuted")
    assert compare(old, changed("lq_cost", status="inconclusive")).passed


def test_stale_baselines_say_why() -> None:
    doc = baseline_document(REPORT, spec_sha="a" * 64, version="0.1.0")
    assert baseline_report(doc) == REPORT
    assert staleness(doc, spec_sha="a" * 64, version="0.1.0") == []
    reasons = staleness(doc, spec_sha="b" * 64, version="0.2.0")
    assert len(reasons) == 2
    assert "another spec" in reasons[0] and "lpvtool 0.1.0" in reasons[1]
    assert staleness(REPORT, spec_sha="b" * 64, version="0.1.0") == []  # a bare report
    with pytest.raises(ValueError, match="not a baseline"):
        baseline_report({"verdict": "certified"})


@pytest.fixture
def spec(tmp_path: Path) -> Path:
    path = tmp_path / "ms.yaml"
    path.write_text(BASE)
    return path


def check(spec: Path, *args: object) -> Any:
    return run("check", spec, "--grid", 3, "-q", *args)


def test_check_records_then_compares(spec: Path, tmp_path: Path) -> None:
    baseline = tmp_path / "ms.baseline.json"
    result = check(spec, "--baseline", baseline, "--update-baseline")
    assert result.exit_code == 0, result.output
    document = json.loads(baseline.read_text())
    assert document["spec_sha256"] == spec_sha256(spec.read_bytes())
    assert document["report"]["tests"]
    result = check(spec, "--baseline", baseline)
    assert result.exit_code == 0, result.output
    assert "unchanged" in flat(result.stderr)


def test_check_fails_on_a_regression(spec: Path, tmp_path: Path) -> None:
    baseline = tmp_path / "ms.baseline.json"
    assert check(spec, "--baseline", baseline, "--update-baseline").exit_code == 0
    document = json.loads(baseline.read_text())
    tests = document["report"]["tests"]
    target = next(t for t in tests if t.get("gamma_min") is not None)
    target["gamma_min"] *= 0.5  # the baseline proved twice as tight a γ
    baseline.write_text(json.dumps(document))
    result = check(spec, "--baseline", baseline)
    assert result.exit_code == 1, result.output
    assert f"regression: {target['name']}: γ_min" in flat(result.stderr)


def test_check_refuses_a_stale_or_missing_baseline(spec: Path, tmp_path: Path) -> None:
    baseline = tmp_path / "ms.baseline.json"
    assert_bad_input(check(spec, "--baseline", baseline), "no such file", "--update-baseline")
    assert check(spec, "--baseline", baseline, "--update-baseline").exit_code == 0
    spec.write_text(BASE + "# edited\n")
    assert_bad_input(check(spec, "--baseline", baseline), "stale", "another spec")
    result = check(spec, "--baseline", baseline, "--allow-stale-baseline")
    assert result.exit_code == 0, result.output
    assert "compared anyway" in flat(result.stderr)


def test_baseline_options_need_a_baseline(spec: Path) -> None:
    assert_bad_input(check(spec, "--update-baseline"), "need --baseline")
    assert_bad_input(
        check(spec, "--baseline", spec, "--baseline-tolerance", -1), "--baseline-tolerance"
    )


def test_batch_records_compares_and_fails_in_junit(tmp_path: Path) -> None:
    specs = tmp_path / "specs"
    specs.mkdir()
    (specs / "ms.yaml").write_text(BASE)
    folder = tmp_path / "baselines"
    args = ("batch", specs, "-j", 1, "--grid", 3)
    result = run(*args, "--baseline", folder, "--update-baseline")
    assert result.exit_code == 0, result.output
    (stored,) = folder.rglob("*.json")
    assert stored.name == "ms.json"
    result = run(*args, "--baseline", folder)
    assert result.exit_code == 0, result.output
    document = json.loads(stored.read_text())
    target = next(t for t in document["report"]["tests"] if t.get("gamma_min") is not None)
    target["gamma_min"] *= 0.5
    stored.write_text(json.dumps(document))
    junit = tmp_path / "junit.xml"
    result = run(*args, "--baseline", folder, "--junit", junit)
    assert result.exit_code == 1, result.output
    assert "regression:" in flat(result.stderr)
    xml = junit.read_text()
    assert 'name="baseline"' in xml and 'type="baseline_regression"' in xml


def test_batch_without_a_baseline_folder_is_bad_input(tmp_path: Path) -> None:
    (tmp_path / "ms.yaml").write_text(BASE)
    missing = tmp_path / "nowhere"
    assert_bad_input(run("batch", tmp_path, "--baseline", missing), "no such folder")
