"""Benchmark: `lpvtool simulate` on the buck regulation scenario vs python-control.

The closed loop of specs/buck.yaml, scenario ``regulation`` (measured α,
symbolic plant, E = 20 + 18 sin(40πt), R = 1.55 + 1.3 sin(40πt), x0 = [10, 0.5],
0.05 s), is integrated

1. by :func:`lpvtool.simulate.simulate` (its default LSODA, and Radau, both with the
   analytic Jacobian and the θ-dependent matrices cached per time point), and
2. by python-control's ``input_output_response`` on the same closed loop written as
   a ``control.NonlinearIOSystem`` (a plain numpy update function), with the same
   rtol/atol: its default solver (RK45), Radau and LSODA (python-control passes no
   Jacobian, so scipy differences it).

Both produce 1001 uniform output samples (lpvtool also keeps its own steps and
computes u, α and the metrics). Prints the ratio of CPU times measured in this run
(interleaved runs, the least of each: :mod:`timing`), and the largest difference between
the two trajectories; asserts nothing.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path

import numpy as np
from timing import interleaved_min

from lpvtool.design import design_at_vertices
from lpvtool.plant.model import build_model
from lpvtool.simulate import simulate
from lpvtool.spec import load_spec

ROOT = Path(__file__).resolve().parent.parent
SPEC = ROOT / "specs" / "buck.yaml"


def timeit(fn: Callable[[], object], repeat: int = 5) -> float:
    """Least CPU time of ``fn`` over ``repeat`` runs, after a warm-up."""
    return interleaved_min({"fn": fn}, repeat)["fn"]


def main() -> None:
    try:
        import control
    except ImportError:  # python-control is a test extra
        print("bench_simulate: skipped, python-control is not installed (pip install -e '.[test]')")
        return

    spec = load_spec(SPEC)
    model = build_model(spec)
    gains = design_at_vertices(model, spec.design)
    scenario = next(s for s in spec.simulations if s.name == "regulation")
    scenario = dataclasses.replace(scenario, scheduling=("measured",))
    rtol, atol = scenario.solver.rtol, scenario.solver.atol
    t_final = scenario.t_final

    def ours(method: str = "LSODA") -> Callable[[], object]:
        sc = dataclasses.replace(
            scenario, solver=dataclasses.replace(scenario.solver, method=method)
        )
        return lambda: simulate(model, gains, sc, design=spec.design)

    # the same closed loop, by hand: eq. (8) α, K(θ) = Σ α_i K_i, A(θ), B(θ) of eq. (31)
    C = float(spec.constants["C"])
    L = float(spec.constants["L"])
    K_v = gains.K
    lower, upper = model.polytope.lower, model.polytope.upper

    def updfcn(t: float, x: np.ndarray, u: np.ndarray, params: dict) -> np.ndarray:
        E = 20 + 18 * np.sin(40 * np.pi * t)
        R = 1.55 + 1.3 * np.sin(40 * np.pi * t)
        s1 = (E - lower[0]) / (upper[0] - lower[0])
        s2 = (R - lower[1]) / (upper[1] - lower[1])
        alpha = np.array([(1 - s1) * (1 - s2), s1 * (1 - s2), (1 - s1) * s2, s1 * s2])
        K = np.tensordot(alpha, K_v, axes=1)
        A = np.array([[-1 / (R * C), 1 / C], [-1 / L, 0.0]])
        B = np.array([[0.0], [E / L]])
        return A @ x - B @ (K @ x)

    plant = control.NonlinearIOSystem(updfcn, None, inputs=0, outputs=2, states=2, name="buck")
    T = np.linspace(0.0, t_final, 1001)

    def peer(method: str) -> Callable[[], object]:
        def run() -> object:
            return control.input_output_response(
                plant,
                T,
                0,
                X0=scenario.x0,
                solve_ivp_method=method,
                solve_ivp_kwargs={"rtol": rtol, "atol": atol},
            )

        return run

    result = ours()()
    run = result.runs[0]  # type: ignore[attr-defined]
    ref = peer("Radau")()
    x_peer = np.asarray(ref.states)  # type: ignore[attr-defined]
    x_ours = np.array([np.interp(T, run.t, run.x[:, j]) for j in range(2)])
    diff = float(np.max(np.abs(x_ours - x_peer)))

    # Interleaved, so that a load spike falls on every contender alike (benchmarks/timing.py).
    times = interleaved_min(
        {
            "ours": ours("LSODA"),
            "ours_radau": ours("Radau"),
            "rk45": peer("RK45"),
            "radau": peer("Radau"),
            "lsoda": peer("LSODA"),
        },
        {"ours": 5, "ours_radau": 5, "rk45": 3, "radau": 5, "lsoda": 5},
    )
    t_ours, t_ours_radau = times["ours"], times["ours_radau"]
    rows = [
        ("python-control, default solver (RK45)", times["rk45"]),
        ("python-control, Radau", times["radau"]),
        ("python-control, LSODA", times["lsoda"]),
    ]
    print(f"buck regulation, measured α, {t_final:g} s, rtol={rtol:g}, atol={atol:g}")
    print(f"{'integrator':40} {'CPU [ms]':>10} {'vs lpvtool LSODA':>17} {'vs lpvtool Radau':>17}")
    print(f"{'lpvtool simulate, LSODA (default)':40} {t_ours * 1e3:10.1f}")
    print(f"{'lpvtool simulate, Radau':40} {t_ours_radau * 1e3:10.1f}")
    for label, t_peer in rows:
        print(
            f"{label:40} {t_peer * 1e3:10.1f} {t_peer / t_ours:16.2f}x "
            f"{t_peer / t_ours_radau:16.2f}x"
        )
    print(
        f"lpvtool: {run.stats.nfev} RHS calls, {run.stats.njev} Jacobians; "
        f"max |x_lpvtool - x_python-control (Radau)| = {diff:.2e}"
    )
    print(
        "(CPU time, least of 5 interleaved runs, 3 for RK45; lpvtool times include the box "
        "and singularity scans, u and α at every sample and the metrics)"
    )


if __name__ == "__main__":
    main()
