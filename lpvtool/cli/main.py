"""The command line: parse options, call one core function, render, map errors to exit codes.

Exit codes: 0 certified, 1 not certified (refuted), 2 bad input or usage,
3 inconclusive or solver failure (defined in :mod:`lpvtool.cli.base`).

The commands live in :mod:`.check` (vertices, design, check, cover, schema),
:mod:`.simulate` and :mod:`.batch`; each module registers its own on :data:`app`.
"""

from __future__ import annotations

from typing import Annotated

import typer

from lpvtool import __version__
from lpvtool.cli import batch, check, export, simulate
from lpvtool.cli.base import EXIT_CODES_HELP, LpvGroup

__all__ = ["app", "main"]

app = typer.Typer(
    add_completion=True,
    cls=LpvGroup,
    pretty_exceptions_enable=False,
    no_args_is_help=True,
    help="Gain-scheduled (LPV) state feedback from a YAML plant spec, "
    "with verified LMI certificates.",
    epilog="Example: lpvtool check specs/buck.yaml\n\n" + EXIT_CODES_HELP,
)


def _version(value: bool) -> None:
    if value:
        print(f"lpvtool {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """Gain-scheduled (LPV) state feedback from a YAML plant spec."""


check.register(app)
batch.register(app)
simulate.register(app)
export.register(app)


def main() -> None:
    """Console-script entry point.

    OpenBLAS runs on one thread unless the environment says otherwise: lpvtool makes
    many small matrix calls, and on a loaded 2-core machine the thread hand-offs cost
    more than they save (``check`` at q = 6, n = 4: 4.5 s → 3.4 s CPU). numpy is not
    imported yet at this point, so the setting takes effect.
    """
    import os

    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    app()


if __name__ == "__main__":
    main()
