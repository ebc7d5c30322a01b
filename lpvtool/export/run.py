"""From a check to the exported files: what ``lpvtool export`` computes (no I/O here).

With declared ``scheduling:`` variables or ``--cover`` the gains are scheduled on
ξ = f(θ); the files then compute ξ from θ (:mod:`lpvtool.export.schedule`).

:func:`refuse_unsupported` runs before any work; :func:`export_check` takes the
:class:`~lpvtool.pipeline.run.CheckRun` of ``check`` with the same options and returns
the files' names and texts, which the CLI writes atomically.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from lpvtool import __version__
from lpvtool.errors import UsageError
from lpvtool.export.c_source import Precision, c_identifier, c_source
from lpvtool.export.identity import CertificateIdentity, identity_of, report_text
from lpvtool.export.law import OperationCount, OutOfBoxPolicy, ScheduledLaw
from lpvtool.export.lookup import lookup_document
from lpvtool.export.python_source import python_source
from lpvtool.export.schedule import Scheduling
from lpvtool.pipeline.run import CheckRun, Prepared

__all__ = [
    "ExportFormat",
    "ExportOptions",
    "Exported",
    "export_check",
    "file_names",
    "refuse_unsupported",
    "scheduling_of",
]

ExportFormat = Literal["c", "json", "python"]


@dataclass(frozen=True)
class ExportOptions:
    """What to write: the format, the arithmetic of C, the out-of-box policy, saturation."""

    format: ExportFormat = "c"
    precision: Precision = "double"
    policy: OutOfBoxPolicy = "clip"
    saturate: bool = False
    allow_uncertified: bool = False

    def __post_init__(self) -> None:
        for name, value, allowed in (
            ("format", self.format, ("c", "json", "python")),
            ("precision", self.precision, ("double", "float")),
            ("policy", self.policy, ("clip", "flag")),
        ):
            if value not in allowed:
                raise UsageError(
                    f"--{name.replace('policy', 'out-of-box')}: expected one of "
                    f"{', '.join(allowed)}, found {value!r}"
                )
        if self.precision == "float" and self.format != "c":
            raise UsageError(
                f"--precision float applies to --format c only; {self.format} is double"
            )


@dataclass(frozen=True)
class Exported:
    """The files to write, (name, text) in order, and what they hold."""

    prefix: str
    law: ScheduledLaw
    identity: CertificateIdentity
    files: tuple[tuple[str, str], ...]
    operations: OperationCount


def file_names(spec_name: str, fmt: ExportFormat) -> tuple[str, ...]:
    """The names of the files an export writes, in order: the code, then the report."""
    prefix = c_identifier(spec_name) + "_controller"
    code = {"c": (f"{prefix}.h", f"{prefix}.c"), "json": (f"{prefix}.json",)}.get(
        fmt, (f"{prefix}.py",)
    )
    return (*code, f"{prefix}_report.json")


def _sympy_of(expression: Any, plant: Any) -> Any:
    """A covering's exact ξ_k (python-flint) as the sympy expression the code printer walks.

    Read from its printed text by lpvtool's own safe parser (not eval/sympify); the text
    is sympy's ``str`` of the same value (:func:`lpvtool.numerics.exact_text.factor_text`),
    so the tree, and the generated code, are those of the sympy reading.
    """
    from lpvtool.numerics.exact import Exact

    if not isinstance(expression, Exact):
        return expression
    from lpvtool.numerics.exact_text import factor_text
    from lpvtool.spec.expr import parse_expression

    names = dict(zip(plant.parameter_names, plant.symbols, strict=True))
    return parse_expression(factor_text(expression), names)


def scheduling_of(prepared: Prepared) -> Scheduling | None:
    """ξ = f(θ) of declared scheduling variables or a covering, None without them.

    Raises
    ------
    UsageError
        An expression that cannot be exported (a function, a non-integer power).
    """
    if prepared.truth is None:
        return None
    from lpvtool.numerics.exact import Exact, exact_symbol

    covering = prepared.truth.covering
    plant = prepared.truth.model
    by_name = {f.name: f.expression for f in covering.fictitious}
    symbols: dict[str, Any]
    if by_name and all(isinstance(e, Exact) for e in by_name.values()):  # no sympy
        symbols = {n: exact_symbol(n, plant.parameter_names) for n in plant.parameter_names}
    else:
        by_name = {n: _sympy_of(e, plant) for n, e in by_name.items()}
        symbols = dict(zip(plant.parameter_names, plant.symbols, strict=True))
    coordinates = prepared.model.parameter_names
    if tuple(covering.coordinates) != tuple(coordinates):  # pragma: no cover - one order
        raise UsageError(
            f"{prepared.path}: the covering's coordinates {covering.coordinates} are not "
            f"the controller's {coordinates}; export cannot order them"
        )
    expressions = tuple(by_name.get(c, symbols.get(c)) for c in coordinates)
    if any(e is None for e in expressions):  # pragma: no cover - kept θ or a ρ_k
        raise UsageError(f"{prepared.path}: a scheduling coordinate has no expression in θ")
    poly = plant.polytope
    return Scheduling(
        parameters=poly.names,
        lower=poly.lower,
        upper=poly.upper,
        coordinates=tuple(coordinates),
        expressions=tuple(e for e in expressions if e is not None),
    )


def refuse_unsupported(prepared: Prepared, options: ExportOptions) -> None:
    """Refuse, before the check runs, what this export cannot write faithfully.

    Raises
    ------
    UsageError
        A scheduling expression that cannot be exported (in float: one with a divisor
        within its rounding error of 0), or ``--saturate`` without the spec's
        ``input_bounds``.
    """
    spec = prepared.spec
    scheduling = scheduling_of(prepared)
    if scheduling is not None and options.precision == "float":
        from lpvtool.export.law import FLOAT_UNIT

        scheduling.float_errors(FLOAT_UNIT)  # a divisor too close to 0 is refused here
    if options.saturate and spec.input_bounds is None:
        raise UsageError(
            f"--saturate clips u to the spec's input_bounds, but {prepared.path} declares none; "
            "add input_bounds: {<input>: [min, max]} or drop --saturate"
        )


def _law(run: CheckRun, options: ExportOptions) -> ScheduledLaw:
    model = run.prepared.model
    poly = model.polytope
    bounds = run.prepared.spec.input_bounds if options.saturate else None
    return ScheduledLaw(
        parameters=poly.names,
        states=model.states,
        inputs=model.inputs,
        lower=poly.lower,
        upper=poly.upper,
        K=np.asarray(run.gains.K, dtype=float),
        policy=options.policy,
        saturate=options.saturate,
        input_lower=None if bounds is None else bounds[0],
        input_upper=None if bounds is None else bounds[1],
        scheduling=scheduling_of(run.prepared),
    )


def export_check(
    run: CheckRun,
    *,
    check_options: Mapping[str, Any],
    options: ExportOptions,
) -> Exported:
    """The files of the export of ``run``: the controller, and the report it rests on.

    Parameters
    ----------
    run
        ``check_spec``'s result with ``check_options``.
    check_options
        The options of the check, JSON-ready, as canonicalised into the identity.
    options
        The export's own options.

    Raises
    ------
    UsageError
        The verdict is not ``certified`` and ``allow_uncertified`` is false.
    """
    spec = run.prepared.spec
    if spec.sha256 is None:
        raise UsageError("export needs a spec read from a file (its sha256 names it)")
    verdict = str(run.report.get("verdict"))
    if verdict != "certified" and not options.allow_uncertified:
        raise UsageError(
            f"{run.prepared.path}: the check's verdict is {verdict}, so no certificate covers "
            f"these gains ({run.report.get('summary', '')}); nothing was written. Pass "
            "--allow-uncertified to export them anyway (every file then says so on its "
            "first line)"
        )
    prefix = c_identifier(spec.name) + "_controller"
    report_file = f"{prefix}_report.json"
    identity = identity_of(
        spec_sha256=spec.sha256,
        spec_file=run.prepared.path,
        options=check_options,
        report=run.report,
        report_file=report_file,
        rates=[(p.name, p.rate) for p in spec.parameters],
        version=__version__,
    )
    law = _law(run, options)
    files: list[tuple[str, str]] = []
    if options.format == "c":
        code = c_source(law, identity, prefix=prefix, precision=options.precision)
        files += [(f"{prefix}.h", code.header), (f"{prefix}.c", code.source)]
    elif options.format == "python":
        files.append((f"{prefix}.py", python_source(law, identity)))
    else:
        doc = lookup_document(law, identity)
        files.append((f"{prefix}.json", json.dumps(doc, indent=2, allow_nan=False) + "\n"))
    files.append((report_file, report_text(run.report)))
    assert tuple(name for name, _ in files) == file_names(spec.name, options.format)
    return Exported(prefix, law, identity, tuple(files), law.operations())
