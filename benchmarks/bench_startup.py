"""Benchmark: start-up and `check specs/buck.yaml`, as CPU time of child processes.

- ``lpvtool --version``, ``--help`` and one-line spec errors (missing keys, a matrix
  of the wrong shape, a YAML error), against the bare interpreter (``python -c pass``);
- ``check specs/buck.yaml --json`` of this tree against commit 7827881 (the state the
  speed issue was measured on), checked out with ``git worktree add`` into a
  temporary directory and run with the same interpreter and packages;
- the floor under any ``check``: a child that only imports the packages ``check``
  cannot run without (:data:`CHECK_IMPORTS`), and the same without sympy, as ratios of
  the baseline measured in the same run.

CPU time (user + system) of each child, median of ``repeat`` runs.  Prints ratios
only; asserts nothing.
"""

from __future__ import annotations

import os
import resource
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BASELINE = "7827881"

#: Run lpvtool's CLI from a given source tree: the editable install's import hook
#: would otherwise always load this tree's package.
_RUN = (
    "import sys\n"
    "tree = sys.argv.pop(1)\n"
    "if tree:\n"
    "    sys.meta_path[:] = [f for f in sys.meta_path if 'editable' not in repr(f).lower()]\n"
    "    sys.path.insert(0, tree)\n"
    "from lpvtool.cli import main\n"
    "sys.argv[0] = 'lpvtool'\n"
    "main()\n"
)


#: Children run with the environment as given, minus the OpenBLAS thread count that
#: benchmarks/run.py sets for itself (each version of lpvtool decides on its own) and
#: minus PYTHONDONTWRITEBYTECODE: a user's installed lpvtool has its bytecode cached, so
#: the children may write it (one untimed warm-up run each), in both trees alike.
_ENV = {
    k: v
    for k, v in os.environ.items()
    if k not in ("OPENBLAS_NUM_THREADS", "PYTHONDONTWRITEBYTECODE")
}


def child_cpu(args: list[str], *, cwd: Path = ROOT, repeat: int = 3) -> float:
    """Median CPU seconds (user + system) of a child process."""
    subprocess.run(  # warm-up: bytecode and the OS file cache, not timed
        args, cwd=cwd, env=_ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    runs = []
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run(
            args, cwd=cwd, env=_ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        runs.append((after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime))
    return statistics.median(runs)


#: What `check` cannot run without: the symbolic model (sympy, with mpmath), numpy with
#: scipy.linalg (LQR, balancing, eigenvalues) and scipy.sparse (Clarabel's data),
#: Clarabel, PyYAML, and typer, whose argument coercion imports pydantic, with rich.
CHECK_IMPORTS = (
    "numpy",
    "scipy.linalg",
    "scipy.sparse",
    "sympy",
    "clarabel",
    "yaml",
    "typer",
    "typer._adapters",
    "rich.console",
)


def import_cmd(modules: tuple[str, ...]) -> list[str]:
    """A child that imports ``modules`` with OpenBLAS on one thread, as `lpvtool` sets it."""
    code = "import os\nos.environ['OPENBLAS_NUM_THREADS'] = '1'\nimport " + ", ".join(modules)
    return [sys.executable, "-c", code]


def lpvtool_cmd(*args: str, tree: str = "") -> list[str]:
    return [sys.executable, "-c", _RUN, tree, *args]


#: One-line errors in an otherwise good spec (specs/buck.yaml), besides missing keys.
_ONE_LINE_ERRORS = {
    "shape error": ('  B: [[0], ["E/L"]]', '  B: [[0, 1], ["E/L"]]'),
    "YAML error": ("states: [v_c, i_L]", "states: [v_c, i_L"),
}


def startup(repeat: int = 5) -> dict[str, float]:
    bare = child_cpu([sys.executable, "-c", "pass"], repeat=repeat)
    buck = (ROOT / "specs" / "buck.yaml").read_text(encoding="utf-8")
    with tempfile.TemporaryDirectory() as tmp:
        bad = Path(tmp) / "bad.yaml"
        bad.write_text("name: bad\nparameters: {theta: [1, 0]}\n")
        out = {
            "bare interpreter": bare,
            "--version": child_cpu(lpvtool_cmd("--version"), repeat=repeat),
            "--help": child_cpu(lpvtool_cmd("--help"), repeat=repeat),
            "spec error": child_cpu(lpvtool_cmd("check", str(bad)), repeat=repeat),
        }
        for label, (good, broken) in _ONE_LINE_ERRORS.items():
            assert good in buck, f"specs/buck.yaml no longer has {good!r}"
            spec = Path(tmp) / f"{label.replace(' ', '_')}.yaml"
            spec.write_text(buck.replace(good, broken, 1), encoding="utf-8")
            out[label] = child_cpu(lpvtool_cmd("check", str(spec)), repeat=repeat)
    return out


def interleaved_min_cpu(
    commands: dict[str, tuple[list[str], Path]], repeat: int
) -> dict[str, float]:
    """The least CPU seconds of each child over ``repeat`` rounds, one run of each per round.

    One warm-up each, untimed. Interleaved, so that a load spike on this shared machine
    falls on all of them alike; the minimum, the run the load disturbed least.
    """
    for args, cwd in commands.values():
        subprocess.run(
            args, cwd=cwd, env=_ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
    best = {label: float("inf") for label in commands}
    for _ in range(repeat):
        for label, (args, cwd) in commands.items():
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            subprocess.run(
                args, cwd=cwd, env=_ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
            )
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            best[label] = min(best[label], cpu)
    return best


def buck_against_baseline(repeat: int = 3) -> dict[str, float] | None:
    """CPU seconds of `check specs/buck.yaml --json` here and at commit 7827881, and floors.

    Keys: ``"here"``, ``"baseline"``, ``"imports"`` (a child importing
    :data:`CHECK_IMPORTS` only) and ``"imports without sympy"``; each the least of
    ``repeat`` interleaved runs (:func:`interleaved_min_cpu`).
    """
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "baseline"
        made = subprocess.run(
            ["git", "worktree", "add", "--detach", str(old), BASELINE],
            cwd=ROOT,
            capture_output=True,
        )
        if made.returncode != 0:
            return None
        try:
            args = ("check", "specs/buck.yaml", "--json")
            no_sympy = tuple(m for m in CHECK_IMPORTS if m != "sympy")
            out = interleaved_min_cpu(
                {
                    "here": (lpvtool_cmd(*args), ROOT),
                    "baseline": (lpvtool_cmd(*args, tree=str(old)), old),
                    "imports": (import_cmd(CHECK_IMPORTS), ROOT),
                    "imports without sympy": (import_cmd(no_sympy), ROOT),
                },
                repeat,
            )
        finally:
            subprocess.run(
                ["git", "worktree", "remove", "--force", str(old)], cwd=ROOT, capture_output=True
            )
    return out


def main(repeat: int = 3) -> None:
    times = startup(repeat=max(repeat, 3))
    bare = times["bare interpreter"]
    print(f"{'start-up':18} {'CPU [ms]':>9} {'over bare [ms]':>15} {'ratio':>7}")
    for label, t in times.items():
        print(f"{label:18} {t * 1e3:9.0f} {(t - bare) * 1e3:15.0f} {t / bare:6.1f}x")
    buck = buck_against_baseline(repeat=repeat)
    if buck is None:
        print(f"check buck: skipped (no git checkout of {BASELINE} here)")
        return
    theirs = buck["baseline"]
    print(f"check specs/buck.yaml, CPU, as a ratio of {BASELINE} ({theirs:.2f} s) in this run:")
    for label in ("here", "imports", "imports without sympy"):
        what = "lpvtool check" if label == "here" else f"only the {label}"
        print(f"  {what:34} {buck[label]:6.2f} s  {buck[label] / theirs:5.2f}x")


if __name__ == "__main__":
    main()
