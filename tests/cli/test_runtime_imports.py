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
sys.argv = ["lpvtool", *sys.argv[1:]]
try:
    main()
except SystemExit:
    pass
print(json.dumps(sorted(m for m in ("sympy", "mpmath") if m in sys.modules)), file=sys.stderr)
"""


def _loaded(*argv: str) -> tuple[str, list[str]]:
    """Run ``lpvtool argv`` in a fresh interpreter: its stdout, and which of the two it imported."""
    done = subprocess.run(
        [sys.executable, "-c", PROBE, *argv], cwd=ROOT, capture_output=True, text=True, check=False
    )
    return done.stdout, json.loads(done.stderr.strip().splitlines()[-1])


@pytest.mark.xfail(strict=True, reason="sympy and mpmath are still in the runtime (issue 22)")
def test_buck_check_imports_neither_sympy_nor_mpmath():
    out, loaded = _loaded("check", "specs/buck.yaml", "--json")
    assert '"verdict"' in out  # the check ran to its report
    assert loaded == []


@pytest.mark.parametrize("spec", ["specs/mass_spring.yaml", "specs/remark_3_1_2.yaml"])
def test_check_of_a_spec_without_signals_imports_no_sympy(spec):
    """The loader's flint pass and the lazy sympy views: sympy is not imported at all."""
    out, loaded = _loaded("check", spec, "--json")
    assert '"verdict"' in out
    assert "sympy" not in loaded
