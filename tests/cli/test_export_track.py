"""``lpvtool export``: the tracking law u = u_d − K(θ)(x − x_d) (Fig. 8, eq. 34), issue 21.

The generated C and Python evaluate :meth:`lpvtool.export.ScheduledLaw.track` in its
order, so in double they equal it bit for bit, on 10^5 points inside and outside the box.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.util
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lpvtool.export import ScheduledLaw, c_source, identity_of, python_source

CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(
    CC is None, reason="no C compiler (cc) on PATH: the C export is not compiled"
)
POINTS = 100_000


def _law(saturate: bool = True) -> ScheduledLaw:
    rng = np.random.default_rng(34)
    return ScheduledLaw(
        parameters=("E", "R"),
        states=("v_c", "i_L"),
        inputs=("u",),
        lower=np.array([20.0, 0.1]),
        upper=np.array([40.0, 3.0]),
        K=rng.normal(size=(4, 1, 2)) * np.array([0.01, 2.0]),
        policy="flag",
        saturate=saturate,
        input_lower=np.array([0.0]),
        input_upper=np.array([1.0]),
    )


def _identity() -> Any:
    report = {"name": "t", "verdict": "certified", "tests": []}
    return identity_of(
        spec_sha256=hashlib.sha256(b"name: t\n").hexdigest(),
        spec_file="t.yaml",
        options={},
        report=report,
        report_file="t_report.json",
        rates=[("E", None), ("R", None)],
        version="test",
    )


def _points(law: ScheduledLaw, count: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(8)
    w = law.upper - law.lower
    theta = law.lower - w / 2 + rng.random((count, 2)) * 2 * w
    x_d = np.array([15.0, 5.0]) + rng.normal(size=(count, 2))
    x = x_d + rng.normal(size=(count, 2)) * np.array([3.0, 0.3])
    u_d = rng.random((count, 1))
    return theta, x, x_d, u_d


def _bits_equal(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(b, dtype=float)
    return a.shape == b.shape and bool(np.array_equal(a.view(np.int64), b.view(np.int64)))


@needs_cc
def test_c_track_is_bit_exact_with_saturation(tmp_path: Path) -> None:
    law = _law()
    code = c_source(law, _identity(), prefix="t_controller", precision="double")
    (tmp_path / "t_controller.h").write_text(code.header)
    (tmp_path / "t_controller.c").write_text(code.source)
    lib_path = tmp_path / "libt.so"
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
            str(lib_path),
            str(tmp_path / "t_controller.c"),
            "-lm",
        ],
        check=True,
        capture_output=True,
    )
    lib = ctypes.CDLL(str(lib_path))
    theta, x, x_d, u_d = (np.ascontiguousarray(a) for a in _points(law, POINTS))
    u = np.full((POINTS, 1), 12345.0)
    status = np.full(POINTS, -1, dtype=np.intc)
    dp = ctypes.POINTER(ctypes.c_double)
    lib.t_controller_track_many(
        ctypes.c_size_t(POINTS),
        *(a.ctypes.data_as(dp) for a in (theta, x, x_d, u_d, u)),
        status.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
    )
    expected = law.track(theta, x, x_d, u_d)
    assert _bits_equal(u, expected)
    assert np.array_equal(status, law.status(theta))
    assert np.any(u == 0.0) and np.any(u == 1.0) and np.any((u > 0) & (u < 1))
    # with x = x_d the law gives u_d itself (inside the bounds)
    same = law.track(theta[:10], x_d[:10], x_d[:10], u_d[:10])
    assert _bits_equal(same, u_d[:10])


def test_python_track_is_bit_exact(tmp_path: Path) -> None:
    law = _law()
    path = tmp_path / "t_controller.py"
    path.write_text(python_source(law, _identity()))
    spec = importlib.util.spec_from_file_location("t_controller", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    theta, x, x_d, u_d = _points(law, 20_000)
    got = np.array(
        [module.track(*(a.tolist() for a in p))[1] for p in zip(theta, x, x_d, u_d, strict=True)]
    )
    assert _bits_equal(got, law.track(theta, x, x_d, u_d))


def test_operation_count_of_track() -> None:
    law = _law(saturate=False)
    ops = law.operations()
    assert ops.track_flops == ops.control_flops + len(law.states)


# -- float, scheduled on ξ = f(θ): f's own float32 error enters the documented bound ----


def _scheduled_law() -> ScheduledLaw:
    """θ = (E, R, T); ξ = (E, 1/R, 2E/R − 1/(3T), (E + 1)/(R T)), as the export tests use."""
    import sympy

    from lpvtool.export.schedule import Scheduling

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
        lower=np.array([0.0, 1 / 3, -1.0, 0.2]),
        upper=np.array([40.0, 10.0, 600.0, 700.0]),
        K=K,
        policy="clip",
        scheduling=scheduling,
    )


@needs_cc
def test_c_float_scheduled_on_xi_is_within_the_documented_bound(tmp_path: Path) -> None:
    law = _scheduled_law()
    code = c_source(law, _identity(), prefix="s_controller", precision="float")
    (tmp_path / "s_controller.h").write_text(code.header)
    (tmp_path / "s_controller.c").write_text(code.source)
    lib_path = tmp_path / "libs.so"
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
            str(lib_path),
            str(tmp_path / "s_controller.c"),
            "-lm",
        ],
        check=True,
        capture_output=True,
    )
    lib = ctypes.CDLL(str(lib_path))
    rng = np.random.default_rng(12)
    lo, hi = np.array([0.0, 0.1, 0.5]), np.array([40.0, 3.0, 2.0])
    theta32 = (lo - (hi - lo) / 4 + rng.random((POINTS, 3)) * 1.5 * (hi - lo)).astype(np.float32)
    K32 = np.full((POINTS, 2), 12345.0, dtype=np.float32)
    status = np.full(POINTS, -1, dtype=np.intc)
    fp = ctypes.POINTER(ctypes.c_float)
    lib.s_controller_gain_many(
        ctypes.c_size_t(POINTS),
        np.ascontiguousarray(theta32).ctypes.data_as(fp),
        K32.ctypes.data_as(fp),
        status.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
    )
    reference = law.gain(theta32.astype(np.float64)).reshape(POINTS, 2)
    error = np.abs(K32.astype(np.float64) - reference)
    bound = law.float_error_bound().reshape(2)
    assert np.all(error <= bound), (error.max(axis=0), bound)
    assert error.max() > 0  # the build is really float32
    assert "In float, |K_float - K| <=" in code.header
