"""``lpvtool export``: the generated C, Python and JSON evaluate lpvtool's own K(θ).

The C is compiled with the system's ``cc -std=c99 -shared -fPIC`` and called through
ctypes (one batch call per 10^5 θ). In double it must equal
:meth:`lpvtool.export.ScheduledLaw.gain` bit for bit (the same operations in the same
order; ISO C mode keeps GCC from fusing a*b + c), and its α must equal
:func:`lpvtool.plant.polytope.alpha_from_theta` bit for bit. lpvtool's analysis forms
Σ α_i K_i with BLAS (:meth:`~lpvtool.plant.polytope.Polytope.interpolate`), whose order
is the library's: the two agree within :func:`lpvtool.export.blas_difference_bound`.
The float build agrees within :meth:`~lpvtool.export.ScheduledLaw.float_error_bound`.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.util
import json
import os
import shutil
import subprocess
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest
import sympy
from cli_helpers import BASE, assert_bad_input, flat, run

from lpvtool.export import (
    ExportOptions,
    ScheduledLaw,
    Status,
    blas_difference_bound,
    c_source,
    identity_of,
    law_from_lookup,
    lookup_document,
    lookup_schema,
    python_source,
)
from lpvtool.export.identity import TIMING_KEYS, untimed_report_text
from lpvtool.export.schedule import Scheduling
from lpvtool.numerics.evaluate import entry_evaluator
from lpvtool.plant.polytope import Polytope, alpha_from_theta

ROOT = Path(__file__).resolve().parents[2]
SPECS = ROOT / "specs"
CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(
    CC is None, reason="no C compiler (cc) on PATH: the C export is not compiled"
)
POINTS = 100_000


@pytest.fixture(autouse=True)
def _wide_console(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("COLUMNS", "1000")


def _law(*, policy: str = "clip", saturate: bool = True) -> ScheduledLaw:
    """q = 3 (8 vertices), m = 2 inputs, n = 3 states, with gains of mixed magnitudes."""
    rng = np.random.default_rng(21)
    K = rng.normal(size=(8, 2, 3)) * np.array([1e-3, 1.0, 250.0])
    return ScheduledLaw(
        parameters=("E", "R", "T"),
        states=("x1", "x2", "x3"),
        inputs=("u1", "u2"),
        lower=np.array([0.0, 0.1, -2.5]),
        upper=np.array([40.0, 3.0, 7.0]),
        K=K,
        policy=policy,  # type: ignore[arg-type]
        saturate=saturate,
        input_lower=np.array([-50.0, -np.inf]),
        input_upper=np.array([50.0, 120.0]),
    )


def _identity(verdict: str = "certified") -> Any:
    report = {
        "name": "t",
        "verdict": verdict,
        "tests": [{"name": "l2_gain", "status": verdict, "gamma": 2.0}],
    }
    return identity_of(
        spec_sha256=hashlib.sha256(b"name: t\n").hexdigest(),
        spec_file="t.yaml",
        options={"gamma": 2.0},
        report=report,
        report_file="t_report.json",
        rates=[("E", None), ("R", (-1.0, 1.0)), ("T", None)],
        version="test",
    )


def _thetas(law: ScheduledLaw, count: int, seed: int = 0) -> np.ndarray:
    """θ over the box widened by half its width on each side: inside and outside, edges too."""
    rng = np.random.default_rng(seed)
    w = law.upper - law.lower
    th = law.lower - w / 2 + rng.random((count, len(law.parameters))) * 2 * w
    th[:8] = law.lower  # the vertices' corners and exact bounds
    th[8:16] = law.upper
    return th


def _bits_equal(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(b, dtype=float)
    return a.shape == b.shape and bool(np.array_equal(a.view(np.int64), b.view(np.int64)))


def _compile(
    tmp_path: Path, law: ScheduledLaw, precision: str = "double"
) -> tuple[ctypes.CDLL, str]:
    prefix = f"t_{precision}_controller"
    code = c_source(law, _identity(), prefix=prefix, precision=precision)  # type: ignore[arg-type]
    (tmp_path / f"{prefix}.h").write_text(code.header)
    (tmp_path / f"{prefix}.c").write_text(code.source)
    lib = tmp_path / f"lib{prefix}.so"
    subprocess.run(
        [
            CC,
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-shared",
            "-fPIC",
            "-o",
            str(lib),
            str(tmp_path / f"{prefix}.c"),
            "-lm",
        ],
        check=True,
        capture_output=True,
    )
    return ctypes.CDLL(str(lib)), prefix


def _ptr(a: np.ndarray, ctype: Any) -> Any:
    return a.ctypes.data_as(ctypes.POINTER(ctype))


def _c_many(
    lib: ctypes.CDLL,
    prefix: str,
    law: ScheduledLaw,
    theta: np.ndarray,
    x: np.ndarray | None = None,
    dtype: Any = np.float64,
) -> tuple[np.ndarray, np.ndarray]:
    ctype = ctypes.c_double if dtype == np.float64 else ctypes.c_float
    M = theta.shape[0]
    m, n = len(law.inputs), len(law.states)
    th = np.ascontiguousarray(theta, dtype=dtype)
    status = np.full(M, -1, dtype=np.intc)
    if x is None:
        out = np.full((M, m * n), 12345.0, dtype=dtype)
        lib[f"{prefix}_gain_many"](
            ctypes.c_size_t(M), _ptr(th, ctype), _ptr(out, ctype), _ptr(status, ctypes.c_int)
        )
        return out.reshape(M, m, n), status
    xs = np.ascontiguousarray(x, dtype=dtype)
    out = np.full((M, m), 12345.0, dtype=dtype)
    lib[f"{prefix}_control_many"](
        ctypes.c_size_t(M),
        _ptr(th, ctype),
        _ptr(xs, ctype),
        _ptr(out, ctype),
        _ptr(status, ctypes.c_int),
    )
    return out, status


# -- C, double: bit-exact -----------------------------------------------------------


@needs_cc
@pytest.mark.parametrize("policy", ["clip", "flag"])
def test_c_double_gain_is_bit_exact_on_1e5_theta_inside_and_outside_the_box(
    tmp_path: Path, policy: str
) -> None:
    law = _law(policy=policy)
    lib, prefix = _compile(tmp_path, law)
    theta = _thetas(law, POINTS)
    K, status = _c_many(lib, prefix, law, theta)
    assert _bits_equal(K, law.gain(theta))
    assert np.array_equal(status, law.status(theta))
    outside = np.any((theta < law.lower) | (theta > law.upper), axis=1)
    assert 0.5 < outside.mean() < 0.9  # both kinds of θ are exercised
    if policy == "flag":
        assert np.all(status[outside] == Status.OUT_OF_BOX) and np.all(
            status[~outside] == Status.OK
        )
    else:
        assert np.all(status == Status.OK)


@needs_cc
def test_c_alpha_is_lpvtools_alpha_bit_for_bit_and_k_agrees_with_blas_interpolation(
    tmp_path: Path,
) -> None:
    law = _law()
    lib, prefix = _compile(tmp_path, law)
    theta = _thetas(law, 2000, seed=1)
    clipped = np.clip(theta, law.lower, law.upper)
    ours = alpha_from_theta(clipped, law.lower, law.upper)
    c_alpha = np.empty(law.n_vertices)
    fn = lib[f"{prefix}_alpha"]
    for point, expected in zip(theta, ours, strict=True):
        th = np.ascontiguousarray(point)
        assert fn(_ptr(th, ctypes.c_double), _ptr(c_alpha, ctypes.c_double)) == Status.OK
        assert _bits_equal(c_alpha, expected)
    # lpvtool's own K(θ) of analysis/simulate: BLAS order, within the documented bound
    poly = Polytope(law.parameters, law.lower, law.upper)
    theta = _thetas(law, POINTS, seed=2)
    clipped = np.clip(theta, law.lower, law.upper)
    K, _ = _c_many(lib, prefix, law, theta)
    blas = poly.interpolate(law.K, clipped)
    assert np.all(np.abs(K - blas) <= blas_difference_bound(law, clipped))


@needs_cc
def test_c_double_control_is_bit_exact_with_saturation(tmp_path: Path) -> None:
    law = _law(policy="flag", saturate=True)
    lib, prefix = _compile(tmp_path, law)
    theta = _thetas(law, POINTS, seed=3)
    x = np.random.default_rng(4).normal(size=(POINTS, 3)) * 0.2
    u, status = _c_many(lib, prefix, law, theta, x)
    expected = law.control(theta, x)
    assert _bits_equal(u, expected)
    assert np.array_equal(status, law.status(theta))
    assert np.any(u[:, 0] == 50.0) and np.any(u[:, 0] == -50.0) and np.any(u[:, 1] == 120.0)
    assert np.all(u[:, 0] <= 50.0) and np.all(u[:, 0] >= -50.0)


@needs_cc
def test_c_non_finite_theta_returns_not_finite_and_writes_nothing(tmp_path: Path) -> None:
    law = _law(policy="flag")
    lib, prefix = _compile(tmp_path, law)
    theta = np.array([[np.nan, 1.0, 0.0], [1.0, np.inf, 0.0], [1.0, 1.0, -np.inf]])
    K, status = _c_many(lib, prefix, law, theta)
    assert np.all(status == Status.NOT_FINITE)
    assert np.all(K == 12345.0)
    assert np.array_equal(law.status(theta), status)


# -- C, float: a documented bound -------------------------------------------------


@needs_cc
def test_c_float_gain_is_within_the_documented_bound(tmp_path: Path) -> None:
    law = _law()
    lib, prefix = _compile(tmp_path, law, precision="float")
    theta32 = _thetas(law, POINTS, seed=5).astype(np.float32)
    K32, status = _c_many(lib, prefix, law, theta32, dtype=np.float32)
    assert np.all(status == Status.OK)
    reference = law.gain(theta32.astype(np.float64))
    error = np.abs(K32.astype(np.float64) - reference)
    bound = law.float_error_bound()
    assert np.all(error <= bound), (error.max(axis=0), bound)
    assert error.max() > 0  # float really is float: the bound is not vacuous


def test_c_float_refuses_a_constant_that_overflows_float32() -> None:
    law = _law()
    big = ScheduledLaw(
        parameters=law.parameters,
        states=law.states,
        inputs=law.inputs,
        lower=law.lower,
        upper=law.upper,
        K=law.K * 1e300,
    )
    with pytest.raises(Exception, match="overflows float32"):
        c_source(big, _identity(), prefix="big", precision="float")


# -- Python and JSON ----------------------------------------------------------------


def _module(tmp_path: Path, law: ScheduledLaw, verdict: str = "certified") -> ModuleType:
    path = tmp_path / "t_controller.py"
    path.write_text(python_source(law, _identity(verdict)))
    spec = importlib.util.spec_from_file_location("t_controller", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_python_module_is_bit_exact_and_dependency_free(tmp_path: Path) -> None:
    law = _law(policy="flag", saturate=True)
    module = _module(tmp_path, law)
    source = (tmp_path / "t_controller.py").read_text()
    imports = [line for line in source.splitlines() if line.startswith(("import ", "from "))]
    assert imports == ["import math"]
    count = POINTS // 5  # pure Python: 2·10^4 points keep the test short
    theta = _thetas(law, count, seed=6)
    x = np.random.default_rng(7).normal(size=(count, 3)) * 0.2
    gains = np.empty((count, 2, 3))
    us = np.empty((count, 2))
    codes = np.empty(count, dtype=int)
    for p in range(count):
        codes[p], K = module.gain(theta[p].tolist())
        gains[p] = K
        _, us[p] = module.control(theta[p].tolist(), x[p].tolist())
    assert _bits_equal(gains, law.gain(theta))
    assert _bits_equal(us, law.control(theta, x))
    assert np.array_equal(codes, law.status(theta))
    assert module.gain([float("nan"), 1.0, 1.0]) == (Status.NOT_FINITE, None)
    assert (
        module.CERTIFIED is True and module.SPEC_SHA256 == hashlib.sha256(b"name: t\n").hexdigest()
    )


def test_json_lookup_validates_against_its_schema_and_round_trips(tmp_path: Path) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    law = _law(policy="flag", saturate=True)
    text = json.dumps(lookup_document(law, _identity()), indent=2, allow_nan=False)
    doc = json.loads(text)
    jsonschema.validate(doc, lookup_schema())
    assert list(doc)[0] == "notice" and doc["notice"].startswith("CERTIFIED: ")
    back = law_from_lookup(doc)
    theta = _thetas(law, POINTS, seed=8)
    x = np.random.default_rng(9).normal(size=(POINTS, 3))
    assert _bits_equal(back.gain(theta), law.gain(theta))
    assert _bits_equal(back.control(theta, x), law.control(theta, x))
    assert back.policy == "flag" and back.saturate
    assert doc["saturation"]["lower"] == [-50.0, None]
    bad = dict(doc, format_version=2)
    with pytest.raises(Exception, match="format_version 1"):
        law_from_lookup(bad)


def test_uncertified_files_say_so_on_their_first_line(tmp_path: Path) -> None:
    law = _law()
    ident = _identity("refuted")
    first = ident.first_line()
    assert first.startswith("UNCERTIFIED: ") and "refuted" in first
    code = c_source(law, ident, prefix="t", precision="double")
    assert code.header.startswith("/* UNCERTIFIED: ") and code.source.startswith("/* UNCERTIFIED: ")
    assert python_source(law, ident).startswith('"""UNCERTIFIED: ')
    assert lookup_document(law, ident)["notice"].startswith("UNCERTIFIED: ")


def test_export_options_refuse_float_outside_c() -> None:
    with pytest.raises(Exception, match="--precision float applies to --format c only"):
        ExportOptions(format="json", precision="float")


# -- the command --------------------------------------------------------------------


def test_help_gives_an_example_and_the_exit_codes() -> None:
    result = run("export", "--help")
    assert result.exit_code == 0
    shown = flat(result.stdout)
    assert shown.count("Example:") == 1 and "lpvtool export" in shown
    assert (
        "Exit codes" in shown and "2 bad input or usage" in shown and "--allow-uncertified" in shown
    )


@pytest.mark.parametrize("kind", ["missing", "file"])
def test_a_missing_or_non_folder_dir_is_exit_2_before_any_work(tmp_path: Path, kind: str) -> None:
    target = tmp_path / "nowhere"
    if kind == "file":
        target.write_text("")
    result = run("export", SPECS / "mass_spring.yaml", "-o", target)
    assert_bad_input(result, f"-o {target}")
    assert not list(tmp_path.glob("*controller*"))


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_an_unwritable_dir_is_exit_2(tmp_path: Path) -> None:
    target = tmp_path / "ro"
    target.mkdir()
    target.chmod(0o500)
    try:
        assert_bad_input(run("export", SPECS / "mass_spring.yaml", "-o", target), "not writable")
    finally:
        target.chmod(0o700)


def test_saturation_without_input_bounds_is_refused_before_the_check(tmp_path: Path) -> None:
    result = run("export", SPECS / "mass_spring.yaml", "--saturate", "-o", tmp_path)
    assert_bad_input(result, "--saturate", "declares none")
    assert list(tmp_path.iterdir()) == []


def test_float_for_a_controller_scheduled_on_xi_states_its_bound(tmp_path: Path) -> None:
    """Scheduled on ξ = f(θ), the float build carries the bound with f's own error in it."""
    result = run(
        "export",
        SPECS / "buck_inv_r.yaml",
        "--precision",
        "float",
        "--allow-uncertified",
        "-o",
        tmp_path,
    )
    assert result.exit_code == 1, result.output  # written; the check's verdict is refuted (γ)
    header = (tmp_path / "buck_inv_r_controller.h").read_text()
    assert "In float, |K_float - K| <=" in header and "typedef float" in header


def test_an_uncertified_spec_exports_only_with_allow_uncertified(tmp_path: Path) -> None:
    spec = SPECS / "remark_3_1_2.yaml"
    result = run("export", spec, "-f", "python", "-o", tmp_path, "-q")
    assert_bad_input(result, "verdict is refuted", "--allow-uncertified")
    assert list(tmp_path.iterdir()) == []
    result = run("export", spec, "-f", "python", "-o", tmp_path, "-q", "--allow-uncertified")
    assert result.exit_code == 1, result.output  # written, and the exit code is check's
    module = (tmp_path / "remark_3_1_2_controller.py").read_text()
    assert module.startswith('"""UNCERTIFIED: lpvtool check gave the verdict refuted')
    assert "CERTIFIED = False" in module


@needs_cc
def test_export_c_end_to_end_carries_the_certificate_identity(tmp_path: Path) -> None:
    spec = SPECS / "mass_spring.yaml"
    result = run("export", spec, "-o", tmp_path, "-q")
    assert result.exit_code == 0, result.output
    assert "mass_spring_controller_gain: 11 floating-point operations" in result.stdout
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [
        "mass_spring_controller.c",
        "mass_spring_controller.h",
        "mass_spring_controller_report.json",
    ]
    header = (tmp_path / "mass_spring_controller.h").read_text()
    source = (tmp_path / "mass_spring_controller.c").read_text()
    assert header.startswith("/* CERTIFIED: ") and source.startswith("/* CERTIFIED: ")
    report_bytes = (tmp_path / "mass_spring_controller_report.json").read_bytes()
    report = json.loads(report_bytes)
    assert report["verdict"] == "certified"
    # the report names the spec and carries the model, so a third party can re-verify it
    assert report["spec_sha256"] == hashlib.sha256(spec.read_bytes()).hexdigest()
    assert report["matrices"]["A"] == [["0", "1"], ["-theta/2", "-1/4"]]
    for text in (header, source):
        assert hashlib.sha256(spec.read_bytes()).hexdigest() in text
        assert hashlib.sha256(report_bytes).hexdigest() in text
        assert hashlib.sha256(untimed_report_text(report).encode()).hexdigest() in text
    assert not TIMING_KEYS & set(json.loads(untimed_report_text(report)))
    # the gains in the C are the report's
    lib = tmp_path / "libms.so"
    subprocess.run(
        [
            CC,
            "-std=c99",
            "-shared",
            "-fPIC",
            "-o",
            str(lib),
            str(tmp_path / "mass_spring_controller.c"),
            "-lm",
        ],
        check=True,
    )
    dll = ctypes.CDLL(str(lib))
    K = np.empty(2)
    for i, vertex in enumerate(report["design"]["vertices"]):
        th = np.array([vertex["theta"]["theta"]])
        assert (
            dll.mass_spring_controller_gain(_ptr(th, ctypes.c_double), _ptr(K, ctypes.c_double))
            == 0
        )
        assert K.tolist() == report["gains"][i][0]


# -- controllers scheduled on ξ = f(θ) (scheduling: variables, --cover) -------------


def _scheduled_law(policy: str = "flag") -> ScheduledLaw:
    """θ = (E, R, T); ξ = (E, 1/R, 2E/R − 1/(3T), (E + 1)/(R T)): 16 vertices, m = 1, n = 2."""
    E, R, T = (sympy.Symbol(n, real=True) for n in ("E", "R", "T"))
    exprs = (E, 1 / R, 2 * E / R - sympy.Rational(1, 3) / T, (E + 1) / (R * T))
    scheduling = Scheduling(
        parameters=("E", "R", "T"),
        lower=np.array([0.0, 0.1, 0.5]),
        upper=np.array([40.0, 3.0, 2.0]),
        coordinates=("E", "rho", "mu", "nu"),
        expressions=exprs,
    )
    K = np.random.default_rng(22).normal(size=(16, 1, 2)) * np.array([0.01, 3.0])
    return ScheduledLaw(
        parameters=("E", "rho", "mu", "nu"),
        states=("v", "i"),
        inputs=("u",),
        lower=np.array([0.0, 1 / 3, -1.0, 0.2]),  # mu, nu narrower than their range:
        upper=np.array([40.0, 10.0, 600.0, 700.0]),  # ξ gets clipped too
        K=K,
        policy=policy,  # type: ignore[arg-type]
        scheduling=scheduling,
    )


def _theta_scheduled(count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = np.array([0.0, 0.1, 0.5]), np.array([40.0, 3.0, 2.0])
    w = hi - lo
    return lo - w / 4 + rng.random((count, 3)) * 1.5 * w


@needs_cc
def test_c_scheduled_on_xi_is_bit_exact_and_xi_matches_lpvtools_own(tmp_path: Path) -> None:
    law = _scheduled_law()
    lib, prefix = _compile(tmp_path, law)
    theta = _theta_scheduled(POINTS, seed=10)
    K, status = _c_many(lib, prefix, law, theta)
    assert _bits_equal(K, law.gain(theta))
    assert np.array_equal(status, law.status(theta))
    assert np.any(status == Status.OUT_OF_BOX) and np.any(status == Status.OK)
    # ξ against lpvtool's own evaluator (sympy.lambdify, as Covering.schedule): 1/R and
    # E/R come out bit for bit; the other orders of products differ by a few ulp at most
    assert sch_agrees(law, theta)


def sch_agrees(law: ScheduledLaw, theta: np.ndarray) -> bool:
    sch = law.scheduling
    assert sch is not None
    clipped = np.clip(theta, sch.lower, sch.upper)
    ours = sch.evaluate(clipped)
    theirs = entry_evaluator(sch.symbols, list(sch.expressions))(clipped)
    assert _bits_equal(ours[:, :2], theirs[:, :2])
    ulp = np.spacing(np.abs(theirs))
    return bool(np.all(np.abs(ours - theirs) <= 4 * ulp))


def test_python_and_json_scheduled_on_xi_are_bit_exact(tmp_path: Path) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    law = _scheduled_law()
    module = _module(tmp_path, law)
    theta = _theta_scheduled(POINTS // 5, seed=11)
    gains = np.array([module.gain(t.tolist())[1] for t in theta])
    assert _bits_equal(gains, law.gain(theta))
    doc = json.loads(json.dumps(lookup_document(law, _identity())))
    jsonschema.validate(doc, lookup_schema())
    assert doc["scheduling"]["coordinates"][1] == {
        "name": "rho",
        "expression": "1/R",
        "python": "(1.0 / (t[1]))",
        "c": "(0x1.0000000000000p+0 / (t[1]))",
    }
    back = law_from_lookup(doc)
    assert _bits_equal(back.gain(theta), law.gain(theta))


def test_a_scheduling_expression_with_a_function_is_refused() -> None:
    R = sympy.Symbol("R", real=True)
    with pytest.raises(Exception, match=r"scheduling coordinate s = sin\(R\).*found sin\(R\)"):
        Scheduling(
            parameters=("R",),
            lower=np.array([0.1]),
            upper=np.array([3.0]),
            coordinates=("s",),
            expressions=(sympy.sin(R),),
        )


@needs_cc
def test_export_of_declared_scheduling_variables_equals_the_simulated_controller(
    tmp_path: Path,
) -> None:
    from lpvtool.pipeline.run import design_for, prepare
    from lpvtool.spec import load_spec

    spec = SPECS / "buck_inv_r.yaml"  # rho = 1/R; its check is refuted at γ = 0.01
    result = run("export", spec, "-o", tmp_path, "-q", "--allow-uncertified")
    assert result.exit_code == 1, result.output
    source = (tmp_path / "buck_inv_r_controller.c").read_text()
    assert source.startswith("/* UNCERTIFIED: ") and "rho = 1/R" in source
    lib = tmp_path / "libinv.so"
    subprocess.run(
        [
            CC,
            "-std=c99",
            "-shared",
            "-fPIC",
            "-o",
            str(lib),
            str(tmp_path / "buck_inv_r_controller.c"),
            "-lm",
        ],
        check=True,
    )
    dll = ctypes.CDLL(str(lib))
    prepared = prepare(load_spec(spec), str(spec))
    assert prepared.truth is not None
    gains = design_for(prepared)
    plant_box = prepared.truth.model.polytope
    theta = np.random.default_rng(12).random((POINTS, 2)) * [60.0, 4.0] + [-10.0, -0.4]
    theta[:, 1] = np.where(theta[:, 1] == 0.0, 0.5, theta[:, 1])
    th = np.ascontiguousarray(theta)
    K = np.empty((POINTS, 2))
    status = np.empty(POINTS, dtype=np.intc)
    dll.buck_inv_r_controller_gain_many(
        ctypes.c_size_t(POINTS),
        _ptr(th, ctypes.c_double),
        _ptr(K, ctypes.c_double),
        _ptr(status, ctypes.c_int),
    )
    assert np.all(status == Status.OK)  # policy clip
    # what simulate computes: ξ = schedule(θ clipped onto the θ box), α(ξ), Σ α_i K_i (BLAS)
    clipped = np.clip(theta, plant_box.lower, plant_box.upper)
    xi = prepared.truth.schedule(clipped)
    poly = prepared.model.polytope
    ours = poly.alpha(xi)
    expected = np.tensordot(ours, gains.K, axes=(1, 0)).reshape(POINTS, 2)
    gamma = 4 * 2.0**-53 / (1 - 4 * 2.0**-53)
    bound = 2 * gamma * np.tensordot(ours, np.abs(gains.K), axes=(1, 0)).reshape(POINTS, 2)
    assert np.all(np.abs(K - expected) <= bound)
    # and bit for bit the fixed order of lpvtool.export.law, on lpvtool's own α
    fixed = ours[:, 0, None] * gains.K[0].reshape(1, 2)
    for i in range(1, 4):
        fixed = fixed + ours[:, i, None] * gains.K[i].reshape(1, 2)
    assert _bits_equal(K, fixed)


def test_an_export_file_that_would_overwrite_the_spec_is_refused(tmp_path: Path) -> None:
    spec = tmp_path / "ms_controller.py"
    spec.write_text(BASE)  # name: ms
    result = run("export", spec, "-f", "python", "-o", tmp_path)
    assert_bad_input(result, "is the input spec")
    assert spec.read_text() == BASE


def test_export_json_with_cover_round_trips_to_the_simulated_controller(tmp_path: Path) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    from lpvtool.pipeline.run import design_for, prepare
    from lpvtool.spec import load_spec

    spec = SPECS / "buck.yaml"  # --cover: rho_1 = 1/R; certified at γ = 500
    result = run("export", spec, "--cover", "--gamma", "500", "-f", "json", "-o", tmp_path, "-q")
    assert result.exit_code == 0, result.output
    doc = json.loads((tmp_path / "buck_controller.json").read_text())
    jsonschema.validate(doc, lookup_schema())
    assert doc["certificate"]["options"]["cover"] is True
    assert [c["expression"] for c in doc["scheduling"]["coordinates"]] == ["E", "1/R"]
    law = law_from_lookup(doc)
    prepared = prepare(load_spec(spec), str(spec), cover=True)
    assert prepared.truth is not None
    gains = design_for(prepared)
    theta = np.random.default_rng(13).random((POINTS, 2)) * [40.0, 2.9] + [0.0, 0.1]
    alpha = prepared.model.polytope.alpha(prepared.truth.schedule(theta))
    fixed = alpha[:, 0, None, None] * gains.K[0]
    for i in range(1, alpha.shape[1]):
        fixed = fixed + alpha[:, i, None, None] * gains.K[i]
    assert _bits_equal(law.gain(theta), fixed)


@pytest.mark.parametrize(
    ("flag", "value", "needle"),
    [
        ("--format", "rust", "--format: expected one of c, json, python, found 'rust'"),
        ("--out-of-box", "wrap", "--out-of-box: expected one of clip, flag"),
        ("--precision", "half", "--precision: expected one of double, float"),
    ],
)
def test_a_bad_choice_is_exit_2_before_the_spec_is_read(
    tmp_path: Path, flag: str, value: str, needle: str
) -> None:
    result = run("export", tmp_path / "absent.yaml", flag, value, "-o", tmp_path)
    assert_bad_input(result, needle)
