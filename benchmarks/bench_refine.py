"""Benchmark: the default check with adaptive refinement of γ_min (issue 19) against
today's conditions (refinement off: an LMI budget of 9), measured in the same run.

Per spec: proven γ_min, the common-Q floor, the LMIs, why refinement stopped, and the
CPU time (``time.process_time``, the least of ``REPEATS``, the two runs interleaved so
that both see the same load) of the whole ``run_check`` with and without refinement.
The peer: the same floor (one Q, (23) at the validation grid's points, γ minimised)
solved by an independent CVXPY formulation (tests/peers_cvxpy.py) in the same run, and
proven γ / the peer's floor.  Targets (issue 19): γ_min ≤ 23.06 on buck and buck_inv_r,
using ≤ 3× the CPU of today's check; within 5 % of the floor on the covering example
(tests/data/refine/sqrt_cover.yaml, ``--cover``).  Prints ratios; asserts nothing
(tests never time).

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=. python benchmarks/bench_refine.py
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import peers_cvxpy as peer  # noqa: E402

from lpvtool.analysis import CheckOptions, run_check  # noqa: E402
from lpvtool.analysis.grid import grid_data  # noqa: E402
from lpvtool.analysis.refine import RefineBudget  # noqa: E402
from lpvtool.analysis.results import TruePlant  # noqa: E402
from lpvtool.design import design_at_vertices  # noqa: E402
from lpvtool.lmi.families import LoopData  # noqa: E402
from lpvtool.plant.cover import auto_cover, schedule_model  # noqa: E402
from lpvtool.plant.model import build_model  # noqa: E402
from lpvtool.spec import load_spec  # noqa: E402

#: (spec, under --cover)
SPECS = (
    ("specs/buck.yaml", False),
    ("specs/buck_inv_r.yaml", False),
    ("tests/data/refine/sqrt_cover.yaml", True),
)
REPEATS = 5


def _setup(path: str, cover: bool) -> tuple[object, object, object]:
    spec = load_spec(path)
    plant = build_model(spec)
    if not (spec.scheduling or cover):
        return spec, plant, None
    model, cov = (
        schedule_model(plant, spec.scheduling, declared=True)
        if spec.scheduling
        else auto_cover(plant)
    )
    return spec, model, TruePlant(plant, cov.schedule(plant.parameter_names), cov)


def _run(path: str, cover: bool, refine: RefineBudget) -> tuple[float, object]:
    spec, model, truth = _setup(path, cover)
    gains = design_at_vertices(model, spec.design)  # type: ignore[arg-type]
    options = CheckOptions(gamma=spec.analysis.gamma, Pi=spec.analysis.Pi, refine=refine)  # type: ignore[attr-defined]
    t0 = time.process_time()
    res = run_check(model, gains, options, truth=truth)  # type: ignore[arg-type]
    return time.process_time() - t0, next(t for t in res.tests if t.name == "l2_gain")


def _peer_floor(path: str, cover: bool) -> float | None:
    """The floor by the CVXPY peer: one Q, (23) at the grid's points, γ minimised."""
    spec, model, truth = _setup(path, cover)
    K = design_at_vertices(model, spec.design).K  # type: ignore[arg-type]
    plant = truth.model if truth is not None else model  # type: ignore[attr-defined]
    g = grid_data(
        plant,  # type: ignore[arg-type]
        K,
        11,
        controller=model.polytope,  # type: ignore[attr-defined]
        schedule=truth.schedule if truth is not None else None,  # type: ignore[attr-defined]
    )
    data = {(k, k): LoopData(g.A[k], g.Bw[k], g.C[k], g.Dw[k]) for k in range(len(g.theta))}
    return peer.peer_gamma_min([[(k, k)] for k in range(len(g.theta))], data).gamma


def main() -> None:
    for path, cover in SPECS:
        _run(path, cover, RefineBudget(max_lmis=9))  # warm-up: imports, caches
        today, refined = [], []
        for _ in range(REPEATS):
            today.append(_run(path, cover, RefineBudget(max_lmis=9)))
            refined.append(_run(path, cover, RefineBudget()))
        peer_floor = _peer_floor(path, cover)
        t_today = min(t for t, _ in today)
        t_ref = min(t for t, _ in refined)
        l2_today, l2 = today[0][1], refined[0][1]
        ref = l2.refinement  # type: ignore[attr-defined]
        print(
            f"{path}: γ_min {l2_today.gamma_min.gamma:.4g} → {l2.gamma_min.gamma:.4g} "  # type: ignore[attr-defined]
            f"(floor {ref.floor:.5g}, {ref.n_lmis} LMIs, stopped: {ref.stopped}); "
            f"CPU {t_today:.2f} s → {t_ref:.2f} s ({t_ref / t_today:.2f}×); "
            + (
                f"peer (CVXPY) floor {peer_floor:.5g}, proven / peer floor "
                f"{l2.gamma_min.gamma / peer_floor:.3f}"  # type: ignore[attr-defined]
                if peer_floor
                else "peer floor: no answer"
            )
        )


if __name__ == "__main__":
    main()
