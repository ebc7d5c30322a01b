"""Every shipped spec's JSON reports equal the recorded ones (timings aside).

A change of behaviour regenerates them with ``python tests/golden.py`` in a commit that
says why; a refactor leaves them as they are.
"""

from __future__ import annotations

import json

import pytest

from golden import GOLDEN, cases, run_case


@pytest.mark.parametrize(("name", "args"), cases(), ids=[c[0] for c in cases()])
def test_report_matches_golden(name: str, args: tuple[str, ...]) -> None:
    expected = json.loads((GOLDEN / f"{name}.json").read_text())
    code, report = run_case(args)
    assert code == expected["exit_code"]
    assert json.loads(json.dumps(report, sort_keys=True)) == expected["report"]
