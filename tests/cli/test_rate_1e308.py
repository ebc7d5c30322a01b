"""Issue 23 §4: ``rate: 1e308`` was reported to print a negative error bound.

Not reproduced on this branch (every bound of the report is ≥ 0, and the rate-bounded
rows are not certified); this pins that behaviour.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from typer.testing import CliRunner

from lpvtool.cli import app

SPEC = """\
name: mass_rate
constants: {m: 2, b: 0.5}
parameters:
  theta: {range: [1, 3], rate: 1e308}
states: [z, z_dot]
inputs: [u]
model:
  A: [[0, 1], ["-theta/m", "-b/m"]]
  B: [[0], ["1/m"]]
design:
  method: place
  poles: [-1, -1]
"""


def _bounds(x: Any, path: str = "") -> list[tuple[str, float]]:
    if isinstance(x, dict):
        return [b for k, v in x.items() for b in _bounds(v, f"{path}.{k}")]
    if isinstance(x, list):
        return [b for i, v in enumerate(x) for b in _bounds(v, f"{path}[{i}]")]
    numeric = isinstance(x, (int, float)) and not isinstance(x, bool)
    if numeric and "bound" in path.rsplit(".", 1)[-1] and "rates" not in path:
        return [(path, float(x))]
    return []


def test_a_huge_rate_bound_prints_no_negative_bound(tmp_path: Path) -> None:
    spec = tmp_path / "rate.yaml"
    spec.write_text(SPEC)
    res = CliRunner().invoke(app, ["check", str(spec), "-v", "-o", str(tmp_path / "r.json")])
    assert res.exit_code == 0, res.output
    report = json.loads((tmp_path / "r.json").read_text())
    bounds = _bounds(report)
    assert bounds
    assert all(math.isfinite(v) and v >= 0 for _, v in bounds), [b for b in bounds if b[1] < 0]
    rows = report["rate_bounded"]["tests"]
    assert all(r["status"] != "certified" or r.get("gamma") is not None for r in rows)
    assert "error bound -" not in res.output and "≤ -" not in res.output
