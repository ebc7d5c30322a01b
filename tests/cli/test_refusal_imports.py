"""An over-limit spec is refused before the work: neither numpy nor the solvers are imported.

Issue 22 §2/§3: the budget runs on the spec's outline, before any classification or
enclosure, so that the refusal costs little more than the CLI's start-up. No time is
measured (benchmarks/bench_scale.py does); only what the refusal imports. (flint, about
40 ms, is imported by the CLI's arb precision guard around every command.)
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
WATCHED = ("numpy", "scipy", "sympy", "mpmath", "clarabel", "picos")

_RUN = """
import json, sys
sys.argv = ["lpvtool", "check", sys.argv[1]]
from lpvtool.cli import main
code = 0
try:
    main()
except SystemExit as exc:
    code = exc.code or 0
print(json.dumps({"code": code, "loaded": [m for m in WATCHED if m in sys.modules]}),
      file=sys.stderr)
""".replace("WATCHED", repr(WATCHED))


def _chain(q: int, n: int) -> str:
    """q parameters on the diagonal of an n-state chain, B constant."""
    rows = []
    for i in range(n):
        row = ["0"] * n
        row[i] = f'"-1 - p{i % q}/10"' if i < q or q == 1 else "-1"
        if i + 1 < n:
            row[i + 1] = "1"
        rows.append("[" + ", ".join(row) + "]")
    unit = ", ".join(["[0]"] * (n - 1) + ["[1]"])
    return (
        "name: chain\nparameters:\n"
        + "".join(f"  p{k}: [0, 1]\n" for k in range(q))
        + "states: ["
        + ", ".join(f"x{i}" for i in range(n))
        + "]\ninputs: [u]\n"
        + "model:\n  A: ["
        + ", ".join(rows)
        + "]\n"
        + f"  B: [{unit}]\n  C: [[1{', 0' * (n - 1)}]]\ndesign: {{method: lqr}}\n"
    )


@pytest.mark.parametrize(("q", "n", "words"), [(12, 4, "limit on LMIs"), (1, 120, "memory")])
def test_an_over_limit_refusal_imports_no_numerics(
    tmp_path: Path, q: int, n: int, words: str
) -> None:
    spec = tmp_path / "over.yaml"
    spec.write_text(_chain(q, n), encoding="utf-8")
    done = subprocess.run(
        [sys.executable, "-c", _RUN, str(spec)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    *messages, last = done.stderr.strip().splitlines()
    result = json.loads(last)
    assert result["code"] == 2
    assert words in "\n".join(messages)
    assert result["loaded"] == []
