"""``analysis.elevate: {R: 5}`` on a spec scheduled on rho: a located error (issue 23)."""

from __future__ import annotations

import re
from pathlib import Path

from typer.testing import CliRunner

from lpvtool.cli import app

ROOT = Path(__file__).resolve().parents[2]


def test_elevating_a_parameter_the_lmis_do_not_use_is_located(tmp_path: Path) -> None:
    text = (ROOT / "specs" / "buck_inv_r.yaml").read_text()
    assert "\n  gamma: 0.01\n" in text and "rho:" in text
    text = text.replace("\n  gamma: 0.01\n", "\n  gamma: 0.01\n  elevate: {R: 5}\n")
    line = text.splitlines().index("  elevate: {R: 5}") + 1
    spec = tmp_path / "elev.yaml"
    spec.write_text(text)
    result = CliRunner().invoke(app, ["check", str(spec)])
    assert result.exit_code == 2, result.output
    message = " ".join(result.stderr.split())
    assert re.search(rf"elev\.yaml:{line}:\d+: analysis\.elevate\.R: ", message), message
    assert "(E, rho)" in message
