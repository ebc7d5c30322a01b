"""Results → JSON-ready dicts (versioned).  No I/O here; see :mod:`lpvtool.report.files`."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from lpvtool import __version__
from lpvtool.report.next_step import next_step

if TYPE_CHECKING:  # `lpvtool vertices` imports no LMI, analysis or simulation module
    from lpvtool.analysis import CentralPoint, CheckResult, TestResult
    from lpvtool.analysis.actuator import ActuatorCheck
    from lpvtool.analysis.companions import AugmentedCheck, SynthesisCheck
    from lpvtool.analysis.rate_tests import RateCheck
    from lpvtool.design import VertexGains
    from lpvtool.plant.cover import Covering
    from lpvtool.plant.model import LPVModel
    from lpvtool.simulate.results import SimulationResult, Trajectory
    from lpvtool.synth import SynthesisResult

__all__ = [
    "REPORT_VERSION",
    "check_report",
    "cover_report",
    "design_report",
    "jsonable",
    "synthesis_report",
    "vertices_report",
]

#: Bumped whenever a key changes meaning.
REPORT_VERSION = 1

#: How the verdict follows from the closed-loop tests (:func:`lpvtool.analysis.verdict_of`).
VERDICT_RULE = (
    "certified when closed_loop_qs, lq_cost and l2_gain are all certified (proofs); "
    "refuted when one of them is refuted (the property itself is disproved); "
    "conditions_infeasible when one has infeasible LMI conditions (the sufficient conditions "
    "fail, which disproves nothing); inconclusive otherwise. The *.paper_vertex and "
    "central_point entries are reported, not counted"
)


def jsonable(x: Any) -> Any:
    """Convert numpy values, complex numbers and non-finite floats for strict JSON."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (complex, np.complexfloating)):
        return {"re": jsonable(float(x.real)), "im": jsonable(float(x.imag))}
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def _header(model: LPVModel, spec_file: str | None) -> dict[str, Any]:
    p = model.polytope
    return {
        "report_version": REPORT_VERSION,
        "name": model.name,
        "version": __version__,
        "spec": spec_file,
        "parameters": [
            {"name": n, "min": float(lo), "max": float(hi)}
            for n, lo, hi in zip(p.names, p.lower, p.upper, strict=True)
        ],
        "states": list(model.states),
        "inputs": list(model.inputs),
        "vertex_order": "eq. (8): θ_1 varies fastest; vertex 1 is the all-lower corner",
        "vertices": [{"index": i + 1, "theta": p.vertex_theta(i)} for i in range(p.n_vertices)],
        **_time_part(model),
        # a model with a remainder (the zoh discretisation): how it was made, its largest entries
        **({"remainder": model.remainder.as_dict()} if model.remainder is not None else {}),
    }


def _time_part(model: LPVModel) -> dict[str, Any]:
    """``time`` for a discrete-time plant (absent for a continuous one, the default)."""
    if model.domain.is_continuous:
        return {}
    return {
        "time": {
            "domain": model.domain.kind,
            "sample_time": model.domain.sample_time,
            "equation": "x[k+1] = A(θ) x[k] + B(θ) u[k], z[k] = C(θ) x[k] + D(θ) u[k]",
            "rates": "per step: a rate bound r of a parameter bounds |θ[k+1] − θ[k]| ≤ r "
            "in its units per sample (rate_per_step)",
        }
    }


def vertices_report(model: LPVModel, spec_file: str | None) -> dict[str, Any]:
    """Vertices and the dependence class of each matrix."""
    out = _header(model, spec_file)
    out["dependence"] = {n: d.as_dict() for n, d in model.dependence.items()}
    return jsonable(out)


def cover_report(
    plant: LPVModel, model: LPVModel, covering: Covering, spec_file: str | None
) -> dict[str, Any]:
    """The covering: new parameters with rigorous bounds, rewritten matrices, new vertices."""
    out = _header(model, spec_file)
    out["original_parameters"] = _header(plant, spec_file)["parameters"]
    out["covering"] = covering.as_dict()
    out["matrices"] = {n: model.entry_texts(n) for n in model.matrices}
    out["dependence"] = {n: d.as_dict() for n, d in model.dependence.items()}
    return jsonable(out)


def _gains_part(model: LPVModel, gains: VertexGains) -> dict[str, Any]:
    p = model.polytope
    return {
        "method": gains.method,
        "law": "u = −K(θ) x + r, K(θ) = Σ α_i(θ) K_i (eqs. 9–10)",
        "vertices": [
            {
                "index": i + 1,
                "theta": p.vertex_theta(i),
                "K": g.K,
                "closed_loop_poles": list(g.poles_achieved),
                "poles_requested": list(g.poles_requested) if g.poles_requested else None,
                "note": g.note,
            }
            for i, g in enumerate(gains.gains)
        ],
    }


def design_report(
    model: LPVModel,
    gains: VertexGains,
    spec_file: str | None,
    *,
    synthesis: SynthesisResult | None = None,
) -> dict[str, Any]:
    """Vertices, dependence, gains and closed-loop poles.

    With ``synthesis`` (``method: synthesis``), also the synthesis problem behind the gains.
    """
    out = _header(model, spec_file)
    out["dependence"] = {n: d.as_dict() for n, d in model.dependence.items()}
    out["design"] = _gains_part(model, gains)
    out["gains"] = [g.K for g in gains.gains]
    if synthesis is not None:
        out["synthesis"] = synthesis.as_dict()
    return jsonable(out)


def _lmi_part(res: Any) -> dict[str, Any] | None:
    if res is None:
        return None
    return {
        "status": res.status,
        "message": res.message,
        "margin": res.margin,
        "gamma": res.gamma,
        "Q": res.Q,
        "solver": res.claim.as_dict() if res.claim else None,
        "verification": res.verification.as_dict() if res.verification else None,
        "infeasibility_certificate": res.dual.as_dict() if res.dual else None,
    }


def _test_part(t: TestResult) -> dict[str, Any]:
    lmi = t.lmi
    ver = lmi.verification if lmi is not None else None
    out: dict[str, Any] = {
        "name": t.name,
        "theorem": t.theorem,
        "role": t.role,
        "conditions": "bernstein" if _refined(t) else t.conditions,
        "proof": t.proof,
        "status": t.status,
        "message": t.message,
        "n_lmis": t.n_lmis,
        "coordinates": t.coordinates,
        "hypotheses": [h.as_dict() for h in t.hypotheses],
        "margin": lmi.margin if lmi else None,
        "gamma": t.gamma,
        "Q": lmi.Q if lmi else None,
        "worst_eigenvalue": ver.worst_eigenvalue if ver else None,
        "Q_condition": ver.q_condition if ver else None,
        "solver": lmi.claim.as_dict() if lmi and lmi.claim else None,
        "verification": ver.as_dict() if ver else None,
        "infeasibility_certificate": lmi.dual.as_dict() if lmi and lmi.dual else None,
    }
    if t.conditions == "bernstein" or _refined(t):
        out["bernstein"] = _bernstein_part(t)
    if t.refinement is not None:
        out["refinement"] = t.refinement.as_dict()
    if t.family is not None and t.family.has_gamma:
        g = t.gamma_min
        out["gamma_min"] = g.gamma if g is not None and g.status == "certified" else None
        out["gamma_min_result"] = _lmi_part(g)
    if t.meaning is not None:
        out["meaning"] = t.meaning
    if t.grid is not None:
        out["grid"] = t.grid.as_dict()
    if t.grid_gamma_min is not None:
        out["grid_gamma_min"] = t.grid_gamma_min.as_dict()
    if t.conservatism is not None:
        out["gamma_frozen"] = t.conservatism.gamma_frozen
        out["conservatism"] = t.conservatism.ratio
        if t.conservatism.note is not None:
            out["conservatism_note"] = t.conservatism.note
    if t.central is not None:
        out.update(_central_part(t.central))
    if t.witness is not None:
        out["witness"] = t.witness.as_dict()
    return out


def _central_part(c: CentralPoint) -> dict[str, Any]:
    from lpvtool.analysis import CENTRAL_NOTE

    out: dict[str, Any] = {
        "A_s": c.A_s.tolist(),
        "A_s_eigenvalues": list(c.eigenvalues),
        "A_s_hurwitz": c.hurwitz,
        "note": CENTRAL_NOTE,
    }
    if c.eq_24 is not None:
        out["eq_24"] = c.eq_24
    if c.eq_25 is not None:
        out["eq_25"] = c.eq_25
    return out


def check_report(
    model: LPVModel,
    gains: VertexGains,
    result: CheckResult,
    spec_file: str | None,
    *,
    augmented: AugmentedCheck | None = None,
    rate_check: RateCheck | None = None,
    synthesis: SynthesisCheck | None = None,
    spec_sha256: str | None = None,
    rate_note: str | None = None,
    actuator: ActuatorCheck | None = None,
    continuous: dict[str, Any] | str | None = None,
) -> dict[str, Any]:
    """The full ``check`` report, built once.

    ``continuous``, for a discretised spec, is the report of the same check on the plant
    before sampling: it becomes the ``continuous`` block (its verdict, tests and frozen
    peak) and the ``sampling_cost`` comparison, test by test (:func:`sampling_cost`); a
    string says why that check could not run (``continuous.failure``).

    Beside the main tests: ``augmented`` (key ``augmented``), the rate-bounded tests
    (keys of :func:`rate_check_report`) and ``synthesis`` (key ``synthesis``, from
    :func:`synthesis_report`), each when given. It names the spec by its sha256 and
    writes out the model's matrices (the model the tests ran on: with scheduling
    variables or a covering, the rewritten one), so that a third party holding the spec
    can re-verify the certificate and know that it is the same spec.
    """
    out = design_report(model, gains, spec_file)
    out["spec_sha256"] = spec_sha256
    out["matrices"] = {n: model.entry_texts(n) for n in model.matrices}
    out["tests"] = [_test_part(t) for t in result.tests]
    if rate_note is not None and "time" in out:  # why the declared rates were not tested
        out["time"]["rate_bounded_tests"] = rate_note
    frozen = result.frozen.as_dict() if result.frozen else None
    if frozen is not None:
        frozen["hinf"] = result.frozen_hinf.as_dict() if result.frozen_hinf else None
        ref = result.frozen_refutation
        frozen["interval_check"] = ref.as_dict() if ref is not None else None
        frozen["note"] = (
            "θ frozen on the grid: necessary conditions. Time-varying θ can do worse; "
            "rate bounds are not used (the certificates hold for arbitrarily fast θ)"
        )
    out["frozen"] = frozen
    out["covering"] = result.covering.as_dict() if result.covering else None
    out["verdict"] = result.verdict
    out["summary"] = result.summary
    out["verdict_rule"] = VERDICT_RULE
    out["next_step"] = next_step(out)  # what to try when not certified (report/next_step.py)
    if augmented is not None:
        out["augmented"] = _augmented_part(augmented)
    if actuator is not None:  # the test under actuator limits: beside the verdict, not in it
        out["actuator_limits"] = actuator.as_dict()
    if rate_check is not None:
        out.update(rate_check_report(rate_check))
    if isinstance(continuous, str):
        out["continuous"] = {"failure": continuous}
    elif continuous is not None:
        out["continuous"] = _continuous_part(continuous)
        out["sampling_cost"] = sampling_cost(out, continuous)
    if synthesis is not None:
        lqr = synthesis.lqr_failure
        out["synthesis"] = synthesis_report(
            model,
            synthesis.synthesis,
            (gains, result),
            lqr if lqr is not None else _pair(synthesis.lqr_gains, synthesis.lqr_result),
        )
    return jsonable(out)


_COMPARED = ("status", "conditions", "margin", "gamma_min")


def _continuous_part(report: dict[str, Any]) -> dict[str, Any]:
    """The continuous check beside a discretised one: what it proved, per test."""
    frozen = report.get("frozen") or {}
    hinf = frozen.get("hinf") or {}
    aug = report.get("augmented")
    return {
        "note": "the same check of the continuous plant before sampling (the spec without "
        "discretize): what sampling costs",
        "verdict": report["verdict"],
        "summary": report["summary"],
        "tests": [{"name": t["name"], **{k: t.get(k) for k in _COMPARED}} for t in report["tests"]],
        "frozen_peak": hinf.get("max_norm"),
        "frozen_peak_lower_bound": hinf.get("lower_bound"),
        **({"augmented_verdict": aug.get("verdict")} if aug else {}),
    }


def sampling_cost(discrete: dict[str, Any], continuous: dict[str, Any]) -> dict[str, Any]:
    """The discretised check beside the continuous one: verdict, frozen peak, each test.

    Per test (matched by name): status, γ_min and margin in both, and the ratio of the
    γ_min where both are numbers. A margin is per step in discrete time and per second in continuous
    time, so its ratio compares two different scales: the statuses and γ_min are the
    like-for-like figures.
    """

    def peak(report: dict[str, Any], key: str = "max_norm") -> float | None:
        return ((report.get("frozen") or {}).get("hinf") or {}).get(key)

    by_name = {t["name"]: t for t in continuous["tests"]}
    rows = []
    for t in discrete["tests"]:
        c = by_name.get(t["name"])
        if c is None:
            continue
        row: dict[str, Any] = {"name": t["name"]}
        for key in ("status", "gamma_min", "margin"):
            row[key] = {"discrete": t.get(key), "continuous": c.get(key)}
        g_d, g_c = t.get("gamma_min"), c.get("gamma_min")
        if isinstance(g_d, float) and isinstance(g_c, float) and g_c > 0:
            row["gamma_min_ratio"] = g_d / g_c
        rows.append(row)
    p_d, p_c = peak(discrete), peak(continuous)
    return {
        "verdict": {"discrete": discrete["verdict"], "continuous": continuous["verdict"]},
        "frozen_peak": {
            "discrete": p_d,
            "continuous": p_c,
            "ratio": p_d / p_c if p_d is not None and p_c else None,
            # the proven lower bounds (interval arithmetic; the discrete one widened by the
            # zoh remainder, so it holds for the sampled plant, not only its polynomial)
            "discrete_lower_bound": peak(discrete, "lower_bound"),
            "continuous_lower_bound": peak(continuous, "lower_bound"),
        },
        "tests": rows,
        "note": "margins are each solver's own (the discrete ones of the δ-operator form "
        "of the Stein and bounded-real LMIs, the continuous ones of eqs. 11–23): not alike; "
        "the statuses, γ_min and the frozen ℓ2/L2 peaks are the like-for-like figures",
    }


def _pair(gains: VertexGains | None, result: CheckResult | None) -> tuple[VertexGains, CheckResult]:
    assert gains is not None and result is not None  # SynthesisCheck: both, or a failure
    return gains, result


def _augmented_part(aug: AugmentedCheck) -> dict[str, Any]:
    """LPV control 3 (eqs. 35–36): reported beside the main tests, with its own verdict."""
    if aug.failure is not None:
        return {
            "scenario": aug.scenario,
            "epsilon": aug.epsilon,
            "counts_toward_verdict": False,
            "verdict": "inconclusive",
            "summary": f"the augmented design failed: {aug.failure}",
            "tests": [],
            "gains": [],
            "design_notes": [],
        }
    assert aug.gains is not None and aug.result is not None  # AugmentedCheck: all, or a failure
    return {
        "scenario": aug.scenario,
        "epsilon": aug.epsilon,
        "design_notes": list(aug.notes),
        "counts_toward_verdict": False,
        "tests": [_test_part(t) for t in aug.result.tests],
        "gains": [g.K for g in aug.gains.gains],
        "verdict": aug.result.verdict,
        "summary": aug.result.summary,
    }


# ---------------------------------------------------------------------------
# simulations (lpvtool simulate)

__all__ += ["csv_columns", "simulation_report", "trajectory_csv"]


def _with_unit(name: str, unit: str | None) -> str:
    return f"{name} [{unit}]" if unit else name


def csv_columns(result: SimulationResult, run: Trajectory | None = None) -> list[str]:
    """CSV header of a run, with units from the scenario (``v_c [V]``).

    t; the states; the inputs; the parameters; alpha_1..alpha_N; for tracking the
    reference ``x_d.<state>`` (x̄_d of eq. 33 for tracking1); for tracking2 the desired
    input ``u_d.<input>`` (eq. 34); then the controller states (``xi_i.<state>`` of
    eq. 33, ``x_o.<state>`` of eq. 35, ``loop_i.<state>`` the vertex loops of eq. 28).
    Without ``run`` the columns of a measured run.
    """
    from lpvtool.simulate.closed_loop import controller_state_names

    sc = result.scenario
    units = dict(sc.units)
    n_vertices = len(result.vertex_labels)
    cols = [_with_unit("t", units.get("t", "s"))]
    cols += [_with_unit(s, units.get(s)) for s in (*result.states, *result.inputs)]
    cols += [_with_unit(p, units.get(p)) for p in result.parameters]
    cols += [f"alpha_{i + 1}" for i in range(n_vertices)]
    if sc.x_d is not None:
        cols += [_with_unit(f"x_d.{s}", units.get(s)) for s in result.states]
    if run is not None and run.u_d is not None:
        cols += [_with_unit(f"u_d.{k}", units.get(k)) for k in result.inputs]
    mode = run.scheduling if run is not None else "measured"
    t_unit = units.get("t", "s")
    for name, j, what in controller_state_names(sc.controller, mode, result.states, n_vertices):
        unit = units.get(result.states[j])
        if what == "integral":
            unit = f"{unit}·{t_unit}" if unit else None
        cols.append(_with_unit(name, unit if what != "costate" else None))
    return cols


def trajectory_csv(result: SimulationResult, run: Trajectory) -> str:
    """One run as CSV text (header from :func:`csv_columns`; floats round-trip exactly).

    Every time appears once: where θ jumps (a ``step``) the row holds the right limit,
    the value at t with step(0) = 1 (the trajectory itself keeps both limits).
    """
    M = run.t.size
    parts = [run.t[:, None], run.x, run.u, run.theta, run.alpha]
    if result.scenario.x_d is not None:
        parts.append(np.broadcast_to(result.scenario.x_d, (M, len(result.states))))
    if run.u_d is not None:
        parts.append(run.u_d)
    parts.append(run.controller_states)
    data = np.column_stack(parts)
    keep = np.append(run.t[1:] != run.t[:-1], True)  # the last of equal times
    lines = [",".join(csv_columns(result, run))]
    lines.extend(",".join(repr(float(v)) for v in row) for row in data[keep])
    return "\n".join(lines) + "\n"


def simulation_report(results: Sequence[SimulationResult], spec_file: str | None) -> dict[str, Any]:
    """JSON-ready report of simulation results (metrics, intervals, solver statistics)."""
    from lpvtool.simulate.compare import overlays

    first = results[0] if results else None
    report: dict[str, Any] = jsonable(
        {
            "report_version": REPORT_VERSION,
            "kind": "simulation",
            "version": __version__,
            "spec": spec_file,
            "name": first.model_name if first else None,
            "states": list(first.states) if first else [],
            "inputs": list(first.inputs) if first else [],
            "parameters": list(first.parameters) if first else [],
            "vertices": list(first.vertex_labels) if first else [],
            "scenarios": [r.as_dict() for r in results],
            "overlays": [o.as_dict(results) for o in overlays(results)],
        }
    )
    return report


def _certified_gamma(result: CheckResult) -> float | None:
    """The best γ ``check`` certified: γ_min, or the requested γ when that is smaller."""
    from lpvtool.lmi.families import BRL

    test = next((t for t in result.tests if t.name == BRL.test_name), None)
    if test is None:
        return None
    found = []
    if test.gamma_min is not None and test.gamma_min.status == "certified":
        found.append(test.gamma_min.gamma)
    if test.status == "certified" and test.gamma is not None:
        found.append(test.gamma)
    return min((g for g in found if g is not None), default=None)


def _design_summary(model: LPVModel, gains: VertexGains, result: CheckResult) -> dict[str, Any]:
    """Certified γ, frozen bound, vertex pole range and gain sizes of one design."""
    poles = np.concatenate([np.asarray(g.poles_achieved, dtype=complex) for g in gains.gains])
    norms = [float(np.linalg.norm(g.K, 2)) for g in gains.gains]
    return {
        "method": gains.method,
        "verdict": result.verdict,
        "gamma_certified": _certified_gamma(result),
        "gamma_frozen": result.frozen_hinf.proven if result.frozen_hinf is not None else None,
        "vertex_poles": {
            "max_real": float(poles.real.max()),
            "min_real": float(poles.real.min()),
            "max_abs": float(np.abs(poles).max()),
        },
        "gain_norms": {"min": min(norms), "max": max(norms)},
    }


def synthesis_report(
    model: LPVModel,
    synthesis: SynthesisResult,
    synthesised: tuple[VertexGains, CheckResult],
    lqr: tuple[VertexGains, CheckResult] | str,
) -> dict[str, Any]:
    """The synthesis problem and result, and its certificate beside the LQR design's.

    Both certificates come from ``check`` (the same tests, conditions and options).
    """
    out: dict[str, Any] = {
        "problem": synthesis.problem.as_dict(),
        "result": synthesis.as_dict(),
        "synthesis": _design_summary(model, *synthesised),
    }
    if isinstance(lqr, str):
        out["lqr"] = {"error": lqr}
    else:
        out["lqr"] = _design_summary(model, *lqr)
    return jsonable(out)


def rate_check_report(check: RateCheck) -> dict[str, Any]:
    """The rate-bounded rows of ``check`` and the sweep, JSON-ready.

    Keys ``rate_bounded`` and (when run) ``rate_sweep``.  Every row states the rates it
    assumes; none is counted in the verdict.
    """
    tests = []
    for t in check.tests:
        row = t.result.as_dict()
        row.update(
            name=t.name,
            status=t.status,
            message=t.message,
            grid=t.grid.as_dict() if t.grid is not None else None,
            witness=t.witness.as_dict() if t.witness is not None else None,
        )
        if t.result.family.bound is not None:
            from lpvtool.lmi.pdlf.floor import FLOOR_NOTE

            row.update(floor=t.floor, floor_note=FLOOR_NOTE)
        tests.append(row)
    out: dict[str, Any] = {
        "rate_bounded": {
            "rates_assumed": check.rates.as_dict(),
            "rates_text": check.rates.describe(),
            "note": check.note,
            "counted_in_verdict": False,
            "frozen_peak": check.frozen_peak.as_dict() if check.frozen_peak else None,
            "tests": tests,
        }
    }
    if check.sweep is not None:
        out["rate_sweep"] = check.sweep.as_dict()
    return jsonable(out)


__all__ += ["rate_check_report"]


def _refined(t: TestResult) -> bool:
    """Whether the test's result is that of refined Bernstein cells (not today's)."""
    return t.refinement is not None and len(t.refinement.path) > 1 and t.n_lmis > 0


def _bernstein_part(t: TestResult) -> dict[str, Any]:
    """The Bernstein degrees of a test: today's, or the refined cells' (issue 19).

    Refined: ``degree`` and ``elevation`` are the largest per parameter over the cells,
    ``cells`` their number and ``cell_degrees`` each cell's degree per parameter.
    """
    ref = t.refinement
    cells = ref.cells if ref is not None and ref.base_degree else ()
    degree, elevation = list(t.degree), list(t.elevation)
    out: dict[str, Any] = {"degree": degree, "elevation": elevation, "n_coefficients": t.n_lmis}
    if ref is not None and cells:
        base = list(ref.base_degree)
        per_cell = [[b + k for b, k in zip(base, c.elevation, strict=True)] for c in cells]
        out["degree"] = [max(col) for col in zip(*per_cell, strict=True)]
        out["elevation"] = [max(c.elevation[i] for c in cells) for i in range(len(base))]
        out["cells"] = len(cells)
        out["cell_degrees"] = per_cell
    return out
