"""``lpvtool export``: write the scheduled controller with its certificate's identity.

The check runs first, through the pipeline, with the same options as ``lpvtool check``;
its JSON report is written beside the code and its sha256 is in every file. Each file
is written atomically (whole or not at all).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.text import Text

from lpvtool.cli.base import (
    LpvCommand,
    epilog,
    err,
    exit_code,
    find_spec,
    refuse_overwriting,
    run_command,
)
from lpvtool.cli.options import (
    ConditionsOpt,
    CoverOpt,
    ElevateOpt,
    GammaOpt,
    GridOpt,
    LyapunovOpt,
    MaxLmisOpt,
    NoScaleOpt,
    QuietOpt,
    RatesOpt,
    RefineOpt,
    SolverOpt,
    SpecArg,
    conditions_request,
    lyapunov_form,
    rate_scalings,
    resolve_run_options,
    validate_run_options,
)
from lpvtool.errors import UsageError

__all__ = ["EXPORT_EXIT_CODES", "export", "register"]

EXPORT_EXIT_CODES = (
    "Exit codes: 0 written, certified · 2 bad input or usage (also: not certified without "
    "--allow-uncertified, or DIR missing or not writable; nothing is written) · with "
    "--allow-uncertified the files are written and the exit code is check's: 1 refuted, "
    "3 inconclusive or solver failure."
)

FormatOpt = Annotated[
    str,
    typer.Option("--format", "-f", help="c (a C99 header and source), json or python."),
]
DirOpt = Annotated[
    Path,
    typer.Option("-o", "--output", metavar="DIR", help="The folder to write into (it must exist)."),
]
PrecisionOpt = Annotated[
    str,
    typer.Option("--precision", help="The C arithmetic: double (bit-exact) or float."),
]
PolicyOpt = Annotated[
    str,
    typer.Option(
        "--out-of-box",
        help="θ outside the box: clip (onto the box) or flag (clip, and return status 1).",
    ),
]
SaturateOpt = Annotated[
    bool,
    typer.Option(
        "--saturate",
        help="Clip u to the spec's input_bounds (the certificates assume no saturation).",
    ),
]
AllowOpt = Annotated[
    bool,
    typer.Option(
        "--allow-uncertified",
        help="Export gains whose check is not certified; every file says so on its first line.",
    ),
]


def _check_dir(directory: Path) -> None:
    """DIR exists, is a folder and is writable: else exit 2 before any work."""
    if not directory.exists():
        raise UsageError(f"-o {directory}: the folder does not exist; create it first")
    if not directory.is_dir():
        raise UsageError(f"-o {directory}: is not a folder; give the folder to write into")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise UsageError(f"-o {directory}: cannot write there: the folder is not writable")


def export(
    spec: SpecArg = None,
    fmt: FormatOpt = "c",
    output: DirOpt = Path("."),
    precision: PrecisionOpt = "double",
    out_of_box: PolicyOpt = "clip",
    saturate: SaturateOpt = False,
    allow_uncertified: AllowOpt = False,
    gamma: GammaOpt = None,
    solver: SolverOpt = None,
    grid: GridOpt = None,
    cover: CoverOpt = False,
    no_scale: NoScaleOpt = False,
    conditions: ConditionsOpt = None,
    elevate: ElevateOpt = None,
    lyapunov: LyapunovOpt = None,
    rates: RatesOpt = None,
    refine: RefineOpt = None,
    max_lmis: MaxLmisOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Write K(θ) = Σ α_i(θ) K_i and u = −K(θ)x as code, with the certificate's identity.

    The check runs first with the same options as `lpvtool check`; its report is written
    beside the code. --saturate clips u to input_bounds: the certificates assume no
    saturation, so the files say that saturation is outside them.
    """

    def body() -> int:
        from lpvtool.export.run import ExportOptions

        _check_dir(output)
        options = ExportOptions(
            format=fmt,  # type: ignore[arg-type]
            precision=precision,  # type: ignore[arg-type]
            policy=out_of_box,  # type: ignore[arg-type]
            saturate=saturate,
            allow_uncertified=allow_uncertified,
        )
        solver_, grid_ = resolve_run_options(solver=solver, grid=grid)
        validate_run_options(gamma=gamma, solver=solver_)
        scalings = rate_scalings(rates)
        conditions_request(conditions)  # an unknown --conditions is refused before any work
        form = lyapunov_form(lyapunov)
        path = find_spec(spec)
        from lpvtool.spec import load_spec

        loaded = load_spec(path)
        from lpvtool.cli.check import _limits
        from lpvtool.cli.options import check_options as edge_check_options
        from lpvtool.cli.options import rate_request
        from lpvtool.export.run import export_check, file_names, refuse_unsupported

        refuse_overwriting(
            path, *(output / name for name in file_names(loaded.name, options.format))
        )
        from lpvtool.pipeline.run import check_spec, prepare

        prepared = prepare(loaded, str(path), cover=cover, limits=_limits(max_lmis))
        refuse_unsupported(prepared, options)
        check_options: dict[str, Any] = {
            "gamma": gamma,
            "solver": solver_,
            "grid": grid_,
            "scale": not no_scale,
            "conditions": conditions,
            "elevate": elevate,
            "lyapunov_form": form,  # --lyapunov: the form of P(θ)
            "rates": list(scalings) if scalings is not None else None,
            "refine": refine,
            "max_lmis": max_lmis,
            "cover": cover,
        }
        from lpvtool.cli.progress import stage_progress

        run_options = edge_check_options(
            prepared,
            gamma=gamma,
            solver=solver_,
            grid=grid_,
            scale=not no_scale,
            conditions=conditions,
            elevate=elevate,
        )
        rate_req = rate_request(lyapunov=lyapunov, rates=scalings, refine=refine)
        with stage_progress(quiet=quiet) as progress:
            run = check_spec(
                prepared, run_options, rates=rate_req, limits=_limits(max_lmis), progress=progress
            )
        exported = export_check(run, check_options=check_options, options=options)
        from lpvtool.report.files import write_atomic

        for name, text in exported.files:
            write_atomic(output / name, text)
            err.print(Text(f"wrote {output / name}"), soft_wrap=True, highlight=False)
        print(exported.identity.first_line())
        if fmt == "c":
            for line in exported.operations.lines(exported.prefix):
                print(line)
        return exit_code(run.result.verdict)

    run_command(body)


def register(app: typer.Typer) -> None:
    """Add ``export`` to ``app``.

    Parameters
    ----------
    app
        The typer application (``lpvtool.cli.app``).
    """
    example = "lpvtool export specs/buck.yaml --gamma 500 --format c -o build/"
    app.command("export", cls=LpvCommand, epilog=epilog(example, codes=EXPORT_EXIT_CODES))(export)
