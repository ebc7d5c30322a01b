"""Benchmark: `lpvtool check` in the number of states, against Clarabel's own time in the same run.

Each case is one child process running the ``lpvtool check`` command on a chain plant of
:mod:`scale_specs` (q parameters, n states, B constant). The child times every
``clarabel.DefaultSolver`` call (set-up and solve, ``time.process_time``) and, at exit,
its own CPU time from the start of the interpreter (imports included). So
*check / Clarabel* is the whole command against the solver's share of the same run:
what remains is the spec, the model, the design, the assembly of the conic data, the
interval verification, the grids and the report (issue 22 §3: at most 2×).

- q = 10, n = 8: 1,024 vertices, every LMI 8×8 (the ratio);
- q = 1, n = 40: 2 vertices of order 40 (the CPU time, at most 60 s);
- q = 1, n = 120, and q = 12, n = 4: refused up front, before any classification (the CPU
  time against the bare interpreter's, measured in the same rounds).

CPU time, the least of interleaved rounds (:mod:`timing`'s rule; the cases alternate).
Prints numbers and ratios only; asserts nothing. ``python benchmarks/bench_scale.py
[ROUNDS]`` (default 1: the q = 10 case alone takes about a minute).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
from pathlib import Path

from scale_specs import chain_spec

ROOT = Path(__file__).resolve().parent.parent

#: The child: Clarabel's set-up and solve timed, then the ``lpvtool`` command as installed.
_CHILD = """
import json, os, resource, sys, time
import clarabel
_Solver = clarabel.DefaultSolver
spent = [0.0, 0]
class Timed:
    def __init__(self, *a, **k):
        t = time.process_time()
        self._s = _Solver(*a, **k)
        spent[0] += time.process_time() - t
    def solve(self):
        t = time.process_time()
        r = self._s.solve()
        spent[0] += time.process_time() - t
        spent[1] += 1
        return r
    def __getattr__(self, k):
        return getattr(self._s, k)
clarabel.DefaultSolver = Timed
from lpvtool.cli import main
out = sys.argv.pop(1)
sys.argv[0] = "lpvtool"
code = 0
try:
    main()
except SystemExit as exc:
    code = exc.code
u = resource.getrusage(resource.RUSAGE_SELF)
with open(out, "w") as f:
    json.dump({"cpu": u.ru_utime + u.ru_stime, "clarabel": spent[0], "solves": spent[1],
               "exit": code, "rss_mib": u.ru_maxrss / 1024}, f)
"""

#: The cases: label → (q, n).
CASES = {
    "q = 10, n = 8": (10, 8),
    "q = 1, n = 40": (1, 40),
    "q = 1, n = 120 (refused)": (1, 120),
    "q = 12, n = 4 (refused)": (12, 4),
}

_ENV = {k: v for k, v in os.environ.items() if k not in ("PYTHONDONTWRITEBYTECODE",)}


def _bare() -> float:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-c", "pass"], env=_ENV, check=False)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _run(spec: Path, out: Path) -> dict[str, float]:
    subprocess.run(
        [sys.executable, "-c", _CHILD, str(out), "check", str(spec)],
        cwd=ROOT,
        env=_ENV,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        check=False,
    )
    return json.loads(out.read_text())


def scale(rounds: int = 1) -> dict[str, dict[str, float]]:
    """The least-CPU run of each case over ``rounds`` interleaved rounds; the bare interpreter."""
    best: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        specs = {}
        for label, (q, n) in CASES.items():
            specs[label] = Path(tmp) / f"chain_q{q}_n{n}.yaml"
            specs[label].write_text(chain_spec(q, n), encoding="utf-8")
        out = Path(tmp) / "out.json"
        _bare()  # warm-up: the OS file cache and the bytecode
        for label in CASES:
            if "refused" in label:
                _run(specs[label], out)
        for _ in range(rounds):
            bare = _bare()
            if bare < best.get("bare", {"cpu": float("inf")})["cpu"]:
                best["bare"] = {"cpu": bare}
            for label in CASES:
                run = _run(specs[label], out)
                if run["cpu"] < best.get(label, {"cpu": float("inf")})["cpu"]:
                    best[label] = run
    return best


def main(rounds: int = 1) -> None:
    best = scale(rounds)
    bare = best["bare"]["cpu"]
    print(f"check in the number of states (least CPU of {rounds} interleaved round(s))")
    print(
        f"{'case':28s} {'exit':>4s} {'CPU [s]':>8s} {'Clarabel [s]':>12s} {'ratio':>7s} "
        f"{'over bare':>10s} {'RSS [MiB]':>9s}"
    )
    for label in CASES:
        r = best[label]
        ratio = f"{r['cpu'] / r['clarabel']:.2f}×" if r["clarabel"] else "–"
        print(
            f"{label:28s} {r['exit']:>4} {r['cpu']:8.2f} {r['clarabel']:12.2f} {ratio:>7s} "
            f"{(r['cpu'] - bare) * 1000:+8.0f} ms {r['rss_mib']:9.0f}"
        )
    print(f"{'bare interpreter':28s} {'':>4s} {bare:8.3f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1)
