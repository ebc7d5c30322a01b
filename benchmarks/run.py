"""Benchmarks: lpvtool's LMI path against peers measured in the same run.

Prints ratios only; nothing here is asserted (tests never assert wall-clock times).
``make bench`` runs all of it; docs/benchmarks.md records a run.

0. bench_lmi: the LMI stage (assembly, Clarabel, verification) against Clarabel alone
   and against CVXPY + Clarabel, at 16 and 1,024 vertices (n = 4, vertex conditions);
   bench_startup: start-up against the bare interpreter, and `check specs/buck.yaml`
   against commit 7827881.
   bench_scale (last): `lpvtool check` at q = 10, n = 8 and q = 1, n = 40 against
   Clarabel's own time in the same run, and two over-limit refusals.

1. The buck converter's all-pairs closed-loop QS problem (16 LMIs) solved with
   lpvtool's PICOS→Clarabel bridge vs PICOS's CVXOPT interface.
2. The buck converter's all-pairs γ_min problem, same two.
3. The same γ_min through an independent CVXPY formulation with Clarabel (the peer),
   to show what the PICOS layer costs.
"""

from __future__ import annotations

import os

# As the lpvtool command does (lpvtool.cli.main): OpenBLAS on one thread, set before
# numpy is imported. Its idle worker threads would otherwise spin and count as this
# process's CPU time. The child processes of bench_startup decide for themselves.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from bench_simulate import timeit  # noqa: E402

from lpvtool.design import design_at_vertices  # noqa: E402
from lpvtool.lmi import SolverOptions, solve_lmi, terms_for  # noqa: E402
from lpvtool.lmi.conic.scaling import choose_scaling  # noqa: E402
from lpvtool.lmi.data import closed_loop_data  # noqa: E402
from lpvtool.plant.model import build_model  # noqa: E402
from lpvtool.spec import load_spec  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    import bench_lmi
    import bench_startup

    bench_lmi.main()
    print()
    bench_startup.main()
    print()
    spec = load_spec(ROOT / "specs" / "buck.yaml")
    model = build_model(spec)
    gains = design_at_vertices(model, spec.design)
    data = closed_loop_data(model, gains.K)
    terms = terms_for("all_pairs", 4)
    rows = []
    for label, kwargs in [
        ("closed_loop_qs (16 LMIs)", {"problem": "lyapunov"}),
        ("gamma_min (16 LMIs)", {"problem": "brl", "minimise_gamma": True}),
    ]:
        t_cl = timeit(
            lambda kw=kwargs: solve_lmi(terms=terms, data=data, options=SolverOptions(), **kw)
        )
        t_cv = timeit(
            lambda kw=kwargs: solve_lmi(
                terms=terms, data=data, options=SolverOptions(solver="cvxopt"), **kw
            )
        )
        rows.append((label, "PICOS+CVXOPT", t_cl, t_cv))
    # (lpvtool's default path is the direct Clarabel assembly; CVXOPT goes through PICOS)

    try:
        import cvxpy as cp

        scaling = choose_scaling([data[p] for t in terms for p in t])
        sdata = {p: scaling.data(data[p]) for t in terms for p in t}

        def peer() -> float:
            Q = cp.Variable((2, 2), symmetric=True)
            g = cp.Variable()
            cons = [Q >> 1e-7 * np.eye(2)]
            for ((i, j),) in terms:
                d = sdata[(i, j)]
                F = cp.bmat(
                    [
                        [d.A @ Q + Q @ d.A.T, d.Bw, Q @ d.C.T],
                        [d.Bw.T, -g * np.eye(1), d.Dw.T],
                        [d.C @ Q, d.Dw, -g * np.eye(2)],
                    ]
                )
                cons.append((F + F.T) / 2 << -1e-7 * np.eye(5))
            prob = cp.Problem(cp.Minimize(g), cons)
            prob.solve(solver="CLARABEL")
            return float(g.value)

        t_cl = timeit(
            lambda: solve_lmi("brl", terms, data, minimise_gamma=True, options=SolverOptions())
        )
        rows.append(("gamma_min (16 LMIs)", "CVXPY+Clarabel", t_cl, timeit(peer)))
    except ImportError:  # cvxpy is a test extra
        pass

    print(f"{'problem':28} {'peer':16} {'lpvtool [ms]':>13} {'peer [ms]':>10} {'speed-up':>9}")
    for label, peer_name, ours, theirs in rows:
        print(
            f"{label:28} {peer_name:16} {ours * 1e3:13.1f} {theirs * 1e3:10.1f} "
            f"{theirs / ours:8.2f}x"
        )
    print("(lpvtool times include scaling and the verification of the certificate)")
    print()
    from bench_simulate import main as bench_simulate

    bench_simulate()
    print()
    import bench_scale

    bench_scale.main()


if __name__ == "__main__":
    main()
