"""A scenario's disturbance signal w(t) (key ``w`` of a scenario, issue 23 §4).

``w`` gives one expression of ``t`` per disturbance channel of the spec (its
``disturbances`` names, default ``w1..``, as many as Bw has columns), in one of three forms:

* a mapping ``{w: "0.1*sin(100*t)"}``: a channel left out is 0;
* a list with one expression per channel, in the spec's order;
* one expression, when the spec has one channel.

Each expression is read as θ(t) is (:meth:`lpvtool.spec.scenarios._Reader.signals`): the
spec's own expression reader (the flint pass of :mod:`lpvtool.spec.signal_eval`, else the
safe ast reader of :mod:`lpvtool.spec.expr`), never ``eval``, with ``step`` and the
constants, checked finite on the loader's time grid. Every error is located (exit 2).
The result is a :class:`~lpvtool.spec.scenarios.ParameterSignals` over the channel names,
so ``simulate`` evaluates w(t) and finds its jumps as it does θ(t)'s.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from lpvtool.errors import SpecError
from lpvtool.spec.expr import did_you_mean
from lpvtool.spec.signal_eval import LazySequence

__all__ = ["read_disturbance"]


def _texts(reader: Any, value: object, path: str, names: tuple[str, ...]) -> list[tuple[Any, str]]:
    """(text, key path) per channel, from the mapping, list or single-expression form."""
    example = f'{{{names[0]}: "0.1*sin(100*t)"}}'
    if isinstance(value, Mapping):
        bad = [k for k in value if k not in names]
        if bad:
            raise reader.fail(
                f"unknown disturbance '{bad[0]}'{did_you_mean(str(bad[0]), names)} "
                f"(the spec's disturbances: {', '.join(names)})",
                f"{path}.{bad[0]}",
            )
        return [(value[n], f"{path}.{n}") if n in value else ("0", f"{path}.{n}") for n in names]
    if isinstance(value, list):
        if len(value) != len(names):
            raise reader.fail(
                f"expected {len(names)} expression{'s' if len(names) > 1 else ''} of t, "
                f"one per disturbance ({', '.join(names)}), found {len(value)}",
                path,
            )
        return [(v, f"{path}[{i}]") for i, v in enumerate(value)]
    if len(names) == 1 and not isinstance(value, bool) and isinstance(value, int | float | str):
        return [(value, path)]
    raise reader.fail(
        f"expected a mapping of each disturbance to an expression of t, e.g. {example}, "
        f"or a list of {len(names)} expressions, found {value!r}",
        path,
    )


def read_disturbance(
    reader: Any, value: object, path: str, t_final: float, names: tuple[str, ...]
) -> Any:
    """w(t) of a scenario (a ``ParameterSignals``), or None for no ``w``, null or 0 everywhere.

    ``reader`` is the scenario reader (:class:`lpvtool.spec.scenarios._Reader`): its
    ``signals`` reads each channel's text as a parameter signal would be read.

    Raises
    ------
    SpecError
        An unknown channel name, a wrong count, a text that is not an expression of t,
        or a w(t) that is not finite, each at its key path (line and column).
    """
    if value is None:
        return None
    if not names:
        raise reader.fail("the spec has no disturbance input (Bw has no column)", path)
    entries = _texts(reader, value, path, names)
    signals: list[Any] = []
    for name, (raw, where) in zip(names, entries, strict=True):
        if isinstance(raw, bool) or not isinstance(raw, int | float | str):
            raise reader.fail(f"expected a number or an expression of t, found {raw!r}", where)
        one = type(reader)(replace(reader.ctx, parameters=(name,)), reader.input_bounds)
        try:
            sig = one.signals({name: raw}, path, t_final)
        except SpecError as exc:  # the channel's own path ([i] for the list form)
            if exc.path != f"{path}.{name}" or where == exc.path:
                raise
            raise reader.fail(exc.message, where) from None
        signals.append(sig)
    texts = tuple(s.texts[0] for s in signals)
    if all(t.strip() in ("0", "0.0") for t in texts):
        return None
    # the flint pass's expressions are lazy: sympy's forms are built only when first used
    exact = [s.exact for s in signals]  # the flint pass's exact values, when every channel has them
    return type(signals[0])(  # ParameterSignals (scenarios imports this module)
        names,
        texts,
        LazySequence(len(names), lambda: tuple(s.expressions[0] for s in signals)),
        exact=tuple(e[0] for e in exact) if all(e is not None for e in exact) else None,
    )
