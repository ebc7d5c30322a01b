"""``lpvtool simulate SPEC --witness REPORT.json``: replay a check report's witnesses.

Exit codes: 0 every replay confirms its report's claim · 2 bad input (the report is of
another spec, carries no witness, cannot be read) · 3 a replay does not confirm its claim.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from lpvtool.cli.base import EXIT_INCONCLUSIVE, emit, err, find_spec, refuse_overwriting

__all__ = ["read_report", "replay_witness"]


def read_report(path: Path, *, option: str = "--witness") -> dict[str, Any]:
    """A check report's JSON (``option`` names the flag in the messages)."""
    from lpvtool.errors import UsageError

    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise UsageError(f"{option} {path}: cannot read it as JSON ({exc})") from exc
    if not isinstance(document, dict):
        raise UsageError(f"{option} {path}: not a check report (a JSON object was expected)")
    return document


def replay_witness(
    spec: Path | None,
    report_path: Path,
    tests: list[str] | None,
    plot: Path | None,
    as_json: bool,
    output: Path | None,
) -> int:
    """Replay the witnesses of ``report_path`` on ``spec``; the exit code."""
    from rich.text import Text

    from lpvtool.errors import UsageError
    from lpvtool.pipeline.run import prepare
    from lpvtool.pipeline.witness import replay_report
    from lpvtool.render.witness import render_replays, witness_plot
    from lpvtool.report.files import write_bytes_atomic
    from lpvtool.spec import load_spec

    fmt = None
    if plot is not None:
        fmt = plot.suffix.lower().lstrip(".")
        if fmt not in ("png", "svg"):
            raise UsageError(
                f"--plot {plot}: expected a .png or .svg file name, found {plot.suffix or 'none'}"
            )
    path = find_spec(spec)
    refuse_overwriting(path, output, plot)
    report = read_report(report_path)
    parsed = load_spec(path)  # hashed as check hashed it
    cover = bool(report.get("covering")) and not parsed.scheduling
    prepared = prepare(parsed, str(path), cover=cover)
    replays = replay_report(
        prepared, report, where=f"--witness {report_path}", tests=tuple(tests or ())
    )
    if plot is not None and fmt is not None:
        write_bytes_atomic(plot, witness_plot(replays, fmt))
        err.print(Text(f"wrote {plot}"), soft_wrap=True, highlight=False)
    out = {
        "spec": str(path),
        "report": str(report_path),
        "spec_sha256": prepared.spec.sha256,
        "replays": [r.as_dict() for r in replays],
        "confirmed": all(r.confirms for r in replays),
    }
    emit(out, as_json=as_json, output=output, render=render_replays)
    return 0 if out["confirmed"] else EXIT_INCONCLUSIVE
