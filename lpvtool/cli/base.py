"""What every command shares: the consoles, the exit codes, the error mapping, output.

Exit codes: 0 certified, 1 not certified (refuted: the property itself is disproved),
2 bad input or usage, 3 inconclusive or solver failure (this includes "the chosen LMI
conditions are infeasible", which disproves nothing). They are defined here and nowhere else; the
classification of exceptions they map from is :func:`lpvtool.errors.classify`.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.text import Text
from typer.core import TyperCommand, TyperGroup

from lpvtool.errors import FailureKind, Outcome, SpecErrors, UsageError, classify

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_CERTIFIED",
    "EXIT_INCONCLUSIVE",
    "EXIT_NOT_CERTIFIED",
    "emit",
    "err",
    "EXIT_CODES_HELP",
    "LpvCommand",
    "LpvGroup",
    "check_write_targets",
    "epilog",
    "exit_code",
    "find_spec",
    "out",
    "refuse_overwriting",
    "run_command",
    "say",
]

EXIT_CERTIFIED, EXIT_NOT_CERTIFIED, EXIT_BAD_INPUT, EXIT_INCONCLUSIVE = 0, 1, 2, 3

_VERDICT_EXIT: dict[str, int] = {
    "certified": EXIT_CERTIFIED,
    "refuted": EXIT_NOT_CERTIFIED,
    # The sufficient conditions fail: a statement about the test, not the plant.
    "conditions_infeasible": EXIT_INCONCLUSIVE,
    "inconclusive": EXIT_INCONCLUSIVE,
}
_FAILURE_EXIT: dict[FailureKind, int] = {
    "bad_input": EXIT_BAD_INPUT,
    "solver_failure": EXIT_INCONCLUSIVE,
    "internal": EXIT_INCONCLUSIVE,
    "infeasible": EXIT_NOT_CERTIFIED,  # no gain can exist (proven): exit 1
    "no_solution": EXIT_INCONCLUSIVE,  # the synthesis LMIs found none: disproves nothing
    "timeout": EXIT_INCONCLUSIVE,
    "worker_died": EXIT_INCONCLUSIVE,
}

#: The flag of each option the core names in a :class:`UsageError`.
_FLAGS = {
    "gamma": "--gamma",
    "grid": "--grid",
    "timeout": "--timeout",
    "workers": "-j",
    "dask": "--dask",
    "solver": "--solver",
    "max_lmis": "--max-lmis",
    "max_memory": "--max-memory",
    "sample_time": "--sample-time",
}

#: The exit codes, as every command's help lists them.
EXIT_CODES_HELP = (
    "Exit codes: 0 certified · 1 not certified (refuted: the property is disproved) · "
    "2 bad input or usage · 3 inconclusive (the LMI conditions are infeasible, which "
    "disproves nothing, or unsettled) or solver failure."
)


def epilog(example: str, *, codes: str) -> str:
    """The help epilog of a command: one example, then that command's own exit codes."""
    return f"Example: {example}\n\n{codes}"


_METAVARS = {"int": "N", "float": "X", "str": "TEXT", "path": "FILE", "list[str]": "TEXT"}


class _PlainHelp:
    """The help of flags and arguments without Python types (mixed into commands and groups)."""

    def get_params(self, ctx: Any) -> list[Any]:
        params = super().get_params(ctx)  # type: ignore[misc]
        for p in params:
            _plain_param(p, ctx)
        return list(params)


class LpvCommand(_PlainHelp, TyperCommand):
    """A typer command whose help shows no Python types: flags have no value, values a name.

    Bool flags show nothing after their name; other options show the metavar they
    declare, else N, X, TEXT or FILE; no ``[x>=0]`` ranges (the help text says them).
    """


class LpvGroup(_PlainHelp, TyperGroup):
    """The root group, with the same plain help as :class:`LpvCommand`."""


def _plain_param(p: Any, ctx: Any) -> None:
    if p.param_type_name == "option":
        if getattr(p, "is_flag", False) or getattr(p, "count", False):
            p.metavar = ""
        elif p.metavar is None:
            shown = str(p.display_type(ctx)).strip("<>")
            first = shown.split()[0] if shown else "text"
            p.metavar = _METAVARS.get(first, first.upper())
        for attr in ("min", "max"):  # typer's copy for the help; the type validates
            if hasattr(p, attr):
                setattr(p, attr, None)
    elif p.param_type_name == "argument":
        _plain_argument(p)


def _plain_argument(p: Any) -> None:
    """SPEC or PATH... in the usage line and the help, with no type after it.

    typer writes a required argument as ``{NAME}`` and adds ``<type>``; the name
    alone reads as every Unix man page writes it.
    """
    if p.metavar is None and p.name:
        p.metavar = p.name.upper()
    name = p.metavar + ("..." if p.nargs != 1 and not p.metavar.endswith("...") else "")
    usage = name if p.required else f"[{name}]"
    p.display_type_rich = lambda ctx: None
    p._usage_display_name = lambda: usage
    p._rich_display_name = lambda: name


out = Console(highlight=False)
err = Console(stderr=True, highlight=False)


def exit_code(outcome: Outcome, failure: FailureKind | None = None) -> int:
    """The exit code of an outcome (a verdict, or an error of kind ``failure``).

    Parameters
    ----------
    outcome
        ``certified``, ``refuted``, ``conditions_infeasible``, ``inconclusive`` or
        ``error``.
    failure
        For ``error``: its kind; None counts as internal.

    Returns
    -------
    int
        0 certified, 1 refuted (the property is disproved), 2 bad input, 3 anything
        else that is not proven either way.
    """
    if outcome == "error":
        return _FAILURE_EXIT[failure or "internal"]
    return _VERDICT_EXIT[outcome]


def find_spec(spec: Path | None, cwd: Path | None = None) -> Path:
    """The SPEC argument, or the nearest ``lpvtool.yaml`` or only ``*.yaml``, walking up.

    See :func:`lpvtool.cli.config.find_spec`.
    """
    from lpvtool.cli.config import find_spec as _find

    return _find(spec, cwd)


def check_write_targets(**targets: Path | None) -> None:
    """Refuse (exit 2) before any work an output file that cannot be written.

    Parameters
    ----------
    targets
        Flag name (``output``, ``plot``, ``csv``, ``junit``, ``json_file``) → the path
        the user gave, or None when not asked for.

    Raises
    ------
    UsageError
        If the folder of a target does not exist or is not a folder, or the target is
        a folder; the message names the flag and the path as given.
    """
    for name, target in targets.items():
        if target is None:
            continue
        flag = "--" + name.replace("_", "-") if name != "output" else "-o"
        parent = target.parent if str(target.parent) else Path(".")
        if target.is_dir():
            raise UsageError(f"{flag} {target}: is a folder; give a file name")
        if not parent.is_dir():
            missing = "is not a folder" if parent.exists() else "does not exist"
            raise UsageError(
                f"{flag} {target}: cannot write there: the folder {parent} {missing}; "
                "create it first, or choose another path"
            )
        if not os.access(parent, os.W_OK):
            raise UsageError(f"{flag} {target}: cannot write there: {parent} is not writable")


def refuse_overwriting(spec: Path, *targets: Path | None) -> None:
    """Refuse (exit 2) to write an output file over the input spec.

    Parameters
    ----------
    spec
        The spec being read.
    targets
        The files the command will write (None: not asked for).

    Raises
    ------
    UsageError
        If a target is the spec file itself (also through a link or another path).
    """
    for target in targets:
        if target is None:
            continue
        same = os.path.realpath(target) == os.path.realpath(spec)
        if not same and target.exists() and spec.exists():
            same = os.path.samefile(target, spec)
        if same:
            raise UsageError(
                f"{target} is the input spec; refusing to overwrite it with the report. "
                "Choose another output file."
            )


def say(label: str, message: str) -> None:
    """One message on stderr: the label styled, the text verbatim (no markup, no wrapping)."""
    line = Text(f"{label} ", style="bold red")
    line.append(message)
    err.print(line, soft_wrap=True, highlight=False)


def _message(exc: BaseException) -> str:
    """The core's message, with the flag named when the error concerns an option."""
    option = getattr(exc, "option", None)
    flag = _FLAGS.get(option) if isinstance(option, str) else None
    return f"{flag}: {exc}" if flag else str(exc)


def run_command(body: Callable[[], int]) -> None:
    """Run a command body; map lpvtool errors to messages and exit codes, never a traceback.

    The body runs with arb's working precision at 170 bits (the interval enclosures'
    precision, :func:`lpvtool.numerics.intervals.working_precision`): every ball the
    verification forms is as tight as the 170-bit intervals it replaced.
    """
    from lpvtool.numerics.precision import working_precision

    try:
        with working_precision():
            code = body()
        sys.stdout.flush()
    except BrokenPipeError:
        _quiet_broken_pipe()
        raise typer.Exit(0) from None
    except Exception as exc:
        kind = classify(exc)
        if kind.kind == "internal":  # a bug: say so plainly, claim nothing
            if os.environ.get("LPVTOOL_DEBUG"):
                raise
            say(
                kind.label,
                f"{kind.message} Rerun with LPVTOOL_DEBUG=1 for a traceback and report it.",
            )
        elif isinstance(exc, SpecErrors):  # every error of the spec, each on its own line
            for one in exc.errors:
                say(kind.label, one.format())
            say(kind.label, f"{len(exc.errors)} errors; nothing was checked")
        else:
            say(kind.label, _message(exc))
        code = _FAILURE_EXIT[kind.kind]
    raise typer.Exit(code)


def _quiet_broken_pipe() -> None:
    """The reader went away (``| head``): not an error; silence the final flush."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # not a real file descriptor (a test's captured stdout)
        pass


def emit(
    report: dict[str, Any], *, as_json: bool, output: Path | None, render: Callable[..., None]
) -> None:
    """Write the report to ``output`` (atomically), then print it as JSON or rendered."""
    from lpvtool.report.files import write_json_atomic

    if output is not None:
        write_json_atomic(output, report)
        err.print(Text(f"wrote {output}"), soft_wrap=True, highlight=False)
    try:
        if as_json:
            sys.stdout.write(json.dumps(report, indent=2, allow_nan=False) + "\n")
        else:
            render(report, out)
        sys.stdout.flush()
    except BrokenPipeError:  # the reader has gone (`| head`): the exit code still counts
        _quiet_broken_pipe()
