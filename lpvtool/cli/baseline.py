"""The options ``--baseline``, ``--update-baseline``, ``--baseline-tolerance``, and so on.

``check`` compares its report with a stored one (:mod:`lpvtool.report.baseline`) and
exits 1 on a regression, 0 otherwise; ``--update-baseline`` writes the baseline
instead. ``batch`` does the same for every spec, with one baseline file per spec under
a folder. The comparison is printed on stderr, so ``--json`` keeps stdout the report.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.text import Text

from lpvtool.errors import UsageError

__all__ = [
    "AllowStaleOpt",
    "BaselineOpt",
    "BaselineCheck",
    "BaselineRun",
    "ToleranceOpt",
    "UpdateBaselineOpt",
    "baseline_file",
    "baseline_outcome",
    "prepare_baseline",
    "print_comparison",
]

BaselineOpt = Annotated[
    Path | None,
    typer.Option(
        "--baseline",
        metavar="FILE",
        help="Compare with this stored report: exit 1 if a status, γ_min, margin or the "
        "verdict regressed, 0 otherwise (batch: a folder of them, one per spec).",
    ),
]
UpdateBaselineOpt = Annotated[
    bool,
    typer.Option(
        "--update-baseline", help="Write the --baseline file from this run instead of comparing."
    ),
]
ToleranceOpt = Annotated[
    float | None,
    typer.Option(
        "--baseline-tolerance",
        metavar="REL",
        help="Relative growth of γ_min, or shrinking of a margin, that counts as a "
        "regression (default 0.01).",
    ),
]
AllowStaleOpt = Annotated[
    bool,
    typer.Option(
        "--allow-stale-baseline",
        help="Compare even with a baseline of another spec hash or lpvtool version.",
    ),
]


@dataclass(frozen=True)
class BaselineRun:
    """The baseline options of one command, checked before any work.

    Parameters
    ----------
    path
        The ``--baseline`` file (or folder, for batch).
    update
        Write it instead of comparing.
    tolerance
        Relative tolerance of the comparison.
    allow_stale
        Compare with a stale baseline instead of refusing it.
    """

    path: Path
    update: bool = False
    tolerance: float = 0.01
    allow_stale: bool = False

    @classmethod
    def of(
        cls,
        path: Path | None,
        *,
        update: bool,
        tolerance: float | None,
        allow_stale: bool,
        folder: bool = False,
    ) -> BaselineRun | None:
        """The options as given, validated (None: no ``--baseline``).

        Raises
        ------
        UsageError
            For ``--update-baseline`` or ``--baseline-tolerance`` without ``--baseline``, a
            negative or non-finite tolerance, or an unwritable baseline to update.
        """
        if path is None:
            if update or tolerance is not None or allow_stale:
                raise UsageError(
                    "--update-baseline, --baseline-tolerance and --allow-stale-baseline "
                    "need --baseline FILE"
                )
            return None
        from lpvtool.report.baseline import DEFAULT_TOLERANCE

        tol = DEFAULT_TOLERANCE if tolerance is None else tolerance
        if not (0 <= tol < float("inf")):
            raise UsageError(f"--baseline-tolerance {tolerance}: expected a finite number ≥ 0")
        if folder:
            if path.exists() and not path.is_dir():
                raise UsageError(f"--baseline {path}: expected a folder of baselines")
            if not update and not path.is_dir():
                raise UsageError(
                    f"--baseline {path}: no such folder; record it first with --update-baseline"
                )
        elif update:
            from lpvtool.cli.base import check_write_targets

            check_write_targets(baseline=path)
        return cls(path, update, tol, allow_stale)


def _read(path: Path) -> dict[str, Any]:
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UsageError(f"--baseline {path}: cannot read it as JSON ({exc})") from exc
    if not isinstance(document, dict):
        raise UsageError(f"--baseline {path}: not a baseline (a JSON object was expected)")
    return document


@dataclass(frozen=True)
class BaselineCheck:
    """One spec's baseline, read and checked for staleness before any work.

    Parameters
    ----------
    options
        The command's baseline options.
    file
        This spec's baseline file.
    spec_sha
        The sha256 of the spec file's bytes.
    document
        The baseline as read (None when it is to be written).
    notes
        What to print with the comparison (a stale baseline allowed anyway).
    """

    options: BaselineRun
    file: Path
    spec_sha: str
    document: dict[str, Any] | None
    notes: tuple[str, ...] = ()


def baseline_file(folder: Path, spec: str) -> Path:
    """The baseline of ``spec`` in a batch's ``--baseline`` folder: its path, as ``.json``.

    ``specs/buck.yaml`` → ``FOLDER/specs/buck.json``; an absolute path loses its root.
    """
    rel = Path(spec)
    if rel.is_absolute():
        rel = Path(*rel.parts[1:])
    return folder / rel.with_suffix(".json")


def prepare_baseline(options: BaselineRun, file: Path, spec_sha: str) -> BaselineCheck:
    """Read ``file`` (unless it is to be written) and refuse it when stale, before work.

    Raises
    ------
    UsageError
        If the file cannot be read as a baseline, or is stale without ``allow_stale``.
    """
    from lpvtool import __version__
    from lpvtool.report.baseline import baseline_report, staleness

    digest = spec_sha
    if options.update:
        return BaselineCheck(options, file, digest, None)
    if not file.is_file():
        raise UsageError(f"--baseline {file}: no such file; record it first with --update-baseline")
    document = _read(file)
    try:
        baseline_report(document)
    except ValueError as exc:
        raise UsageError(f"--baseline {file}: {exc}") from exc
    stale = staleness(document, spec_sha=digest, version=__version__)
    notes: tuple[str, ...] = ()
    if stale:
        text = f"the baseline {file} is stale: " + "; ".join(stale)
        if not options.allow_stale:
            raise UsageError(text + " (--allow-stale-baseline compares anyway)")
        notes = (text + "; compared anyway (--allow-stale-baseline)",)
    return BaselineCheck(options, file, digest, document, notes)


def baseline_outcome(check: BaselineCheck, report: dict[str, Any]) -> tuple[int, list[str]]:
    """Write or compare one spec's baseline: (exit code, lines to print).

    Writing gives 0; comparing gives 1 on a regression and 0 otherwise.
    """
    from lpvtool import __version__
    from lpvtool.report.baseline import baseline_document, baseline_report, compare
    from lpvtool.report.files import write_json_atomic

    if check.document is None:
        document = baseline_document(report, spec_sha=check.spec_sha, version=__version__)
        check.file.parent.mkdir(parents=True, exist_ok=True)
        write_json_atomic(check.file, document)
        return 0, [f"wrote the baseline {check.file}"]
    result = compare(baseline_report(check.document), report, tolerance=check.options.tolerance)
    lines = [*check.notes, result.summary()]
    lines += [f"  regression: {c.message}" for c in result.regressions]
    lines += [f"  improvement: {c.message}" for c in result.improvements]
    return (0 if result.passed else 1), lines


def print_comparison(lines: list[str]) -> None:
    """The comparison's lines on stderr."""
    from lpvtool.cli.base import err

    for line in lines:
        err.print(Text(line), soft_wrap=True, highlight=False)
