"""Options at the edge, reports built once (issue 18, item 5).

- The pipeline's public functions are typed: no ``Any`` in their annotations.
- The options the CLI and the batch build refuse invalid values on construction.
- No report dict is patched after it is built, in the pipeline or the CLI: every part
  is an input of :mod:`lpvtool.report.build`.
"""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from cli_helpers import assert_bad_input, run

import lpvtool.pipeline.budget
import lpvtool.pipeline.run
from lpvtool.analysis import CheckOptions, run_check
from lpvtool.analysis.companions import AugmentedCheck, SynthesisCheck
from lpvtool.batch import BatchOptions
from lpvtool.errors import UsageError
from lpvtool.pipeline.run import (
    Prepared,
    RateRequest,
    check_options,
    design_for,
    prepare,
    work_estimate,
)
from lpvtool.report.build import check_report
from lpvtool.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
MASS_SPRING = ROOT / "specs" / "mass_spring.yaml"
ANY = re.compile(r"\bAny\b")


def _public_functions(module: ModuleType) -> list[tuple[str, object]]:
    """Every function of the module's ``__all__``, and every method of its classes."""
    out: list[tuple[str, object]] = []
    for name in module.__all__:
        obj = getattr(module, name)
        if inspect.isfunction(obj):
            out.append((name, obj))
        elif inspect.isclass(obj):
            out += [
                (f"{name}.{m}", f)
                for m, f in vars(obj).items()
                if inspect.isfunction(f) and not m.startswith("_")
            ]
    return out


@pytest.mark.parametrize("module", [lpvtool.pipeline.run, lpvtool.pipeline.budget])
def test_the_pipeline_s_public_functions_have_no_any(module: ModuleType) -> None:
    functions = _public_functions(module)
    assert functions, "the check must see the functions"
    untyped = {
        f"{name}({p})": annotation
        for name, fn in functions
        for p, annotation in inspect.get_annotations(fn).items()
        if ANY.search(str(annotation))
    }
    assert untyped == {}, "type these parameters and results (the pipeline takes typed inputs)"


def test_the_any_check_sees_an_any() -> None:
    def f(x: Any) -> int:  # noqa: F821
        return 0

    assert ANY.search(str(inspect.get_annotations(f)["x"]))


@pytest.mark.parametrize(
    ("fields", "needle"),
    [
        ({"lyapunov": "quadratic"}, "lyapunov"),
        ({"sweep": (1.0, -0.5)}, "sweep"),
        ({"sweep": (float("nan"),)}, "sweep"),
        ({"refine": -1}, "refine"),
        ({"refine": 1.5}, "refine"),
        ({"refine": True}, "refine"),
    ],
)
def test_a_rate_request_refuses_bad_values(fields: dict[str, object], needle: str) -> None:
    with pytest.raises(ValueError, match=f"RateRequest.{needle}"):
        RateRequest(**fields)


def test_a_rate_request_keeps_its_sweep_as_a_tuple_of_floats() -> None:
    request = RateRequest(lyapunov="common", sweep=[0, 1], refine=0)
    assert request.sweep == (0.0, 1.0) and isinstance(request.sweep, tuple)
    assert RateRequest(sweep=(float("inf"),)).sweep == (float("inf"),)


@pytest.fixture(scope="module")
def mass_spring() -> Prepared:
    return prepare(load_spec(MASS_SPRING), str(MASS_SPRING))


def test_check_options_are_the_spec_s_unless_overridden(mass_spring: Prepared) -> None:
    analysis = mass_spring.spec.analysis
    default = check_options(mass_spring)
    assert default.gamma == analysis.gamma and default.conditions == analysis.conditions
    q = len(mass_spring.model.parameter_names)
    assert isinstance(default.elevate, tuple) and len(default.elevate) == q
    chosen = check_options(
        mass_spring, gamma=7.0, solver="cvxopt", grid=0, scale=False, conditions="pairwise"
    )
    assert (chosen.gamma, chosen.grid, chosen.conditions) == (7.0, 0, "pairwise")
    assert chosen.solver.solver == "cvxopt" and chosen.solver.scale is False


@pytest.mark.parametrize(
    ("fields", "needle"),
    [({"grid": 1}, "grid"), ({"gamma": -1.0}, "gamma"), ({"solver": "osqp"}, "solver")],
)
def test_check_options_refuse_bad_values_on_construction(
    mass_spring: Prepared,
    fields: dict[str, object],
    needle: str,
) -> None:
    with pytest.raises(ValueError, match=f"CheckOptions.{needle}"):
        check_options(mass_spring, **fields)


def test_the_cli_refuses_a_grid_of_one_point_as_a_usage_error() -> None:
    """Validated at the edge: exit 2 naming the flag, not an internal error."""
    assert_bad_input(run("check", MASS_SPRING, "--grid", "1"), "--grid:", "≥ 2 points per axis")


def test_the_companion_results_refuse_half_built_values(mass_spring: Prepared) -> None:
    gains = design_for(mass_spring)
    with pytest.raises(ValueError, match="AugmentedCheck"):
        AugmentedCheck("s", 0.1)
    with pytest.raises(ValueError, match="AugmentedCheck"):
        AugmentedCheck("s", 0.1, gains=gains, failure="no")
    with pytest.raises(ValueError, match="SynthesisCheck"):
        SynthesisCheck(object(), lqr_gains=gains)
    with pytest.raises(ValueError, match="SynthesisCheck"):
        SynthesisCheck(object(), lqr_gains=gains, lqr_failure="no")


def test_a_failed_augmented_design_is_reported_by_the_builder(mass_spring: Prepared) -> None:
    gains = design_for(mass_spring)
    result = run_check(mass_spring.model, gains, CheckOptions(grid=0))
    failed = AugmentedCheck("track", 0.25, failure="no stabilising gain")
    report = check_report(mass_spring.model, gains, result, "m.yaml", augmented=failed)
    assert list(report)[-1] == "augmented"
    assert report["augmented"] == {
        "scenario": "track",
        "epsilon": 0.25,
        "counts_toward_verdict": False,
        "verdict": "inconclusive",
        "summary": "the augmented design failed: no stabilising gain",
        "tests": [],
        "gains": [],
        "design_notes": [],
    }
    assert report["verdict"] == result.verdict  # another controller: not in the verdict
    assert np.isfinite(report["gains"][0][0][0])


# -- the report is built once ----------------------------------------------------------------


def _patches(tree: ast.AST) -> list[int]:
    """Lines that write into a report dict: ``report[k] = …``, ``report.update(…)``, …"""

    def is_report(node: ast.expr) -> bool:
        return (isinstance(node, ast.Name) and node.id == "report") or (
            isinstance(node, ast.Attribute) and node.attr == "report"
        )

    lines = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.Assign, ast.AugAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(isinstance(t, ast.Subscript) and is_report(t.value) for t in targets):
                lines.append(node.lineno)
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr in ("update", "setdefault", "pop", "__setitem__")
            and is_report(node.func.value)
        ):
            lines.append(node.lineno)
    return lines


@pytest.mark.parametrize("package", ["pipeline", "cli", "batch"])
def test_no_report_is_patched_after_it_is_built(package: str) -> None:
    found = {
        f"{path.relative_to(ROOT)}:{line}"
        for path in sorted((ROOT / "lpvtool" / package).rglob("*.py"))
        for line in _patches(ast.parse(path.read_text(encoding="utf-8")))
    }
    assert found == set(), "make it an input of a builder in lpvtool.report.build"


def test_the_patch_check_sees_a_patch() -> None:
    tree = ast.parse("report['a'] = 1\nrun.report.update(b=2)\nreport.setdefault('c', 3)\n")
    assert _patches(tree) == [1, 2, 3]


@pytest.mark.parametrize("grid", [-1, 1])
def test_batch_options_refuse_a_grid_no_job_could_run(grid: int) -> None:
    with pytest.raises(UsageError, match="0 \\(off\\) or ≥ 2 points per axis") as info:
        BatchOptions(grid=grid)
    assert info.value.option == "grid"


def test_batch_refuses_a_grid_of_one_point_before_any_job() -> None:
    result = run("batch", MASS_SPRING, "--grid", "1")
    assert_bad_input(result, "--grid:", "≥ 2 points per axis")


def test_the_work_estimate_takes_options_built_directly_too(mass_spring: Prepared) -> None:
    built = check_options(mass_spring, grid=0, conditions="auto", elevate=0)
    direct = CheckOptions(grid=0)  # elevate=0: one integer for every parameter
    assert work_estimate(mass_spring, direct) == work_estimate(mass_spring, built)
