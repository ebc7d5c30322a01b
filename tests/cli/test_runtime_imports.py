"""Issue 22's import target: ``check specs/buck.yaml`` imports neither sympy nor mpmath.

Not met yet: the spec loader, cover, intervals, scenarios and augment still use sympy
and mpmath (docs/flint-model-layer.md lists what is left). The test is a strict xfail,
so it fails the suite the day the target is met and the marker is not removed.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

PROBE = """
import json, sys
from lpvtool.cli import main
sys.argv = ["lpvtool", "check", "specs/buck.yaml", "--json"]
try:
    main()
except SystemExit:
    pass
print(json.dumps(sorted(m for m in ("sympy", "mpmath") if m in sys.modules)), file=sys.stderr)
"""


@pytest.mark.xfail(strict=True, reason="sympy and mpmath are still in the runtime (issue 22)")
def test_buck_check_imports_neither_sympy_nor_mpmath():
    done = subprocess.run(
        [sys.executable, "-c", PROBE], cwd=ROOT, capture_output=True, text=True, check=False
    )
    assert '"verdict"' in done.stdout  # the check ran to its report
    loaded = json.loads(done.stderr.strip().splitlines()[-1])
    assert loaded == []
