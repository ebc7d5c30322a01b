"""The ``time`` key of a spec: ``{domain: continuous}`` or ``{domain: discrete, sample_time: Ts}``.

A discrete plant is x[k+1] = A(θ)x[k] + B(θ)u[k], z[k] = C(θ)x[k] + D(θ)u[k] (issue 20);
Ts is in seconds, finite and > 0, and may use the constants. The loader turns the key into
:attr:`lpvtool.spec.types.Spec.sample_time` (None: continuous), and
:func:`lpvtool.plant.model.build_model` into the model's time domain. The spec layer sits below
``plant``, so it keeps Ts as a number and not as a
:class:`~lpvtool.plant.time.TimeDomain`.

On a discrete plant the rate bound of a parameter is per step, ``rate_per_step``:
|θ[k+1] − θ[k]| ≤ r in the parameter's units per sample (:mod:`lpvtool.spec.rates`).

The hook for a ``discretize`` key (a continuous spec sampled by lpvtool): the loader reads
``time`` with the parameters (``_Reader.read_parameters``), so ``reader.sample_time`` is
known before ``design`` and any later section; a ``discretize`` reader refuses a spec whose
``sample_time`` is set (already discrete), and its own Ts makes the model discrete without
touching this key. Per-second rates of such a spec become r·Ts per step.
"""

from __future__ import annotations

import math
from typing import Any

from yaml.nodes import Node, ScalarNode

from lpvtool.spec.compose import describe

__all__ = ["TIME_DOMAINS", "TIME_KEYS", "read_time"]

#: The values of ``time.domain``.
TIME_DOMAINS: tuple[str, ...] = ("continuous", "discrete")
#: The keys of ``time``.
TIME_KEYS: tuple[str, ...] = ("domain", "sample_time")


def read_time(reader: Any, node: Node) -> float | None:
    """The sample time Ts of ``time`` in seconds, or None for a continuous-time plant.

    ``reader`` is the spec loader's reader (``mapping``, ``real``, ``error``); every
    error is located at the key it is about.
    """
    entries = reader.mapping(
        node, "time", TIME_KEYS, ("domain",), what="a mapping {domain: continuous | discrete}"
    )
    domain_node = entries["domain"]
    domain = str(domain_node.value) if isinstance(domain_node, ScalarNode) else None
    if domain not in TIME_DOMAINS or domain_node.tag != "tag:yaml.org,2002:str":
        found = f"'{domain}'" if isinstance(domain_node, ScalarNode) else describe(domain_node)
        raise reader.error(
            f"unknown time domain {found} (expected one of {', '.join(TIME_DOMAINS)})",
            "time.domain",
            domain_node,
        )
    ts_node = entries.get("sample_time")
    if domain == "continuous":
        if ts_node is not None:
            raise reader.error(
                "a continuous-time plant has no sample time; drop sample_time, or declare "
                "the plant discrete (time: {domain: discrete, sample_time: Ts})",
                "time.sample_time",
                ts_node,
            )
        return None
    if ts_node is None:
        raise reader.error(
            "a discrete-time plant needs its sample time: time: {domain: discrete, "
            "sample_time: Ts} with Ts > 0 in seconds",
            "time.sample_time",
            node,
        )
    Ts = reader.real(ts_node, "time.sample_time", "the sample time")
    if not (math.isfinite(Ts) and Ts > 0):
        raise reader.error(
            f"expected a sample time Ts > 0 in seconds, found {ts_node.value} (= {Ts:g})",
            "time.sample_time",
            ts_node,
        )
    return float(Ts)
