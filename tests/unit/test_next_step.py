"""The "next step" line of a check report (issue 23 §3): each hint, and when it is not shown."""

from __future__ import annotations

from typing import Any

from lpvtool.report.next_step import next_step


def _report(verdict: str = "inconclusive", **over: Any) -> dict[str, Any]:
    l2: dict[str, Any] = {"name": "l2_gain", "role": "closed_loop", "status": "inconclusive"}
    rep: dict[str, Any] = {
        "verdict": verdict,
        "tests": [l2],
        "dependence": {"A": {"kind": "affine"}},
        "covering": None,
        "design": {"method": "lqr"},
    }
    rep.update(over)
    return rep


def _l2_refuted(**witness: Any) -> dict[str, Any]:
    w = {"kind": "frozen_l2", "proven": True, "gain_lower": 10.0374, **witness}
    return {"name": "l2_gain", "role": "closed_loop", "status": "refuted", "witness": w}


def test_a_certified_verdict_has_no_next_step() -> None:
    assert next_step(_report("certified", tests=[_l2_refuted()])) is None


def test_the_frozen_floor_is_named_when_it_refutes_gamma_and_rounded_down() -> None:
    test = {**_l2_refuted(), "gamma_min": 22.111}
    hint = next_step(_report("refuted", tests=[test]))
    assert hint is not None and hint["hint"] == "gamma_floor"
    assert "the frozen bound 10.03 is the floor: ask --gamma above it" in hint["text"]
    assert "(γ_min 22.12)" in hint["text"]  # an upper bound, rounded up
    # refuted by an instability, not by γ: no floor to ask above
    unstable = _l2_refuted(kind="frozen_unstable")
    hint = next_step(_report("refuted", tests=[unstable]))
    assert hint is not None and hint["hint"] == "replay"


def test_the_replay_is_offered_only_for_a_proven_witness() -> None:
    measured = _l2_refuted(kind="switching", proven=False)
    measured["status"] = "inconclusive"
    hint = next_step(_report("inconclusive", tests=[measured]))
    assert hint is None or hint["hint"] != "replay"


def test_cover_is_offered_for_a_dependence_no_condition_handles_and_only_then() -> None:
    other = {"A": {"kind": "other"}, "B": {"kind": "affine"}}
    hint = next_step(_report(dependence=other))
    assert (
        hint is not None
        and hint["hint"] == "cover"
        and hint["text"].endswith("in which A is multi-affine")
    )
    covered = next_step(_report(dependence=other, covering={"coordinates": ["xi"]}))
    assert covered is None or covered["hint"] != "cover"
    assert (next_step(_report()) or {}).get("hint") != "cover"


def test_synthesis_is_offered_for_gains_designed_without_certificate_and_only_then() -> None:
    for method in ("lqr", "place", "gains"):
        hint = next_step(_report(design={"method": method}))
        assert hint is not None and hint["hint"] == "synthesis"
        assert "design: {method: synthesis}" in hint["text"]
    for method in ("synthesis", "none"):
        assert next_step(_report(design={"method": method})) is None
    # a refutation is about the property, not the design: no synthesis hint
    refuted = _l2_refuted(kind="frozen_unstable", proven=False)
    assert next_step(_report("refuted", tests=[refuted])) is None
