"""batch: JUnit text without Python's None.

Issue 23, section 4.
"""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from lpvtool.cli import app

ROOT = Path(__file__).resolve().parent.parent


def test_the_junit_file_has_no_python_none(tmp_path: Path) -> None:
    junit = tmp_path / "j.xml"
    spec = str(ROOT / "specs" / "mass_spring.yaml")
    result = CliRunner().invoke(app, ["batch", spec, "-j", "1", "--junit", str(junit)])
    assert result.exit_code == 0, result.output
    text = junit.read_text()
    assert "<testcase" in text and "None" not in text
