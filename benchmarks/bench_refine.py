"""Benchmark: the default check with adaptive refinement of γ_min (issue 19) against
today's conditions (refinement off: an LMI budget of 9), measured in the same run.

Per spec: proven γ_min, the common-Q floor, the LMIs, why refinement stopped, and the
CPU time (``time.process_time``, median of ``REPEATS``) of the whole ``run_check`` with
and without refinement.  Targets (issue 19): γ_min ≤ 23.06 on buck and buck_inv_r, using
≤ 3× the CPU of today's check.  Prints ratios; asserts nothing (tests never time).

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=. python benchmarks/bench_refine.py
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import statistics  # noqa: E402
import time  # noqa: E402

from lpvtool.analysis import CheckOptions, run_check  # noqa: E402
from lpvtool.analysis.refine import RefineBudget  # noqa: E402
from lpvtool.design import design_at_vertices  # noqa: E402
from lpvtool.plant.model import build_model  # noqa: E402
from lpvtool.spec import load_spec  # noqa: E402

SPECS = ("specs/buck.yaml", "specs/buck_inv_r.yaml")
REPEATS = 3


def _run(path: str, refine: RefineBudget) -> tuple[float, object]:
    spec = load_spec(path)
    model = build_model(spec)
    gains = design_at_vertices(model, spec.design)
    options = CheckOptions(gamma=spec.analysis.gamma, Pi=spec.analysis.Pi, refine=refine)
    t0 = time.process_time()
    res = run_check(model, gains, options)
    return time.process_time() - t0, next(t for t in res.tests if t.name == "l2_gain")


def main() -> None:
    for path in SPECS:
        today = [_run(path, RefineBudget(max_lmis=9)) for _ in range(REPEATS)]
        refined = [_run(path, RefineBudget()) for _ in range(REPEATS)]
        t_today = statistics.median(t for t, _ in today)
        t_ref = statistics.median(t for t, _ in refined)
        l2_today, l2 = today[0][1], refined[0][1]
        ref = l2.refinement  # type: ignore[attr-defined]
        print(
            f"{path}: γ_min {l2_today.gamma_min.gamma:.4g} → {l2.gamma_min.gamma:.4g} "  # type: ignore[attr-defined]
            f"(floor {ref.floor:.5g}, {ref.n_lmis} LMIs, stopped: {ref.stopped}); "
            f"CPU {t_today:.2f} s → {t_ref:.2f} s ({t_ref / t_today:.2f}×)"
        )


if __name__ == "__main__":
    main()
