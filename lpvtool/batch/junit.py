"""What CI reads: the JUnit XML document and the JSON summary of a batch."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from lpvtool import __version__
from lpvtool.batch.types import BATCH_VERSION, BatchOptions, BatchResult, SpecFailure, SpecResult

__all__ = ["batch_summary", "junit_xml"]


def batch_summary(batch: BatchResult, options: BatchOptions) -> dict[str, Any]:
    """The JSON summary (``--json FILE``): options, counts and every spec's result.

    Parameters
    ----------
    batch
        The batch's results.
    options
        The options it ran with.

    Returns
    -------
    dict
        JSON-ready; each entry of ``specs`` is :meth:`SpecResult.as_dict`, whose
        ``report`` is exactly the report of ``lpvtool check SPEC --json``.
    """
    return {
        "batch_version": BATCH_VERSION,
        "version": __version__,
        "options": {**options.result_fields(), "timeout": options.timeout},
        "backend": batch.backend,
        "workers": batch.workers,
        "seconds": round(batch.seconds, 4),
        "counts": dict(batch.counts),
        "specs": [r.as_dict() for r in batch.results],
    }


_XML_INVALID = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def _xml_text(text: str) -> str:
    return _XML_INVALID.sub("\ufffd", text)


def _seconds(x: float) -> str:
    return f"{max(0.0, x):.3f}"


@dataclass(frozen=True)
class _Case:
    name: str
    seconds: float = 0.0
    kind: Literal["failure", "error", "skipped"] | None = None
    type: str = ""
    message: str = ""
    text: str = ""
    out: str = ""


def _solver_seconds(test: dict[str, Any]) -> float:
    total = 0.0
    for part in (test, test.get("gamma_min_result") or {}):
        solver = part.get("solver") or {}
        if isinstance(solver.get("seconds"), (int, float)):
            total += float(solver["seconds"])
    return total


def _test_case(test: dict[str, Any]) -> _Case:
    status = str(test.get("status"))
    message = str(test.get("message") or "")
    out = "\n".join(
        f"{k}: {test[k]}"
        for k in ("theorem", "conditions", "status", "margin", "gamma", "gamma_min")
        if test.get(k) is not None  # JSON's null is no value, not Python's "None"
    )
    seconds = _solver_seconds(test)
    name = str(test.get("name"))
    if status == "certified":
        return _Case(name, seconds, out=out)
    if test.get("role") != "closed_loop":
        return _Case(
            name,
            seconds,
            "skipped",
            status,
            f"informational, not counted toward the verdict: {status}: {message}",
            out=out,
        )
    if status in ("conditions_infeasible", "refuted"):
        return _Case(name, seconds, "failure", status, message, message, out)
    return _Case(name, seconds, "error", status, f"{status}: {message}", message, out)


def _cases(r: SpecResult) -> list[_Case]:
    cases = [_test_case(t) for t in (r.report or {}).get("tests", [])]
    if r.report is None:
        e = r.error or SpecFailure("internal", "no report")
        kind: Literal["failure", "error"] = "failure" if e.kind == "infeasible" else "error"
        cases.append(_Case("check", r.seconds, kind, e.kind, e.message, e.detail or e.message))
        return cases
    if r.error is not None:
        cases.append(
            _Case(
                "simulate",
                0.0,
                "error",
                r.error.kind,
                r.error.message,
                r.error.detail or r.error.message,
            )
        )
    elif r.simulation is not None:
        cases.append(_Case("simulate", 0.0, out=json.dumps(r.simulation, indent=1)[:20000]))
    return cases


def junit_xml(
    results: Sequence[SpecResult],
    *,
    seconds: float | None = None,
    baselines: Mapping[str, tuple[bool, str]] | None = None,
) -> str:
    """JUnit XML (Ant/Jenkins ``junit-10.xsd`` form) for CI systems.

    One ``<testsuite>`` per spec (name = spec path) and one ``<testcase>`` per
    entry of the report's ``tests`` (name = test name, classname = spec path):

    - ``certified`` → passed;
    - a verdict test (``closed_loop_qs``, ``lq_cost``, ``l2_gain``) that is
      ``refuted`` or ``conditions_infeasible`` → ``<failure>`` (the test ran and did
      not certify; the failure's ``type`` says which, and only ``refuted`` makes the
      exit code 1); one that is ``inconclusive`` or ``not_applicable`` →
      ``<error>``, since it makes the verdict inconclusive and the exit code 3;
    - an informational test (``open_loop_qs``, ``*.paper_vertex``,
      ``central_point``) that is not certified → ``<skipped>``: it is reported,
      never required (``open_loop_qs`` is infeasible for plants the controller
      certifiably stabilises).

    So the document has failures exactly when a verdict test ran and did not
    certify, and errors exactly when one is inconclusive or errs. A spec without a report
    (bad YAML, crash, timeout) has one testcase ``check`` with ``<error>``; with
    ``--simulate`` a testcase ``simulate`` is added. A testcase's time is the
    solver time of its test(s); a suite's is the spec's wall time (0 if cached).

    Parameters
    ----------
    results
        The results, in the order to list them.
    seconds
        The root's ``time``; default: the sum of the suites' times.
    baselines
        Spec path → (passed, message) of its ``--baseline`` comparison: a testcase
        ``baseline`` per spec, a ``<failure type="baseline_regression">`` when it
        did not pass.

    Returns
    -------
    str
        The document, UTF-8, with an XML declaration.
    """
    root = ET.Element("testsuites", name="lpvtool batch")
    totals = {"tests": 0, "failures": 0, "errors": 0, "skipped": 0}
    suite_time = 0.0
    suites = []
    for r in results:
        cases = _cases(r)
        if baselines and r.spec in baselines:
            passed, message = baselines[r.spec]
            cases.append(
                _Case("baseline", out=message)
                if passed
                else _Case("baseline", 0.0, "failure", "baseline_regression", message, message)
            )
        counts = {
            "tests": len(cases),
            "failures": sum(c.kind == "failure" for c in cases),
            "errors": sum(c.kind == "error" for c in cases),
            "skipped": sum(c.kind == "skipped" for c in cases),
        }
        for k, v in counts.items():
            totals[k] += v
        suite_time += r.seconds
        suites.append((r, cases, counts))
    for k, v in totals.items():
        root.set(k, str(v))
    root.set("time", _seconds(suite_time if seconds is None else seconds))
    for r, cases, counts in suites:
        suite = ET.SubElement(root, "testsuite", name=_xml_text(r.spec))
        for k, v in counts.items():
            suite.set(k, str(v))
        suite.set("time", _seconds(r.seconds))
        props = ET.SubElement(suite, "properties")
        verdict = (r.report or {}).get("verdict")
        for key, value in (
            ("outcome", r.outcome),
            ("verdict", verdict or ""),
            ("sha256", r.sha256 or ""),
            ("cached", "true" if r.cached else "false"),
            ("lpvtool", __version__),
        ):
            ET.SubElement(props, "property", name=key, value=value)
        for c in cases:
            case = ET.SubElement(
                suite,
                "testcase",
                name=_xml_text(c.name),
                classname=_xml_text(r.spec),
                time=_seconds(c.seconds),
            )
            if c.kind is not None:
                child = ET.SubElement(case, c.kind, message=_xml_text(c.message))
                if c.kind != "skipped":
                    child.set("type", c.type)
                    child.text = _xml_text(c.text)
            if c.out:
                ET.SubElement(case, "system-out").text = _xml_text(c.out)
        if r.notes:
            ET.SubElement(suite, "system-out").text = _xml_text("\n".join(r.notes))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
