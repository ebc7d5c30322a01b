"""Scenario signals shared by two scenarios (a YAML anchor) are checked for finiteness once.

The check is by texts, the same constants mapping and the same times; another spec's
scenarios, or other times, are checked afresh, and a bad signal is still located.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import lpvtool.spec.signal_eval as se
from lpvtool.errors import SpecError
from lpvtool.spec import load_spec


def _counting(monkeypatch):  # type: ignore[no-untyped-def]
    calls = []
    real = se._first_nonfinite

    def counted(texts, values, constants, times):  # type: ignore[no-untyped-def]
        calls.append(tuple(texts))
        return real(texts, values, constants, times)

    monkeypatch.setattr(se, "_first_nonfinite", counted)
    monkeypatch.setattr(se, "_CHECKED", [])
    return calls


def test_the_buck_scenarios_sharing_their_signals_are_checked_once(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    calls = _counting(monkeypatch)
    load_spec("specs/buck.yaml")
    assert len(calls) == 4 and len(set(calls)) == 4  # five scenarios, two share an anchor
    load_spec("specs/buck.yaml")  # another reading: its own constants, checked again
    assert len(calls) == 8


def test_a_shared_bad_signal_is_still_located(monkeypatch, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    text = Path("specs/buck.yaml").read_text(encoding="utf-8")
    good = '{E: "15 - 2*step(t - 0.005)", R: "3 - step(t - 0.005)"}'
    assert good in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(good, '{E: "15 - 2*step(t - 0.005)", R: "sqrt(t - 0.002)"}'))
    _counting(monkeypatch)
    # located in the first scenario of the two, at the signal that raised (R), not E
    with pytest.raises(
        SpecError, match=r"simulations\.tracking1\.parameters\.R: .* not finite at t = 0"
    ):
        load_spec(str(bad))
