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
computes u, α and the metrics). Prints the CPU times measured in this run
(``time.process_time``, interleaved runs, the least of each: :mod:`timing`) and their
ratios, and each contender's largest error on those samples against a tight-tolerance
reference (Radau, rtol 1e-12, atol 1e-14, on the hand-written closed loop), so that a
faster run is seen to be no less accurate. Also timed, for information: lpvtool's
sampled-data run at Ts = 1e-5 s (``SampledData``). Asserts nothing.

lpvtool's compiled A(θ), B(θ) and denominators are kept per model
(:mod:`lpvtool.simulate.memo`): the first run pays for them (about 2 ms), as
python-control's system is built once outside its timings.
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
from lpvtool.simulate.sampled import SampledData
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

    import scipy.integrate

    tight = scipy.integrate.solve_ivp(
        lambda t, x: updfcn(t, x, np.zeros(0), {}),
        (0.0, t_final),
        scenario.x0,
        method="Radau",
        rtol=1e-12,
        atol=1e-14,
        t_eval=T,
    ).y

    def error(x: np.ndarray) -> float:
        return float(np.max(np.abs(x - tight)))

    result = ours()()
    run = result.runs[0]  # type: ignore[attr-defined]
    errors = {"ours": error(np.array([np.interp(T, run.t, run.x[:, j]) for j in range(2)]))}
    radau = dataclasses.replace(scenario.solver, method="Radau")
    run_r = simulate(  # type: ignore[attr-defined]
        model, gains, dataclasses.replace(scenario, solver=radau), design=spec.design
    ).runs[0]
    errors["ours_radau"] = error(np.array([np.interp(T, run_r.t, run_r.x[:, j]) for j in range(2)]))
    for method, key in (("RK45", "rk45"), ("Radau", "radau"), ("LSODA", "lsoda")):
        errors[key] = error(np.asarray(peer(method)().states))  # type: ignore[attr-defined]

    sampled = SampledData(1e-5)

    def ours_sampled() -> object:
        return simulate(model, gains, scenario, design=spec.design, sampled=sampled)

    # Interleaved, so that a load spike falls on every contender alike (benchmarks/timing.py).
    times = interleaved_min(
        {
            "ours": ours("LSODA"),
            "ours_radau": ours("Radau"),
            "rk45": peer("RK45"),
            "radau": peer("Radau"),
            "lsoda": peer("LSODA"),
            "sampled": ours_sampled,
        },
        {"ours": 7, "ours_radau": 5, "rk45": 3, "radau": 5, "lsoda": 7, "sampled": 3},
    )
    t_ours = times["ours"]
    rows = [
        ("lpvtool simulate, LSODA (default)", "ours"),
        ("lpvtool simulate, Radau", "ours_radau"),
        ("python-control, default solver (RK45)", "rk45"),
        ("python-control, Radau", "radau"),
        ("python-control, LSODA", "lsoda"),
    ]
    print(f"buck regulation, measured α, {t_final:g} s, rtol={rtol:g}, atol={atol:g}")
    print(f"{'integrator':40} {'CPU [ms]':>9} {'÷ lpvtool LSODA':>16} {'max error':>10}")
    for label, key in rows:
        print(
            f"{label:40} {times[key] * 1e3:9.1f} {times[key] / t_ours:15.2f}x {errors[key]:10.2e}"
        )
    print(f"{'lpvtool sampled data, Ts = 1e-5 s':40} {times['sampled'] * 1e3:9.1f}")
    print(
        f"python-control LSODA / lpvtool LSODA = {times['lsoda'] / t_ours:.2f} "
        "(≥ 1: lpvtool takes at most python-control's CPU time)"
    )
    print(
        f"lpvtool: {run.stats.nfev} RHS calls, {run.stats.njev} Jacobians; errors: max |x - x_ref| "
        "on the 1001 samples, x_ref by Radau at rtol 1e-12, atol 1e-14"
    )
    print(
        "(CPU time, time.process_time, least of interleaved runs; lpvtool times include the "
        "box and singularity scans, u and α at every sample and the metrics)"
    )


if __name__ == "__main__":
    main()
