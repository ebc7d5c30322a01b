"""Issue 22's import target: ``check specs/buck.yaml`` imports neither sympy nor mpmath.

Met for ``check`` of the buck (neither sympy nor mpmath: the loader's flint pass, lazy
sympy views, and the verification's arb balls, :mod:`lpvtool.numerics.intervals`), for
every command on every shipped spec (the loader's flint pass is the reader, issue 22 §1),
for the spec errors it reports, and for ``check --cover`` and a spec with ``scheduling:``
(the exact covering, :mod:`lpvtool.plant.exact_cover`).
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
        ("check", "specs/buck.yaml", "--cover", "--json"),
    ],
    ids=["simulate_steps", "simulate_sines", "export", "check_cover"],
)
def test_buck_commands_import_no_sympy(argv, tmp_path):
    out, loaded = _loaded(*(a.format(tmp=tmp_path) for a in argv))
    assert out.strip()  # the command ran to a report
    assert "sympy" not in loaded


# Several commands in one interpreter: what each has imported once it has run.
MANY = """
import json, sys
from lpvtool.cli import main
seen = []
for argv in json.loads(sys.argv[1]):
    sys.argv = ["lpvtool", *argv]
    try:
        main()
    except SystemExit as exc:
        code = exc.code
    else:
        code = 0
    seen.append([argv[0], code, sorted(m for m in ("sympy", "mpmath") if m in sys.modules)])
print(json.dumps(seen), file=sys.stderr)
"""

#: Every shipped spec (buck_inv_r and buck_synth are covered by their ξ(θ)).
READER_SPECS = sorted(p.stem for p in (ROOT / "specs").glob("*.yaml"))


def _run_many(argvs: list[list[str]]) -> list[list[object]]:
    done = subprocess.run(
        [sys.executable, "-c", MANY, json.dumps(argvs)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    return json.loads(done.stderr.strip().splitlines()[-1])


@pytest.mark.parametrize("name", READER_SPECS)
def test_every_command_on_a_shipped_spec_imports_neither_sympy_nor_mpmath(name, tmp_path):
    """vertices, design, check, export, batch (and simulate, when it has scenarios)."""
    spec = f"specs/{name}.yaml"
    out = tmp_path / "export"
    out.mkdir()
    argvs = [
        ["vertices", spec, "--json"],
        ["design", spec, "--json"],
        ["check", spec, "--json"],
        ["export", spec, "--format", "json", "-o", str(out), "--allow-uncertified"],
        ["batch", spec, "--json"],
    ]
    if "simulations:" in (ROOT / spec).read_text(encoding="utf-8"):
        argvs.append(["simulate", spec, "--json"])
    seen = _run_many(argvs)
    assert [command for command, _, _ in seen] == [a[0] for a in argvs]
    for command, code, loaded in seen:
        assert code in (0, 1, 3), (command, code)  # each ran to its verdict
        assert loaded == [], (command, loaded)


def _edit(old: str, new: str) -> str:
    text = (ROOT / "specs/buck.yaml").read_text(encoding="utf-8")
    assert old in text
    return text.replace(old, new, 1)


def test_spec_errors_are_the_flint_pass_own_and_import_no_sympy(tmp_path):
    """A bad spec is refused by the flint pass itself (exit 2), with no sympy or mpmath."""
    bad = {
        "overflow": _edit('"-1/L"', '"-1/L*1e200*1e160"'),
        "not_real": _edit('"-1/L"', '"sqrt(-1)"'),
        "unknown": _edit('"-1/L"', '"-1/Lx"'),
        "signal": _edit('"3 - 0.5*step(t - 10)"', '"3 - 0.5*step(t - 10) + 1/((t - 1)*(t + 1))"'),
        "folded": _edit('"-1/L"', '"-pi/L*sqrt(2)**2/(2*pi)"'),  # = -1/L, held exactly
        "irrational": _edit("R: [0.1, 3]", 'R: [0.1, "pi"]'),  # an irrational bound
    }
    argvs = []
    for key, text in bad.items():
        path = tmp_path / f"{key}.yaml"
        path.write_text(text, encoding="utf-8")
        argvs.append(["vertices", str(path)])
    seen = _run_many(argvs)
    codes = [code for _, code, _ in seen]
    assert codes == [2, 2, 2, 2, 0, 0]
    assert all(loaded == [] for _, _, loaded in seen), seen


ATOMS = """
name: atoms
constants: {m: 2, k: "sqrt(2)", w: "pi/4"}
parameters:
  theta: [1, "pi"]
states: [z, z_dot]
inputs: [u]
model:
  A: [[0, 1], ["-theta/m - sin(theta)/10", "-1/(pi*theta) - k*k/4"]]
  B: [[0], ["exp(w)/m"]]
design:
  method: place
  poles: [-1, -2]
simulations:
  s1:
    t_final: 1
    x0: [1, 0]
    parameters: {theta: "2 + sin(w*t)"}
    plant: true
"""


def test_a_spec_with_atoms_is_read_designed_and_simulated_without_sympy(tmp_path):
    """Atoms of θ, an atom in a denominator, irrational constants and bounds: all held.

    (``check`` still prints such entries with sympy in its report: the printer of
    sums with atoms is the covering's port, docs/flint-model-layer.md.)
    """
    path = tmp_path / "atoms.yaml"
    path.write_text(ATOMS, encoding="utf-8")
    seen = _run_many(
        [
            ["vertices", str(path), "--json"],
            ["design", str(path), "--json"],
            ["simulate", str(path), "--json"],
        ]
    )
    assert [(c, code, loaded) for c, code, loaded in seen] == [
        ("vertices", 0, []),
        ("design", 0, []),
        ("simulate", 0, []),
    ]


@pytest.mark.parametrize(
    "argv",
    [
        ("check", "specs/buck.yaml", "--cover", "--json"),
        ("check", "specs/buck_inv_r.yaml", "--json"),
        ("export", "specs/buck_inv_r.yaml", "-f", "c", "-o", "{tmp}", "--allow-uncertified"),
    ],
    ids=["cover", "scheduling", "export_scheduling"],
)
def test_a_covering_imports_neither_sympy_nor_mpmath(argv, tmp_path):
    """The covering on python-flint: factors, rewriting, bounds (no mpmath), rates, export."""
    out, loaded = _loaded(*(a.format(tmp=tmp_path) for a in argv))
    assert '"covering"' in out or "floating-point operations" in out
    assert loaded == []
