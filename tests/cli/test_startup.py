"""Start-up: what a command imports before it answers (issues 9 and 10, "Start-up").

Each case runs the CLI in a fresh interpreter and lists the heavy modules that are
loaded when it ends. No time is measured here (benchmarks/bench_startup.py does);
only which modules a command needs, which does not depend on the machine's load.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUCK = ROOT / "specs" / "buck.yaml"

#: What ``lpvtool vertices`` must not wait for (issue 9, "Start-up").
SOLVER_MODULES = ("picos", "scipy.signal", "scipy.optimize", "matplotlib")
#: What a spec error, ``--help`` and ``--version`` must not wait for either.
VALUE_MODULES = ("sympy", "numpy", "scipy", *SOLVER_MODULES)

_RUN = """
import json, sys
watched, argv = sys.argv[1].split(","), sys.argv[2:]
sys.argv = ["lpvtool", *argv]
from lpvtool.cli import main
code = 0
try:
    main()
except SystemExit as exc:
    code = exc.code or 0
print(json.dumps({"code": code, "loaded": [m for m in watched if m in sys.modules]}),
      file=sys.stderr)
"""


def loaded_after(*argv: str, watched: tuple[str, ...]) -> tuple[int, list[str], str]:
    """Run ``lpvtool *argv`` in a fresh interpreter: its exit code, the watched modules
    loaded at its end, and its stderr without that last line."""
    done = subprocess.run(
        [sys.executable, "-c", _RUN, ",".join(watched), *argv],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    *messages, last = done.stderr.strip().splitlines()
    result = json.loads(last)
    return result["code"], result["loaded"], "\n".join(messages)


@pytest.mark.parametrize("cover", [False, True], ids=["plain", "cover"])
def test_vertices_imports_no_solver(cover: bool) -> None:
    args = ["vertices", str(BUCK), "--json", *(["--cover"] if cover else [])]
    code, loaded, _ = loaded_after(*args, watched=SOLVER_MODULES)
    assert code == 0
    assert loaded == []


SPEC_ERRORS = {
    "missing keys": "name: bad\nparameters: {theta: [1, 0]}\n",
    "yaml": "name: bad\nstates: [x, y\ninputs: [u]\n",
    "shape": (
        "name: bad\nparameters: {a: [0, 1]}\nstates: [x1, x2]\ninputs: [u]\n"
        "model:\n  A: [[0, 1], [-1, -a]]\n  B: [[0, 1], [1]]\n"
        "design: {method: lqr}\n"
    ),
    "unknown name": (
        "name: bad\nparameters: {a: [0, 1]}\nstates: [x1, x2]\ninputs: [u]\n"
        "model:\n  A: [[0, 1], [-1, '-aa']]\n  B: [[0], [1]]\n"
        "design: {method: lqr}\n"
    ),
    "design method": (
        "name: bad\nparameters: {a: [0, 1]}\nstates: [x]\ninputs: [u]\n"
        "model:\n  A: [['-1 - a']]\n  B: [[1]]\n"
        "design: {method: lqrr}\n"
    ),
    "design key": (
        "name: bad\nparameters: {a: [0, 1]}\nstates: [x]\ninputs: [u]\n"
        "model:\n  A: [['-1 - a']]\n  B: [[1]]\n"
        "design: {method: lqr, poles: [-1]}\n"
    ),
    "syntax and shape at once": (
        "name: bad\nparameters: {a: [0, 1]}\nstates: [x1, x2]\ninputs: [u]\n"
        "model:\n  A: [[0, 1], [-1, '-a*']]\n  B: [[0], [1], [2]]\n"
        "design: {method: lqr}\n"
    ),
}


@pytest.mark.parametrize("text", SPEC_ERRORS.values(), ids=SPEC_ERRORS)
def test_a_structural_spec_error_comes_before_sympy_and_numpy(tmp_path: Path, text: str) -> None:
    spec = tmp_path / "bad.yaml"
    spec.write_text(text)
    code, loaded, messages = loaded_after("check", str(spec), watched=VALUE_MODULES)
    assert code == 2
    assert loaded == []
    assert f"{spec}:" in messages and "Traceback" not in messages


def test_both_structural_errors_are_reported_at_once(tmp_path: Path) -> None:
    spec = tmp_path / "bad.yaml"
    spec.write_text(SPEC_ERRORS["syntax and shape at once"])
    _, _, messages = loaded_after("check", str(spec), watched=())
    assert "model.A[1][1]: in '-a*' at character 4: invalid syntax" in messages
    assert "model.B: model.B has 3 rows" in messages
    assert "2 errors; nothing was checked" in messages


def test_a_value_error_is_still_found_after_the_structure(tmp_path: Path) -> None:
    spec = tmp_path / "bad.yaml"
    spec.write_text(SPEC_ERRORS["unknown name"].replace("'-aa'", "'1/(a-a)'"))
    code, loaded, messages = loaded_after("check", str(spec), watched=("sympy",))
    assert code == 2
    assert loaded == []  # division by zero needs the values: the flint pass finds it, no sympy
    assert "model.A[1][1]: in '1/(a-a)'" in messages and "division by zero" in messages


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["check", "--help"]])
def test_help_and_version_import_no_numerics(argv: list[str]) -> None:
    code, loaded, _ = loaded_after(*argv, watched=VALUE_MODULES)
    assert code == 0
    assert loaded == []
