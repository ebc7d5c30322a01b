"""The ``scheduling:`` section read on python-flint (the loader's exact pass), no sympy.

The same checks and messages as :meth:`lpvtool.spec.sections.SectionReader.read_scheduling`
(each value an expression of the parameters and constants, read by
:func:`lpvtool.spec.exact_expr.parse_exact` through the loader's own ``expression``;
a variable that depends on no parameter is an error at its key path). The values are
:class:`~lpvtool.numerics.exact.Exact`; the covering rewrites the plant with them
(:func:`lpvtool.plant.exact_cover.exact_schedule_model`). The spec's sympy view of the
section is built, when first asked for, by the loader's sympy pass of the same text.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from lpvtool.numerics.exact import Exact

__all__ = ["read_scheduling_exact"]


def read_scheduling_exact(reader: Any, node: Any) -> dict[str, Exact]:
    """Name → exact expression in θ, from the loader ``reader`` in its exact pass."""
    entries = reader.any_mapping(node, "scheduling", what="a mapping name → expression")
    names = {**reader.constants, **reader.symbols}
    out: dict[str, Exact] = {}
    for key, (key_node, value) in entries.items():
        path = f"scheduling.{key}"
        reader.declare(key, key_node, path, "scheduling variable")
        expr = reader.expression(
            value, path, names, context="a scheduling variable is an expression of parameters"
        )
        if not expr.free_parameters():
            from lpvtool.numerics.exact import sympy_sum_text, sympy_text

            shown = sympy_text(expr) or sympy_sum_text(expr) or str(expr)  # as sympy prints it
            raise reader.error(
                f"scheduling variable '{key}' = {shown} does not depend on any parameter",
                path,
                value,
            )
        out[key] = expr
    return out
