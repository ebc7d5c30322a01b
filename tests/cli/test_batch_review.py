"""batch: JUnit text without Python's None, a proven-impossible synthesis labelled refuted.

Issue 23, section 4.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from lpvtool.cli import app

ROOT = Path(__file__).resolve().parents[2]

# B = 0 at E = 0, a θ of the declared box, and A = 1 there: no gain meets decay 0.1.
IMPOSSIBLE = """\
name: synth_plant
parameters:
  E: [0, 1]
states: [x]
inputs: [u]
model:
  A: [[1]]
  B: [["E"]]
design:
  method: synthesis
  objective: feasible
  region: {decay: 0.1}
"""


def test_the_junit_file_has_no_python_none(tmp_path: Path) -> None:
    junit = tmp_path / "j.xml"
    spec = str(ROOT / "specs" / "mass_spring.yaml")
    result = CliRunner().invoke(app, ["batch", spec, "-j", "1", "--junit", str(junit)])
    assert result.exit_code == 0, result.output
    text = junit.read_text()
    assert "<testcase" in text and "None" not in text


def test_a_synthesis_proven_impossible_is_refuted_not_an_error(tmp_path: Path) -> None:
    spec = tmp_path / "synth_plant.yaml"
    spec.write_text(IMPOSSIBLE)
    junit = tmp_path / "j.xml"
    result = CliRunner().invoke(
        app, ["batch", str(spec), "-j", "1", "--json", "--junit", str(junit)]
    )
    assert result.exit_code == 1, result.output
    (entry,) = json.loads(result.stdout)["specs"]
    assert entry["outcome"] == "refuted"
    text = junit.read_text()
    assert "<failure" in text and "<error" not in text


def test_a_piped_batch_prints_no_progress_line() -> None:
    spec = str(ROOT / "specs" / "mass_spring.yaml")
    result = CliRunner().invoke(app, ["batch", spec, "-j", "1"])
    assert result.exit_code == 0, result.output
    lines = result.stderr.splitlines()
    assert not any(line.startswith(("batch", "ba…")) for line in lines), result.stderr
    assert "━" not in result.stderr and "…" not in result.stderr


def test_dask_missing_says_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    # None in sys.modules makes `import distributed` raise ImportError, as without the extra
    monkeypatch.setitem(sys.modules, "distributed", None)
    spec = str(ROOT / "specs" / "mass_spring.yaml")
    result = CliRunner().invoke(app, ["batch", spec, "--dask", "tcp://127.0.0.1:1"])
    assert result.exit_code == 2, result.output
    message = " ".join(result.stderr.split())
    assert "--dask" in message and "make install" in message
    assert f"{sys.executable} -m pip install" in message and "make install-dask" in message
