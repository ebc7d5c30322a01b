"""``design: {method: none}``: an analysis-only spec, the closed loop given as A(θ).

Issue 23, section 4: a published LPV analysis example needed 2^q = 16 zero gain
matrices; ``method: none`` stands for them.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from typer.testing import CliRunner

from lpvtool.cli import app
from lpvtool.errors import SpecError
from lpvtool.spec import SPEC_SCHEMA, parse_spec

CLOSED = """\
name: closed
parameters:
  a: [1, 2]
  b: [0, 1]
states: [x1, x2]
inputs: [u]
model:
  A: [[-1, "a"], [0, "-2 - b"]]
  B: [[1], [1]]
  Bw: [[1], [0]]
design: {method: none}
analysis: {gamma: 5}
"""
ZEROS = CLOSED.replace(
    "design: {method: none}", "design: {method: gains, gains: " + str([[[0, 0]]] * 4) + "}"
)


def _check(tmp_path: Path, name: str, text: str) -> tuple[int, dict]:
    spec = tmp_path / f"{name}.yaml"
    spec.write_text(text)
    result = CliRunner().invoke(app, ["check", str(spec), "--json"])
    return result.exit_code, json.loads(result.stdout)


def test_method_none_analyses_a_as_given_like_zero_gains(tmp_path: Path) -> None:
    code, report = _check(tmp_path, "closed", CLOSED)
    zero_code, zeros = _check(tmp_path, "zeros", ZEROS)
    assert code == zero_code == 0
    assert report["verdict"] == zeros["verdict"] == "certified"
    assert [np.allclose(k, 0) for k in report["gains"]] == [True] * 4
    by_name = {t["name"]: t for t in zeros["tests"]}
    for test in report["tests"]:
        assert test["status"] == by_name[test["name"]]["status"]
        assert test.get("gamma_min") == pytest.approx(by_name[test["name"]].get("gamma_min"))


def test_method_none_takes_no_design_keys() -> None:
    with pytest.raises(SpecError, match=r"design\.Q: design\.Q is used only by method 'lqr'"):
        parse_spec(CLOSED.replace("{method: none}", "{method: none, Q: identity}"))


def test_the_schema_knows_method_none() -> None:
    import yaml

    jsonschema.validate(yaml.safe_load(CLOSED), SPEC_SCHEMA)
    with pytest.raises(jsonschema.ValidationError):
        bad = CLOSED.replace("{method: none}", "{method: none, poles: [-1, -2]}")
        jsonschema.validate(yaml.safe_load(bad), SPEC_SCHEMA)
