"""Golden JSON reports of every shipped spec: what the refactors must not change.

``python tests/golden.py`` rewrites ``tests/data/golden/``; do that only in a commit
whose message says which change of behaviour the new reports record.

The reports are exact only for one numerical platform: the same numpy, scipy and
Clarabel, and the same OpenBLAS kernel (``OPENBLAS_CORETYPE`` and the processor choose
it). Another kernel changes the last digits of an LQR gain, and through them the
solver's iterates and every number printed from them. So ``RECORDED_ON.json`` names the
platform the reports were recorded on (:func:`platform`): there the comparison is
exact; elsewhere it is :func:`outline`, what no platform may change (the exit code, the
shape of the report, and every status and verdict outside the solver's own words).
"""

from __future__ import annotations

import ctypes
import json
import sys
from pathlib import Path
from typing import Any

from typer.testing import CliRunner

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "data" / "golden"
SPECS = sorted((ROOT / "specs").glob("*.yaml"))
COMMANDS = ("vertices", "design", "check", "cover")
PLATFORM_FILE = GOLDEN / "RECORDED_ON.json"
#: Keys whose values are measured wall-clock times, not results.
TIMING_KEYS = frozenset({"seconds", "solve_seconds", "elapsed"})


def strip_timings(x: Any) -> Any:
    """The report without its wall-clock measurements."""
    if isinstance(x, dict):
        return {k: strip_timings(v) for k, v in x.items() if k not in TIMING_KEYS}
    if isinstance(x, list):
        return [strip_timings(v) for v in x]
    return x


def openblas_core() -> str:
    """The OpenBLAS kernel numpy runs on (``Haswell``, ``Zen``, …), or ``unknown``."""
    import numpy as np

    libs = sorted((Path(np.__file__).parent.parent / "numpy.libs").glob("*openblas*"))
    for lib in libs:
        handle = ctypes.CDLL(str(lib))
        for symbol in ("scipy_openblas_get_corename64_", "openblas_get_corename"):
            get = getattr(handle, symbol, None)
            if get is not None:
                get.restype = ctypes.c_char_p
                return get().decode()
    return "unknown"


def platform() -> dict[str, str]:
    """What the exact digits of the reports depend on."""
    import clarabel
    import numpy as np
    import scipy

    return {
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "clarabel": clarabel.__version__,
        "openblas_core": openblas_core(),
    }


def recorded_platform() -> dict[str, str] | None:
    """The platform the golden reports were recorded on, if it was written down."""
    if not PLATFORM_FILE.is_file():
        return None
    return json.loads(PLATFORM_FILE.read_text())


def outline(report: Any, key: str = "") -> Any:
    """What no numerical platform may change: the shape, the statuses and the verdicts.

    Dicts keep their keys, lists their lengths; a ``status`` or ``verdict`` keeps its
    value, except inside a ``solver`` block (the solver's own words, which another
    kernel can turn from "optimal" to "failure" on a problem with no strict solution);
    every other leaf becomes its type's name.
    """
    if isinstance(report, dict):
        if key == "solver":
            return "solver"
        return {k: outline(v, k) for k, v in report.items()}
    if isinstance(report, list):
        return [outline(v, key) for v in report]
    if key in {"status", "verdict"}:
        return report
    return (
        "number"
        if isinstance(report, (int, float)) and not isinstance(report, bool)
        else (type(report).__name__)
    )


def cases() -> list[tuple[str, tuple[str, ...]]]:
    """(golden file name, CLI arguments) for every shipped spec and command."""
    out = []
    for spec in SPECS:
        rel = str(spec.relative_to(ROOT))
        for command in COMMANDS:
            out.append((f"{spec.stem}.{command}", (command, rel, "--json")))
        if "simulations:" in spec.read_text():
            out.append((f"{spec.stem}.simulate", ("simulate", rel, "--json")))
    return out


def run_case(args: tuple[str, ...]) -> tuple[int, Any]:
    """Exit code and the timing-free JSON report of one command, run from the repo root."""
    import os

    from lpvtool.cli import app

    here = os.getcwd()
    os.chdir(ROOT)
    try:
        result = CliRunner().invoke(app, list(args))
    finally:
        os.chdir(here)
    try:
        report = json.loads(result.stdout)
    except json.JSONDecodeError:
        report = {"stdout": result.stdout}
    return result.exit_code, strip_timings(report)


def main() -> int:
    GOLDEN.mkdir(parents=True, exist_ok=True)
    PLATFORM_FILE.write_text(json.dumps(platform(), indent=1, sort_keys=True) + "\n")
    for name, args in cases():
        code, report = run_case(args)
        text = json.dumps({"exit_code": code, "report": report}, indent=1, sort_keys=True)
        (GOLDEN / f"{name}.json").write_text(text + "\n")
        print(name, code)
    return 0


if __name__ == "__main__":
    sys.exit(main())
