"""Benchmark: the zoh discretisation with its rigorous remainder (issue 20) against the
continuous check of the same spec, measured in the same run.

Per sample time: the discretisation's CPU (``lpvtool.plant.discretize.discretize_zoh``,
on the buck: degree 2 and 16 cells at both, which certify quadratic stability since the
Stein LMIs are solved and proven in δ-operator form), the cells' largest remainder on
A_d and B_d, and the whole discretised check (discretisation, dlqr at the vertices,
``run_check`` with the cells' Bernstein LMIs and one Q), beside the CPU of the continuous
``run_check`` of specs/buck.yaml (its default options, gains designed once). Target
(issue 20): the whole discretised check ≤ 5× the continuous one (the ratio is printed).
Interleaved runs, the least CPU of each (benchmarks/timing.py). Prints ratios; asserts
nothing (tests never time).

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=. python benchmarks/bench_discretize.py
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from timing import interleaved_min  # noqa: E402

from lpvtool.analysis import CheckOptions, run_check  # noqa: E402
from lpvtool.design import design_at_vertices  # noqa: E402
from lpvtool.plant.discretize import discretize_zoh  # noqa: E402
from lpvtool.plant.model import build_model  # noqa: E402
from lpvtool.spec import load_spec  # noqa: E402

SPEC = "specs/buck.yaml"
SAMPLE_TIMES = (1e-5, 5e-5)
#: (degree, cells) per sample time.
COVER = {1e-5: (2, 16), 5e-5: (2, 16)}
REPEATS = 2


def main() -> None:
    spec = load_spec(SPEC)
    model = build_model(spec)
    gains = design_at_vertices(model, spec.design)
    options = CheckOptions(gamma=spec.analysis.gamma, Pi=spec.analysis.Pi)

    def discrete_check(Ts: float) -> object:
        zoh = discretize_zoh(model, Ts, degree=COVER[Ts][0], cells=COVER[Ts][1])
        return run_check(zoh.model, design_at_vertices(zoh.model, spec.design), options)

    fns = {
        "continuous check": lambda: run_check(model, gains, options),
        **{
            f"zoh Ts = {Ts:g}": (
                lambda Ts=Ts: discretize_zoh(model, Ts, degree=COVER[Ts][0], cells=COVER[Ts][1])
            )
            for Ts in SAMPLE_TIMES
        },
        **{
            f"discrete check Ts = {Ts:g}": (lambda Ts=Ts: discrete_check(Ts)) for Ts in SAMPLE_TIMES
        },
    }
    best = interleaved_min(fns, REPEATS)
    base = best["continuous check"]
    print(f"{SPEC}: continuous check {base:.2f} s of CPU")
    for Ts in SAMPLE_TIMES:
        zoh = discretize_zoh(model, Ts, degree=COVER[Ts][0], cells=COVER[Ts][1])
        largest = zoh.cell_bound_max()
        t = best[f"zoh Ts = {Ts:g}"]
        print(
            f"  zoh Ts = {Ts:g} s, degree {COVER[Ts][0]}, {COVER[Ts][1]} cells: {t:.2f} s of CPU "
            f"({t / base:.2f}× the continuous check); cells' remainder A_d {largest['A']:.2g}, "
            f"B_d {largest['B']:.2g}; whole-box polynomial A_d "
            f"{zoh.model.remainder.as_dict()['max_entry']['A']:.2g}"  # type: ignore[union-attr,index]
        )
        whole = best[f"discrete check Ts = {Ts:g}"]
        print(
            f"  whole discretised check Ts = {Ts:g} s: {whole:.2f} s of CPU, "
            f"ratio {whole / base:.2f}× the continuous check (target ≤ 5×)"
        )


if __name__ == "__main__":
    main()
