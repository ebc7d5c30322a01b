"""Every shipped spec's JSON reports equal the recorded ones (timings aside).

A change of behaviour regenerates them with ``python tests/golden.py`` in a commit that
says why; a refactor leaves them as they are. On the platform they were recorded on
(``tests/data/golden/RECORDED_ON.json``) the comparison is exact; on another BLAS
kernel or library version it is the outline that no platform may change (see
:func:`golden.outline`), and the test says which one it did.
"""

from __future__ import annotations

import json

import pytest

from golden import GOLDEN, cases, outline, platform, recorded_platform, run_case

EXACT = recorded_platform() == platform()


@pytest.mark.parametrize(("name", "args"), cases(), ids=[c[0] for c in cases()])
def test_report_matches_golden(name: str, args: tuple[str, ...]) -> None:
    expected = json.loads((GOLDEN / f"{name}.json").read_text())
    code, report = run_case(args)
    assert code == expected["exit_code"]
    report = json.loads(json.dumps(report, sort_keys=True))
    if EXACT:
        assert report == expected["report"]
    else:
        assert outline(report) == outline(expected["report"]), (
            f"recorded on {recorded_platform()}, compared on {platform()}: outline only"
        )


def test_outline_keeps_statuses_and_drops_digits() -> None:
    a = {"status": "certified", "gamma": 1.0, "solver": {"status": "optimal"}, "m": "t = 1"}
    b = {"status": "certified", "gamma": 1.5, "solver": {"status": "failure"}, "m": "t = 2"}
    assert outline(a) == outline(b)
    assert outline(a) != outline({**b, "status": "refuted"})
    assert outline({"x": [1, 2]}) != outline({"x": [1]})
