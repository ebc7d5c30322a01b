"""The "next step" of a check report: one line that says what to try, only when it is true.

Each hint has the condition under which it is shown (issue 23 §3); the first that holds
wins, and a certified verdict has none:

1. ``gamma_floor``: the L2 test is refuted because the γ asked is below the proven
   frozen lower bound on ‖G(jω)‖ (its witness is ``frozen_l2``). No certificate can give a
   γ below that bound, so the only γ worth asking is above it.
2. ``replay``: a closed-loop test is refuted by a witness θ(t) (frozen or switching):
   ``simulate --witness`` replays it from the written report.
3. ``cover``: a matrix depends on θ in no class the LMI conditions handle (``other``)
   and the controller is not scheduled on a covering: ``--cover`` schedules it on
   fictitious parameters in which the dependence is multi-affine (Remark 2.1.1).
4. ``synthesis``: the tests are not certified and not refuted, and the gains were
   designed without their certificate (LQR, placement or given): ``design: {method:
   synthesis}`` searches for gains together with their certificate.

A model with a remainder (a ``discretize:``d plant) gets neither 3 nor 4: the covering and
the synthesis both refuse it, so neither is a step to try.
"""

from __future__ import annotations

from typing import Any

from lpvtool.numerics.rounding import bound_text

__all__ = ["next_step"]


def _main_tests(report: dict[str, Any]) -> list[dict[str, Any]]:
    return [t for t in report.get("tests", []) if t.get("role") == "closed_loop"]


def next_step(report: dict[str, Any]) -> dict[str, str] | None:
    """``{"hint": kind, "text": line}`` for a report that is not certified, or None."""
    verdict = report.get("verdict")
    if verdict == "certified":
        return None
    tests = _main_tests(report)
    for t in tests:
        w = t.get("witness") or {}
        if t.get("status") == "refuted" and w.get("kind") == "frozen_l2":
            floor = bound_text(float(w["gain_lower"]), 4, "down")
            text = f"the frozen bound {floor} is the floor: ask --gamma above it"
            gmin = t.get("gamma_min")
            if gmin is not None:
                text += f" (γ_min {bound_text(float(gmin), 4, 'up')})"
            return {"hint": "gamma_floor", "text": text}
    for t in tests:
        w = t.get("witness") or {}
        if t.get("status") == "refuted" and w.get("proven"):
            return {
                "hint": "replay",
                "text": "simulate --witness R.json replays the refuting θ(t) (check -o R.json)",
            }
    if report.get("remainder") is not None:  # --cover and synthesis refuse a remainder
        return None
    dependence = report.get("dependence") or {}
    other = [n for n, d in dependence.items() if isinstance(d, dict) and d.get("kind") == "other"]
    if other and report.get("covering") is None and verdict != "refuted":
        return {
            "hint": "cover",
            "text": "--cover schedules on fictitious parameters, in which "
            f"{', '.join(other)} {'is' if len(other) == 1 else 'are'} multi-affine",
        }
    method = (report.get("design") or {}).get("method")
    if verdict != "refuted" and method in ("lqr", "place", "gains"):
        return {
            "hint": "synthesis",
            "text": "design: {method: synthesis} searches for gains with their certificate",
        }
    return None
