"""Command-line options shared by several commands (check, simulate, batch, …), defined once."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, cast

import typer

from lpvtool.errors import SDP_SOLVERS

if TYPE_CHECKING:
    from lpvtool.analysis import CheckOptions
    from lpvtool.lmi.pdlf.types import LyapunovForm
    from lpvtool.pipeline.run import Prepared, RateRequest
    from lpvtool.spec.types import ConditionRequest

__all__ = [
    "LyapunovOpt",
    "RatePlotOpt",
    "RatesOpt",
    "RefineOpt",
    "lyapunov_form",
    "rate_scalings",
    "ConditionsOpt",
    "CoverOpt",
    "ElevateOpt",
    "RefineToleranceOpt",
    "GammaOpt",
    "GridOpt",
    "JsonOpt",
    "MaxLmisOpt",
    "MaxMemoryOpt",
    "NoScaleOpt",
    "OutOpt",
    "QuietOpt",
    "SDP_SOLVERS_HELP",
    "SolverOpt",
    "SpecArg",
    "VerboseOpt",
    "check_options",
    "conditions_request",
    "rate_request",
    "resolve_run_options",
    "sdp_solvers",
    "validate_run_options",
]

SpecArg = Annotated[
    Path | None,
    typer.Argument(
        help="Plant spec (YAML). Default: lpvtool.yaml here, or the folder's only *.yaml.",
        show_default=False,
    ),
]
JsonOpt = Annotated[
    bool, typer.Option("--json", help="Print the JSON report on stdout, and nothing else there.")
]
CoverOpt = Annotated[
    bool,
    typer.Option(
        "--cover",
        help="Introduce fictitious parameters for the non-multi-affine terms (lpvtool cover).",
    ),
]
OutOpt = Annotated[
    Path | None,
    typer.Option("-o", "--output", help="Also write the JSON report to FILE, atomically."),
]
GammaOpt = Annotated[
    float | None,
    typer.Option("--gamma", metavar="G", help="L2 bound γ to test (overrides analysis.gamma)."),
]
#: Solvers that take semidefinite cones (LMIs); PICOS's own list is checked at run time.
SDP_SOLVERS_HELP = (
    f"{SDP_SOLVERS[0]} (default), {SDP_SOLVERS[1]}, and if installed {', '.join(SDP_SOLVERS[2:])}"
)

SolverOpt = Annotated[
    str | None,
    typer.Option(
        "--solver",
        metavar="NAME",
        help=f"A solver that takes semidefinite cones: {SDP_SOLVERS_HELP}. "
        "Default: clarabel, or solver in lpvtool.toml or pyproject.toml.",
        show_default=False,
    ),
]
GridOpt = Annotated[
    int | None,
    typer.Option(
        "--grid",
        min=0,
        metavar="N",
        help="Points per axis of the validation grid, 0 turns it off. Default: 11, or grid "
        "in lpvtool.toml or pyproject.toml.",
        show_default=False,
    ),
]
VerboseOpt = Annotated[
    bool,
    typer.Option(
        "-v",
        "--verbose",
        help="Also the design tables, the frozen-θ results, each test's message and hypotheses.",
    ),
]
QuietOpt = Annotated[
    bool, typer.Option("-q", "--quiet", help="Print only the verdict line (and errors).")
]
NoScaleOpt = Annotated[
    bool, typer.Option("--no-scale", help="Do not rescale states and time before solving.")
]
ConditionsOpt = Annotated[
    str | None,
    typer.Option(
        "--conditions",
        metavar="KIND",
        help="LMI conditions: auto (vertex where exact, else bernstein), vertex, pairwise, "
        "all_pairs, bernstein (overrides analysis.conditions).",
        show_default=False,
    ),
]
ElevateOpt = Annotated[
    int | None,
    typer.Option(
        "--elevate",
        min=0,
        max=200,
        help="Bernstein degree elevation k for every parameter: Π (3 + k) LMIs per test "
        "(overrides analysis.elevate).",
        show_default=False,
    ),
]
RefineToleranceOpt = Annotated[
    float | None,
    typer.Option(
        "--tolerance",
        min=0.0,
        metavar="T",
        help="Refine γ_min (and the rate-bounded γ, β) until proven / floor ≤ 1 + T "
        "(default: analysis.tolerance, else 0.02), or the budget (--max-lmis, CPU time) ends.",
        show_default=False,
    ),
]
MaxLmisOpt = Annotated[
    int | None,
    typer.Option(
        "--max-lmis",
        min=1,
        metavar="N",
        help="Refuse jobs with more LMIs per test (or vertices) than N (default 1024).",
    ),
]
MaxMemoryOpt = Annotated[
    float | None,
    typer.Option(
        "--max-memory",
        min=0.001,
        metavar="GIB",
        help="Refuse checks whose LMI data would take more than GIB gibibytes (default 2), "
        "as bounded from the spec before its model is built.",
        show_default=False,
    ),
]


def validate_run_options(*, gamma: float | None, solver: str) -> None:
    """Check ``--gamma`` and ``--solver`` before any work (``check`` and ``batch``).

    Parameters
    ----------
    gamma
        The γ to test, or None for the spec's own.
    solver
        The PICOS solver name.

    Raises
    ------
    lpvtool.errors.UsageError
        If γ is not a finite positive number, or the solver is not available or cannot
        take semidefinite cones (the message lists those that can).
    """
    from lpvtool.errors import UsageError, require_positive

    require_positive(gamma, what="the γ to test", option="gamma")
    if solver == "clarabel":  # the default: checked by the pipeline, without PICOS here
        return
    import picos

    known = picos.solvers.all_solvers()
    if solver in known and not _takes_lmis(known[solver]):
        raise UsageError(
            f"Solver '{solver}' cannot take semidefinite cones (LMIs), which every lpvtool "
            f"test needs. Solvers that can, available here: {', '.join(sdp_solvers())}.",
            option="solver",
        )
    _picos_options(solver)
    if solver not in SDP_SOLVERS:  # CheckOptions takes only these
        raise UsageError(
            f"Solver '{solver}' is not one lpvtool runs its LMIs on: {', '.join(SDP_SOLVERS)}.",
            option="solver",
        )


def _picos_options(solver: str) -> None:
    from lpvtool.errors import UsageError
    from lpvtool.lmi.conic.clarabel import picos_solver_options

    try:
        picos_solver_options(solver)
    except UsageError as exc:  # list only the solvers that can take LMIs
        message = str(exc)
        head, sep, _tail = message.partition("Available solvers:")
        if sep:
            hint = message.rsplit(";", 1)[-1].strip() if ";" in message else ""
            message = f"{head}Solvers that take semidefinite cones, available here: " + (
                f"{', '.join(sdp_solvers()) or 'none'}" + (f"; {hint}" if hint else ".")
            )
        raise UsageError(message, option="solver") from exc


def _takes_lmis(solver_class: Any) -> bool:
    """Whether a PICOS solver class accepts a problem with a linear matrix inequality."""
    import numpy as np
    import picos

    X = picos.SymmetricVariable("X", 2)
    problem = picos.Problem()
    problem.set_objective("min", picos.trace(X))
    problem.add_constraint(X >> picos.Constant(np.eye(2)))
    return bool(solver_class.supports(problem.footprint))


def sdp_solvers() -> list[str]:
    """The available solvers that take semidefinite cones: clarabel (lpvtool's bridge) first.

    Returns
    -------
    list of str
        Names accepted by ``--solver``.
    """
    import picos

    from lpvtool.lmi.conic.clarabel import ClarabelSolver

    names = ["clarabel"] if ClarabelSolver.available() else []
    known = picos.solvers.all_solvers()
    names += [n for n in sorted(picos.available_solvers()) if _takes_lmis(known[n])]
    return names


def resolve_run_options(*, solver: str | None, grid: int | None) -> tuple[str, int]:
    """``--solver`` and ``--grid``: the flag, else the project config, else the built-in.

    Parameters
    ----------
    solver, grid
        The flags as given (None: not given).

    Returns
    -------
    tuple
        The solver name and the points per axis.
    """
    from lpvtool.cli.config import load_config

    config = load_config()
    solver = solver if solver is not None else config.solver or "clarabel"
    grid = grid if grid is not None else config.grid if config.grid is not None else 11
    return solver, grid


def conditions_request(text: str | None) -> ConditionRequest | None:
    """Check ``--conditions`` against the known kinds (None: the spec's own).

    Raises
    ------
    lpvtool.errors.UsageError
        If the text is not one of ``CONDITION_REQUESTS``.
    """
    from lpvtool.errors import UsageError
    from lpvtool.spec.types import CONDITION_REQUESTS

    if text is None:
        return None
    if text not in CONDITION_REQUESTS:
        raise UsageError(f"--conditions must be one of {', '.join(CONDITION_REQUESTS)}, got {text}")
    return cast("ConditionRequest", text)


LyapunovOpt = Annotated[
    str | None,
    typer.Option(
        "--lyapunov",
        metavar="common|affine|multiaffine",
        help="Run the rate-bounded tests with P(θ): common, affine or multiaffine "
        "(default affine when the spec declares rate bounds).",
        show_default=False,
    ),
]
RatesOpt = Annotated[
    str | None,
    typer.Option(
        "--rates",
        metavar="S,S,...",
        help="Sweep γ against scalings of the declared rate bounds, e.g. 0,0.5,1,2 "
        "(arbitrarily fast θ is always added as the end of the curve).",
        show_default=False,
    ),
]
RatePlotOpt = Annotated[
    Path | None,
    typer.Option("--plot", help="Write the rate sweep's plot to FILE.png or FILE.svg."),
]
RefineOpt = Annotated[
    int | None,
    typer.Option(
        "--refine",
        min=0,
        max=50,
        help="Adaptive subdivision rounds of the rate-bounded tests (default 10).",
        show_default=False,
    ),
]


def rate_scalings(text: str | None) -> tuple[float, ...] | None:
    """``--rates 0,0.5,1,2`` as numbers ≥ 0 (``inf`` allowed)."""
    from lpvtool.errors import UsageError

    if text is None:
        return None
    out = []
    for item in text.split(","):
        try:
            x = float(item.strip())
        except ValueError:
            raise UsageError(
                f"--rates {text}: expected comma-separated numbers ≥ 0, found '{item.strip()}'"
            ) from None
        if not x >= 0:
            raise UsageError(f"--rates {text}: a rate scaling must be ≥ 0, found {item.strip()}")
        out.append(x)
    return tuple(out)


def lyapunov_form(text: str | None) -> str | None:
    """``--lyapunov`` checked against its choices."""
    from lpvtool.errors import UsageError

    if text is not None and text not in ("common", "affine", "multiaffine"):
        raise UsageError(f"--lyapunov {text}: expected common, affine or multiaffine")
    return text


def check_options(
    prepared: Prepared,
    *,
    gamma: float | None,
    solver: str,
    grid: int,
    scale: bool,
    conditions: str | None,
    elevate: int | None,
    refine_tolerance: float | None = None,
) -> CheckOptions:
    """``check``'s options from its flags, built and validated here, at the edge.

    Through the one constructor, :func:`lpvtool.pipeline.run.check_options` (the batch
    builds its jobs' options there too), after :func:`resolve_run_options` and
    :func:`validate_run_options`.

    Raises
    ------
    lpvtool.errors.UsageError
        An unknown ``--conditions``, an elevation that does not fit the parameters, or a
        value the options refuse (``--grid 1``).
    """
    from lpvtool.errors import UsageError
    from lpvtool.pipeline.run import check_options as build

    request = conditions_request(conditions)
    try:
        return build(
            prepared,
            gamma=gamma,
            solver=solver,
            grid=grid,
            scale=scale,
            conditions=request,
            elevate=elevate,
            refine_tolerance=refine_tolerance,
        )
    except ValueError as exc:  # the options refuse it: the flag's fault, not a bug
        name, sep, rest = str(exc).partition(": ")
        if sep and name.startswith("CheckOptions."):  # "CheckOptions.grid: expected …"
            raise UsageError(rest, option=name.removeprefix("CheckOptions.")) from exc
        raise UsageError(str(exc)) from exc


def rate_request(
    *, lyapunov: str | None, rates: tuple[float, ...] | None, refine: int | None
) -> RateRequest:
    """What ``--lyapunov``, ``--rates`` and ``--refine`` ask of the rate-bounded tests.

    ``rates`` are the scalings of :func:`rate_scalings`.

    Raises
    ------
    lpvtool.errors.UsageError
        An unknown ``--lyapunov``.
    """
    from lpvtool.pipeline.run import RateRequest

    form = lyapunov_form(lyapunov)
    return RateRequest(lyapunov=cast("LyapunovForm | None", form), sweep=rates or (), refine=refine)
