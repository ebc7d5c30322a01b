"""The budget before the work (issue 22, item 2): refused from the spec, before classification."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from lpvtool.errors import UsageError
from lpvtool.pipeline.budget import DEFAULT_MAX_MEMORY, WorkLimits, estimate_work
from lpvtool.pipeline.run import prepare
from lpvtool.pipeline.spec_budget import (
    check_spec_work,
    estimate_spec_work,
    lyapunov_assembly_bytes,
)
from lpvtool.spec import load_spec, parse_spec

ROOT = Path(__file__).resolve().parents[2]


def _chain_spec(n: int, q: int, *, varying_b: bool = False, a00: str | None = None) -> str:
    """n states in a chain, q parameters in A[0][0] (and B[n-1] = t0 when ``varying_b``)."""
    params = "\n".join(f"  t{k}: [1, 2]" for k in range(q))
    first = a00 if a00 is not None else "-(" + " + ".join(f"t{k}" for k in range(q)) + ")"
    rows = []
    for i in range(n):
        row = ["0"] * n
        row[i] = f'"{first}"' if i == 0 else "-2"
        if i + 1 < n:
            row[i + 1] = "1"
        rows.append("[" + ", ".join(row) + "]")
    last = '["t0"]' if varying_b else "[1]"
    b = ", ".join(last if i == n - 1 else "[0]" for i in range(n))
    states = ", ".join(f"x{i}" for i in range(n))
    return (
        f"name: chain\nparameters:\n{params}\nstates: [{states}]\ninputs: [u]\n"
        f"model:\n  A: [{', '.join(rows)}]\n  B: [{b}]\ndesign: {{method: lqr}}\n"
    )


# Runs the CLI in a fresh interpreter and says which modules the refusal imported.
_PROBE = """
import sys
from lpvtool.cli import app
try:
    app(args=["check", sys.argv[1]], prog_name="lpvtool")
except SystemExit as exc:
    code = exc.code
print("EXIT", code, "sympy" in sys.modules, "lpvtool.plant.model" in sys.modules)
"""


@pytest.mark.parametrize(
    ("n", "q", "varying_b", "flag", "said"),
    [
        (120, 1, False, "--max-memory", "at least 4.3 GiB"),
        (2, 12, False, "--max-lmis", "2^12 = 4,096 vertices"),
        (2, 8, True, "--max-lmis", "up to 6,561 LMIs per test"),
    ],
)
def test_over_limit_specs_are_refused_before_the_model_layer_is_imported(
    tmp_path: Path, n: int, q: int, varying_b: bool, flag: str, said: str
):
    path = tmp_path / f"n{n}q{q}.yaml"
    path.write_text(_chain_spec(n, q, varying_b=varying_b), encoding="utf-8")
    run = subprocess.run(
        [sys.executable, "-c", _PROBE, str(path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )
    assert run.stdout.strip().splitlines()[-1] == "EXIT 2 False False", run.stdout + run.stderr
    message = " ".join(run.stderr.split())
    assert flag in message and said in message and str(path) in message


def test_the_memory_bound_is_what_the_lyapunov_assembly_holds_at_once():
    # n = 120, two vertices: F_Q (2, 7260, 120, 120), its svec (2, 7260, 7260), the LMI
    # columns (14520, 7261) and the dense constraint matrix (21780, 7261), in float64.
    m = 7260
    expected = 8 * (2 * m * 120 * 120 + 2 * m * m + 2 * m * (m + 1) + (2 * m + m) * (m + 1))
    assert lyapunov_assembly_bytes(2, 120) == expected
    assert expected > DEFAULT_MAX_MEMORY > lyapunov_assembly_bytes(2, 40)


def test_the_memory_limit_can_be_raised_and_n40_is_within_the_defaults():
    big = parse_spec(_chain_spec(120, 1), file="n120.yaml").outline()
    with pytest.raises(UsageError, match=r"raise the memory limit to 4\.3 GiB") as info:
        check_spec_work(big, WorkLimits(), what="n120.yaml")
    assert info.value.option == "max_memory"
    check_spec_work(big, WorkLimits(max_memory=5 * 2**30), what="n120.yaml")  # no raise
    check_spec_work(big, WorkLimits(), what="n120.yaml", solver="scs")  # PICOS path: no claim
    forty = parse_spec(_chain_spec(40, 1), file="n40.yaml").outline()
    assert check_spec_work(forty, WorkLimits(), what="n40.yaml").memory_least < 2**27


@pytest.mark.parametrize(
    ("a00", "rational"),
    [
        ("-1 - t0/10", False),
        ("-t0**2", False),
        ("-1/(1 + t0)", True),
        ("-t0**-1", True),
        ("-(t0 + 1)**(1/2)", True),
        ("-sqrt(t0)", False),
    ],
)
def test_an_entry_may_be_rational_only_if_it_divides_by_theta(a00: str, rational: bool):
    outline = parse_spec(_chain_spec(2, 6, a00=a00), file="r.yaml").outline()
    estimate = estimate_spec_work(outline)
    # B constant: vertex conditions (64) unless an entry may be rational (Bernstein 3^6).
    assert estimate.lmis_most == (729 if rational else 64)
    assert estimate.lmis_least == 64


def _shipped() -> list[Path]:
    return sorted((ROOT / "specs").glob("*.yaml")) + sorted(
        (ROOT / "tests" / "data" / "scale").glob("*.yaml")
    )


@pytest.mark.parametrize("path", _shipped(), ids=lambda p: p.name)
def test_the_spec_bound_never_undercounts_the_model_estimate(path: Path):
    spec = load_spec(path)
    prepared = prepare(spec, str(path), limits=WorkLimits(max_lmis=4096))
    after = estimate_work(prepared.model, grid=0, conditions=spec.analysis.conditions)
    before = estimate_spec_work(spec.outline())
    assert before.n_coordinates <= after.n_coordinates <= before.most_coordinates
    assert before.lmis_least <= after.n_lmis <= before.lmis_most


def test_the_loader_hands_the_hook_the_outline_before_any_value_is_built():
    seen = []
    text = _chain_spec(2, 2) + "analysis: {conditions: pairwise, elevate: {t1: 2}}\n"
    spec = parse_spec(text, file="o.yaml", outline=seen.append)
    assert seen == [spec.outline()]
    assert seen[0].conditions == "pairwise" and seen[0].elevate == {"t1": 2}


@pytest.mark.parametrize("bad", [0, -1, True, 2.5])
def test_the_memory_limit_validates_itself(bad):
    with pytest.raises(UsageError, match="positive integer"):
        WorkLimits(max_memory=bad)


def test_a_batch_job_is_refused_from_the_outline_as_check_is():
    from lpvtool.batch.job import run_spec
    from lpvtool.batch.types import BatchOptions

    data = _chain_spec(120, 1).encode()
    result = run_spec("n120.yaml", data, BatchOptions())
    assert result.outcome == "error" and result.error is not None
    assert result.error.kind == "bad_input" and "at least 4.3 GiB" in result.error.message
