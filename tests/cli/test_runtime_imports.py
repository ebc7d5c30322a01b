"""Issue 22's import target: ``check specs/buck.yaml`` imports neither sympy nor mpmath.

Met for ``check`` of the buck (neither sympy nor mpmath: the loader's flint pass, lazy
sympy views, and the verification's arb balls, :mod:`lpvtool.numerics.intervals`), and
sympy for ``design``, ``vertices``, ``simulate`` and ``export`` of the buck. Not yet:
sympy for ``check --cover`` (docs/flint-model-layer.md lists what is left). Those are
strict xfails, so they fail the suite the day the target is met and the marker is not
removed.
"""

from __future__ import annotations

import functools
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


@functools.cache
def _loaded(*argv: str) -> tuple[str, list[str]]:
    """Run ``lpvtool argv`` in a fresh interpreter: its stdout, and which of the two it imported.

    Cached: ``check specs/buck.yaml --json`` is asked for by two tests, and each call is a
    fresh interpreter whatever ran before it (an argv with a temporary path is never repeated).
    """
    done = subprocess.run(
        [sys.executable, "-c", PROBE, *argv], cwd=ROOT, capture_output=True, text=True, check=False
    )
    return done.stdout, json.loads(done.stderr.strip().splitlines()[-1])


def test_buck_check_imports_neither_sympy_nor_mpmath():
    out, loaded = _loaded("check", "specs/buck.yaml", "--json")
    assert '"verdict"' in out  # the check ran to its report
    assert loaded == []


@pytest.mark.parametrize(
    "spec",
    [
        "specs/mass_spring.yaml",
        "specs/remark_3_1_2.yaml",
        "specs/vertex_trap.yaml",  # its report's B = 1 - 2*theta: a sum, printed without sympy
        "specs/discrete_trap.yaml",
    ],
)
def test_check_of_a_spec_without_signals_imports_no_sympy(spec):
    """The loader's flint pass and the lazy sympy views: sympy is not imported at all."""
    out, loaded = _loaded("check", spec, "--json")
    assert '"verdict"' in out
    assert "sympy" not in loaded


@pytest.mark.parametrize(
    "argv",
    [("check", "specs/buck.yaml", "--json"), ("design", "specs/buck.yaml", "--json")],
    ids=["check", "design"],
)
def test_buck_imports_no_sympy(argv):
    out, loaded = _loaded(*argv)
    assert '"gains"' in out or '"verdict"' in out  # the command ran to its report
    assert "sympy" not in loaded


@pytest.mark.parametrize(
    "argv",
    [
        ("simulate", "specs/buck.yaml", "--scenario", "tracking2", "--json"),
        ("simulate", "specs/buck.yaml", "--scenario", "regulation", "--json"),
        ("export", "specs/buck.yaml", "--format", "json", "-o", "{tmp}", "--allow-uncertified"),
        pytest.param(
            ("check", "specs/buck.yaml", "--cover", "--json"),
            marks=pytest.mark.xfail(strict=True, reason="the covering is sympy's (issue 22)"),
        ),
    ],
    ids=["simulate_steps", "simulate_sines", "export", "check_cover"],
)
def test_buck_commands_import_no_sympy(argv, tmp_path):
    out, loaded = _loaded(*(a.format(tmp=tmp_path) for a in argv))
    assert out.strip()  # the command ran to a report
    assert "sympy" not in loaded
