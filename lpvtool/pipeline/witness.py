"""``simulate --witness``: replay the witnesses of a check report on the spec it came from.

The report names, for each refuted test, the admissible θ(t) (and w(t)) of its refutation
(:mod:`lpvtool.analysis.witness`). :func:`replay_report` checks that the report belongs to the
spec (its ``spec_sha256``), rebuilds the closed loop with the report's own vertex gains, and
integrates it along each witness (:mod:`lpvtool.simulate.witness`): the measured growth rate
or amplification either confirms the report's claim or says that it does not.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from lpvtool.analysis.witness import Piece, Witness
from lpvtool.errors import UsageError
from lpvtool.numerics.rounding import bound_text
from lpvtool.pipeline.run import Prepared
from lpvtool.simulate.witness import ReplayRun, replay_growth, replay_growth_discrete

__all__ = ["WitnessReplay", "replay_report"]

#: A measured growth rate confirms the claimed one within this relative tolerance.
GROWTH_RTOL = 0.05
#: A measured amplification confirms a proven lower bound within this relative tolerance.
GAIN_RTOL = 1e-3


@dataclass(frozen=True)
class WitnessReplay:
    """One test's witness, its replay, and whether the replay confirms the claim."""

    test: str
    witness: Witness
    run: ReplayRun
    claimed: float
    confirms: bool
    text: str
    scenario: Mapping[str, Any] | None = None  # an L2 witness as a ``simulations:`` scenario

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form (the trajectory itself is left to the plot)."""
        return {
            "test": self.test,
            "witness": self.witness.as_dict(),
            "measured": self.run.measured,
            "measured_what": "amplification ‖z‖/‖w‖"
            if self.witness.kind == "frozen_l2"
            else "growth rate of ‖x(t)‖ (1/s)",
            "claimed": self.claimed,
            "confirms": self.confirms,
            "text": self.text,
            **({"scenario": dict(self.scenario)} if self.scenario is not None else {}),
        }


def _closed_loop(prepared: Prepared, K: np.ndarray, theta: Mapping[str, float]) -> dict[str, Any]:
    """A_cl, B_w, C_cl, D_w of the frozen closed loop at θ, with the report's gains."""
    plant = prepared.truth.model if prepared.truth is not None else prepared.model
    names = plant.parameter_names
    missing = [n for n in names if n not in theta]
    if missing:
        raise UsageError(f"the witness gives no value for {', '.join(missing)}")
    th = np.array([[float(theta[n]) for n in names]])
    xi = prepared.truth.schedule(th) if prepared.truth is not None else th
    Kth = prepared.model.polytope.interpolate(K, xi)
    return {
        "A": (plant.evaluate("A", th) - plant.evaluate("B", th) @ Kth)[0],
        "Bw": plant.evaluate("Bw", th)[0],
        "C": (plant.evaluate("C", th) - plant.evaluate("D", th) @ Kth)[0],
        "Dw": plant.evaluate("Dw", th)[0],
    }


def _gains(prepared: Prepared, report: Mapping[str, Any], where: str) -> np.ndarray:
    try:
        K = np.array(report["gains"], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise UsageError(f"{where}: no vertex gains in the report ({exc})") from exc
    model = prepared.model
    want = (model.polytope.n_vertices, len(model.inputs), len(model.states))
    if K.shape != want:
        cover = " (was it written by check --cover?)" if report.get("covering") else ""
        raise UsageError(
            f"{where}: the report's gains have the shape {K.shape}, this spec's controller "
            f"needs {want}{cover}"
        )
    return K


def _ramp(prepared: Prepared, K: np.ndarray, piece: Piece) -> Callable[[float], np.ndarray]:
    """A_cl(θ(s)) along a ramp piece, s ∈ [0, 1]."""
    return lambda s: np.asarray(_closed_loop(prepared, K, piece.at(s))["A"])


def _replay_one(prepared: Prepared, K: np.ndarray, name: str, w: Witness) -> WitnessReplay:
    loops = [_closed_loop(prepared, K, p.theta) for p in w.pieces]
    if w.kind == "frozen_l2":
        assert w.direction is not None and w.gain_lower is not None and w.gamma is not None
        from lpvtool.pipeline.witness_l2 import replay_l2_scenario

        # the scenario a user could write: θ ≡ θ*, w(t) = v cos(ω t), through simulate's w path
        run, scenario = replay_l2_scenario(prepared, K, name, w, loops[0]["A"])
        ok = run.measured > w.gamma and run.measured >= w.gain_lower * (1 - GAIN_RTOL)
        text = (
            f"measured ‖z‖/‖w‖ = {run.measured:.6g} "
            f"(claimed ≥ {bound_text(w.gain_lower, 6, 'down')} > "
            f"γ = {w.gamma:.6g})"
        )
        return WitnessReplay(name, w, run, w.gain_lower, ok, _verdict(text, ok), scenario)
    claimed = w.growth_rate
    if claimed is None or not claimed > 0:
        raise UsageError(f"the witness of {name} claims no positive growth rate")
    durations = [p.duration for p in w.pieces]
    plant = prepared.truth.model if prepared.truth is not None else prepared.model
    Ts = plant.domain.sample_time
    if not plant.domain.is_continuous and Ts is not None:  # the difference equation
        if any(p.to is not None for p in w.pieces):
            raise UsageError(f"the witness of {name} has a ramp, which a discrete plant cannot run")
        steps = None if len(w.pieces) == 1 else [round(d / Ts) for d in durations]
        run = replay_growth_discrete(
            [cl["A"] for cl in loops], steps, predicted=claimed, sample_time=Ts
        )
    else:
        mats = [
            cl["A"] if p.to is None else _ramp(prepared, K, p)
            for cl, p in zip(loops, w.pieces, strict=True)
        ]
        run = replay_growth(mats, durations, predicted=claimed)
    ok = run.measured > 0 and run.measured >= claimed * (1 - GROWTH_RTOL)
    if w.kind == "frozen_unstable":
        ok = ok and run.measured <= claimed * (1 + GROWTH_RTOL)
    text = f"measured growth rate {run.measured:.4g} /s (claimed {claimed:.4g} /s)"
    return WitnessReplay(name, w, run, claimed, ok, _verdict(text, ok))


def _verdict(text: str, ok: bool) -> str:
    if ok:
        return f"{text}: the simulation confirms the report's claim"
    return f"{text}: the simulation does NOT confirm the report's claim"


def replay_report(
    prepared: Prepared, report: Mapping[str, Any], *, where: str, tests: tuple[str, ...] = ()
) -> tuple[WitnessReplay, ...]:
    """Replay every witness of ``report`` (or of the ``tests`` named) on ``prepared``.

    Raises
    ------
    UsageError
        The report is not a check report, belongs to another spec (sha256), carries no
        witness, or a named test has none.
    """
    sha, own = report.get("spec_sha256"), prepared.spec.sha256
    if "tests" not in report or not isinstance(report["tests"], list):
        raise UsageError(f"{where}: not a check report (no tests)")
    if sha is None or own is None or sha != own:
        raise UsageError(
            f"{where} is the report of another spec: its spec_sha256 is {sha}, "
            f"{prepared.path} has {own}; run check on this spec again"
        )
    K = _gains(prepared, report, where)
    found: dict[str, Witness] = {}
    rows = list(report["tests"]) + list((report.get("rate_bounded") or {}).get("tests") or [])
    for t in rows:
        if isinstance(t, dict) and t.get("witness") is not None:
            try:
                found[str(t["name"])] = Witness.from_dict(t["witness"])
            except (KeyError, TypeError, ValueError) as exc:
                raise UsageError(
                    f"{where}: the witness of {t.get('name')} is malformed ({exc})"
                ) from exc
    for name in tests:
        if name not in found:
            have = ", ".join(found) or "none"
            raise UsageError(f"{where}: test {name} has no witness (tests with one: {have})")
    chosen = {n: w for n, w in found.items() if not tests or n in tests}
    if not chosen:
        raise UsageError(
            f"{where}: no test of this report carries a witness (only a refuted test, or "
            "a switching θ(t) found for a test of arbitrary θ(t), has one)"
        )
    replays: list[WitnessReplay] = []
    seen: dict[
        str, WitnessReplay
    ] = {}  # the same witness (e.g. closed_loop_qs and lq_cost): one run
    for name, w in chosen.items():
        key = repr(w.as_dict())
        if key in seen:
            first = seen[key]
            replays.append(
                WitnessReplay(
                    name, w, first.run, first.claimed, first.confirms, first.text, first.scenario
                )
            )
            continue
        seen[key] = _replay_one(prepared, K, name, w)
        replays.append(seen[key])
    return tuple(replays)
