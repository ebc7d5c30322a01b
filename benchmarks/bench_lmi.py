"""Benchmark: the LMI stage against Clarabel's own time and against CVXPY + Clarabel.

For N vertices (n = 4 states, vertex conditions, one LMI per vertex) of a random
plant with a common Lyapunov function, measured in the same run (CPU time, the least of
interleaved runs: :mod:`timing`):

- **stage**: :func:`lpvtool.lmi.solve_lmi` — scaling, the numpy assembly, Clarabel,
  and the float64 interval verification of the certificate on enclosures;
- **clarabel**: Clarabel alone on the same conic data (``DefaultSolver`` set-up and
  ``solve``), the floor any formulation has to pay;
- **cvxpy**: the same LMIs written with CVXPY and solved with Clarabel (build,
  canonicalisation and solve), on the same scaled data, with no verification.

Two families: the Lyapunov test (eq. 11, max t) and γ_min (eq. 23, min γ).  The stage
solves γ_min in the Schur complement of eq. (23) (order n + n_w, in P = Q⁻¹ and γ²);
so for γ_min *clarabel* is Clarabel on that data, *clarabel (23)* Clarabel on (23) in
the symmetric form, *cvxpy* CVXPY on (23) as written, and *cvxpy (Schur)* CVXPY on the
Schur complement, the stage's own LMIs.
Prints ratios only; asserts nothing.  Run through ``benchmarks/run.py`` (``make
bench``), which puts OpenBLAS on one thread as the ``lpvtool`` command does.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from timing import interleaved_min

from lpvtool.lmi import SolverOptions, solve_lmi, terms_for
from lpvtool.lmi.conic.assemble import assemble
from lpvtool.lmi.conic.direct import stack_terms
from lpvtool.lmi.conic.scaling import choose_scaling
from lpvtool.lmi.conic.solve import SolverOptions as _Options
from lpvtool.lmi.families import LoopData, get
from lpvtool.numerics.interval64 import Interval

GAMMA_MARGIN = _Options().gamma_margin


def cpu_time(fn: Callable[[], object], repeat: int = 3) -> float:
    """Least process CPU time of ``fn`` over ``repeat`` runs, after one warm-up."""
    return interleaved_min({"fn": fn}, repeat)["fn"]


def vertex_data(N: int, n: int, seed: int = 0) -> dict[tuple[int, int], LoopData]:
    """Closed loops A_i = A_0 + Δ_i around a stable A_0, small enough for a common Q."""
    rng = np.random.default_rng(seed)
    A0 = rng.normal(size=(n, n)) * 0.3 - 2.0 * np.eye(n)
    Bw = rng.normal(size=(n, 1))
    C = rng.normal(size=(2, n))
    Dw = np.zeros((2, 1))
    return {(i, i): LoopData(A0 + 0.2 * rng.normal(size=(n, n)), Bw, C, Dw) for i in range(N)}


def as_enclosure(data: dict[tuple[int, int], LoopData]) -> dict[tuple[int, int], LoopData]:
    """The same data as exact float64 intervals (what verification receives)."""
    return {
        p: LoopData(*(Interval.point(np.asarray(x)) for x in (d.A, d.Bw, d.C, d.Dw)))
        for p, d in data.items()
    }


def clarabel_alone(family: str, terms, data) -> Callable[[], object]:
    """Clarabel on the conic data of ``family`` (``brl_schur``: what the stage solves)."""
    scaling = choose_scaling(data[p] for t in terms for p in t)
    sdata = {p: scaling.data(data[p]) for t in terms for p in t}
    stack, count = stack_terms(terms, sdata)
    n = stack.A.shape[-1]
    schur = family.endswith("_schur")
    fam = get(family.removesuffix("_schur"))
    problem = assemble(
        fam,
        stack,
        count,
        schur=schur,
        minimise_gamma=fam.has_gamma,
        margin=GAMMA_MARGIN,
        trace_bound=fam.trace_bound(n) if not fam.has_gamma else None,
    )
    return problem.solve


def cvxpy_peer(family: str, terms, data, *, schur: bool = False) -> Callable[[], object] | None:
    try:
        import cvxpy as cp
    except ImportError:  # a test extra
        return None
    scaling = choose_scaling(data[p] for t in terms for p in t)
    sdata = [scaling.data(data[t[0]]) for t in terms]
    n = sdata[0].A.shape[0]

    def solve() -> object:
        Q = cp.Variable((n, n), symmetric=True)
        cons = []
        if family == "lyapunov":
            t = cp.Variable()
            for d in sdata:
                cons.append(d.A @ Q + Q @ d.A.T << -t * np.eye(n))
            cons += [Q >> t * np.eye(n), cp.trace(Q) <= n]
            prob = cp.Problem(cp.Maximize(t), cons)
        elif schur:  # the Schur complement of (23) in P = Q⁻¹ and t = γ²
            t = cp.Variable()
            nw = sdata[0].Bw.shape[1]
            for d in sdata:
                CD = np.hstack([d.C, d.Dw])
                F = cp.bmat([[d.A.T @ Q + Q @ d.A, Q @ d.Bw], [d.Bw.T @ Q, -t * np.eye(nw)]])
                k = n + nw
                cons.append((F + F.T) / 2 + CD.T @ CD << -GAMMA_MARGIN * np.eye(k))
            cons.append(Q >> GAMMA_MARGIN * np.eye(n))
            prob = cp.Problem(cp.Minimize(t), cons)
        else:
            g = cp.Variable()
            nw, nz = sdata[0].Bw.shape[1], sdata[0].C.shape[0]
            for d in sdata:
                F = cp.bmat(
                    [
                        [d.A @ Q + Q @ d.A.T, d.Bw, Q @ d.C.T],
                        [d.Bw.T, -g * np.eye(nw), d.Dw.T],
                        [d.C @ Q, d.Dw, -g * np.eye(nz)],
                    ]
                )
                k = n + nw + nz
                cons.append((F + F.T) / 2 << -GAMMA_MARGIN * np.eye(k))
            cons.append(Q >> GAMMA_MARGIN * np.eye(n))
            prob = cp.Problem(cp.Minimize(g), cons)
        prob.solve(solver="CLARABEL")
        return prob.value

    return solve


@dataclass(frozen=True)
class Row:
    family: str
    vertices: int
    stage: float
    clarabel: float
    cvxpy: float | None
    status: str
    clarabel_23: float | None = None
    cvxpy_schur: float | None = None

    @property
    def over_clarabel(self) -> float:
        return self.stage / self.clarabel

    @property
    def cvxpy_over_stage(self) -> float | None:
        return None if self.cvxpy is None else self.cvxpy / self.stage


def run(sizes: tuple[int, ...] = (16, 1024), n: int = 4, repeat: int = 3) -> list[Row]:
    rows = []
    for N in sizes:
        data = vertex_data(N, n)
        enclosure = as_enclosure(data)
        terms = terms_for("vertex", N)
        for family in ("lyapunov", "brl"):
            kw = {"minimise_gamma": True} if family == "brl" else {}

            def stage(kw=kw, family=family, terms=terms, data=data, enclosure=enclosure):
                return solve_lmi(
                    family, terms, data, options=SolverOptions(), enclosure=enclosure, **kw
                )

            status = stage().status
            reps = repeat if N > 64 else 5 * repeat  # milliseconds: more runs for the minimum
            solved = "brl_schur" if family == "brl" else family
            fns: dict[str, Callable[[], object]] = {
                "stage": stage,
                "clarabel": clarabel_alone(solved, terms, data),
            }
            if family == "brl":
                fns["clarabel_23"] = clarabel_alone("brl", terms, data)
            peer = cvxpy_peer(family, terms, data)
            speer = cvxpy_peer(family, terms, data, schur=True) if family == "brl" else None
            for name, fn in (("cvxpy", peer), ("cvxpy_schur", speer)):
                if fn is not None:
                    fns[name] = fn
            slow = max(1, repeat - 2)  # CVXPY takes part in the first rounds only
            rounds = {k: slow if k.startswith("cvxpy") else reps for k in fns}
            times = interleaved_min(fns, rounds)  # a load spike falls on every contender
            t_stage, t_clarabel = times["stage"], times["clarabel"]
            t_23 = times.get("clarabel_23")
            t_cvxpy, t_schur = times.get("cvxpy"), times.get("cvxpy_schur")
            rows.append(Row(family, N, t_stage, t_clarabel, t_cvxpy, status, t_23, t_schur))
    return rows


def main(sizes: tuple[int, ...] = (16, 1024)) -> list[Row]:
    rows = run(sizes)
    print(
        f"{'LMIs':22} {'N':>5} {'stage [ms]':>11} {'Clarabel [ms]':>14} {'stage/Clarabel':>15} "
        f"{'CVXPY [ms]':>11} {'CVXPY/stage':>12}"
    )
    for r in rows:
        label = "Lyapunov (11), max t" if r.family == "lyapunov" else "γ_min (23)"
        cv = f"{r.cvxpy * 1e3:11.1f} {r.cvxpy_over_stage:11.1f}x" if r.cvxpy else " " * 24
        extra = ""
        if r.clarabel_23 is not None:
            extra += f"; Clarabel on (23): {r.clarabel_23 * 1e3:.1f} ms"
        if r.cvxpy_schur is not None:
            extra += (
                f"; CVXPY (Schur): {r.cvxpy_schur * 1e3:.1f} ms, "
                f"{r.cvxpy_schur / r.stage:.1f}x the stage"
            )
        print(
            f"{label:22} {r.vertices:5d} {r.stage * 1e3:11.1f} {r.clarabel * 1e3:14.1f} "
            f"{r.over_clarabel:14.2f}x {cv}   ({r.status}{extra})"
        )
    print(
        "(CPU time, least of 3 interleaved runs, 15 below 64 vertices, 1 for CVXPY; "
        "stage = assemble + Clarabel + verification on enclosures)"
    )
    return rows


if __name__ == "__main__":
    main()
