"""The JSON lookup form of the exported law, for other runtimes, and its JSON Schema.

The document holds the box, the vertex gains in eq. (8) order, the out-of-box
policy, the input bounds, the evaluation order of :mod:`lpvtool.export.law` in
words, and the certificate's identity. Numbers are written by ``json`` with
``repr``, so every double round-trips exactly: :func:`law_from_lookup` rebuilds the
very :class:`~lpvtool.export.law.ScheduledLaw`, hence the same K(θ) bit for bit.
The schema is the shipped file ``lookup.schema.json`` beside this module.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from lpvtool.errors import UsageError
from lpvtool.export.identity import CertificateIdentity
from lpvtool.export.law import ScheduledLaw, Status
from lpvtool.export.schedule import Scheduling

__all__ = ["LOOKUP_FORMAT", "law_from_lookup", "lookup_document", "lookup_schema"]

LOOKUP_FORMAT = "lpvtool-scheduled-controller"
_SCHEMA_FILE = Path(__file__).with_name("lookup.schema.json")

EVALUATION = (
    "1. For each parameter j: if theta_j is NaN or infinite, return status not_finite and "
    "no value. Clip theta_j onto [min_j, max_j] (with policy flag, a clipped theta returns "
    "status out_of_box); s_j = (theta_j - min_j) / width_j. With scheduling, theta is "
    "clipped onto scheduling.parameters' box instead, the coordinates xi_j are computed "
    "from it by scheduling.coordinates[j].python (t[k] is the clipped theta_k; the same "
    "operations in the same order as .c), clipped onto [min_j, max_j] of parameters, and "
    "s_j = (xi_j - min_j) / width_j.",
    "2. alpha of eq. (8): start from the list [1]; for j = 1..q replace it by its entries "
    "times (1 - s_j) followed by its entries times s_j. Vertex i (1-based) then has "
    "alpha_i = product over j of (s_j if bit j-1 of i-1 is set, else 1 - s_j).",
    "3. K(theta)[r][c] = alpha_1 K_1[r][c] + alpha_2 K_2[r][c] + ... + alpha_N K_N[r][c], "
    "added left to right.",
    "4. u_r = -(K[r][1] x_1 + ... + K[r][n] x_n), added left to right; with saturation, "
    "u_r = max(u_r, lower_r), then min(u_r, upper_r) (null: no bound on that side).",
    "5. The tracking law of Fig. 8 (eq. 34), u = u_d - K(theta)(x - x_d), with x_d and u_d "
    "given (0 = A(theta) x_d + B(theta) u_d): e_c = x_c - x_d_c, then u_r = u_d_r - "
    "(K[r][1] e_1 + ... + K[r][n] e_n), added left to right, then saturated as in 4.",
)


@cache
def lookup_schema() -> dict[str, Any]:
    """The JSON Schema of the lookup form (the shipped ``lookup.schema.json``)."""
    return dict(json.loads(_SCHEMA_FILE.read_text(encoding="utf-8")))


def _bounds(values: np.ndarray) -> list[float | None]:
    return [float(v) if np.isfinite(v) else None for v in values]


def _scheduling_part(law: ScheduledLaw) -> dict[str, Any] | None:
    sch = law.scheduling
    if sch is None:
        return None
    return {
        "parameters": [
            {"name": n, "min": float(lo), "max": float(hi)}
            for n, lo, hi in zip(sch.parameters, sch.lower, sch.upper, strict=True)
        ],
        "coordinates": [
            {"name": n, "expression": text, "python": code.python, "c": code.c}
            for n, text, code in zip(sch.coordinates, sch.texts, sch.codes, strict=True)
        ],
    }


def _scheduling_from(part: Mapping[str, Any] | None) -> Scheduling | None:
    """The scheduling of a lookup document, its expressions read by lpvtool's safe parsers.

    On python-flint first (:func:`lpvtool.spec.exact_expr.parse_exact`, no sympy); when
    that tree does not give the written code (a document written from sympy's form of
    a sum of fractions), by sympy's reading (:func:`lpvtool.spec.expr.parse_expression`).
    Neither evaluates the text.
    """
    if part is None:
        return None
    names = [p["name"] for p in part["parameters"]]
    texts = [c["expression"] for c in part["coordinates"]]
    written = [c["python"] for c in part["coordinates"]]

    def build(expressions: tuple[Any, ...]) -> Scheduling:
        return Scheduling(
            parameters=tuple(names),
            lower=np.array([p["min"] for p in part["parameters"]], dtype=float),
            upper=np.array([p["max"] for p in part["parameters"]], dtype=float),
            coordinates=tuple(c["name"] for c in part["coordinates"]),
            expressions=expressions,
        )

    from lpvtool.spec.exact_expr import ExactNames, parse_exact
    from lpvtool.spec.expr import ExpressionError

    try:
        exact = ExactNames(tuple(names))
        scheduling = build(tuple(parse_exact(t, exact) for t in texts))
        if [code.python for code in scheduling.codes] == written:
            return scheduling
    except (UsageError, ExpressionError):
        pass
    import sympy

    from lpvtool.spec.expr import parse_expression

    symbols = {n: sympy.Symbol(n, real=True) for n in names}
    scheduling = build(tuple(parse_expression(t, symbols) for t in texts))
    if [code.python for code in scheduling.codes] != written:
        raise UsageError("the scheduling expressions do not give the written code")
    return scheduling


def lookup_document(law: ScheduledLaw, identity: CertificateIdentity) -> dict[str, Any]:
    """The lookup form; its first key, ``notice``, says whether a certificate covers it."""
    assert law.input_lower is not None and law.input_upper is not None
    ops = law.operations()
    return {
        "notice": identity.first_line(),
        "format": LOOKUP_FORMAT,
        "format_version": 1,
        "certificate": {**identity.as_dict(), "comment": identity.comment_lines()},
        "law": "u = -K(theta) x, K(theta) = sum_i alpha_i(theta) K_i (eqs. 8-10)",
        "evaluation": list(EVALUATION),
        "parameters": [
            {"name": name, "min": float(lo), "max": float(hi), "width": float(w)}
            for name, lo, hi, w in zip(law.parameters, law.lower, law.upper, law.width, strict=True)
        ],
        "states": list(law.states),
        "inputs": list(law.inputs),
        "vertex_order": "eq. (8): theta_1 varies fastest; vertex 1 is the all-lower corner",
        "vertices": [
            {
                "index": i + 1,
                "theta": {
                    name: float(law.upper[j] if (i >> j) & 1 else law.lower[j])
                    for j, name in enumerate(law.parameters)
                },
                "K": law.K[i].tolist(),
            }
            for i in range(law.n_vertices)
        ],
        "out_of_box": {
            "policy": law.policy,
            "status_codes": {
                "ok": Status.OK,
                "out_of_box": Status.OUT_OF_BOX,
                "not_finite": Status.NOT_FINITE,
            },
        },
        "saturation": (
            {"lower": _bounds(law.input_lower), "upper": _bounds(law.input_upper)}
            if law.saturate
            else None
        ),
        "scheduling": _scheduling_part(law),
        "operations": {
            "gain_flops": ops.gain_flops,
            "gain_comparisons": ops.gain_comparisons,
            "control_flops": ops.control_flops,
            "control_comparisons": ops.control_comparisons,
            "track_flops": ops.track_flops,
        },
    }


def law_from_lookup(doc: Mapping[str, Any]) -> ScheduledLaw:
    """The law a lookup document describes (the inverse of :func:`lookup_document`).

    Raises
    ------
    UsageError
        If the document is not of this format, or its widths are not max − min as
        lpvtool rounds them (the evaluation would then differ).
    """
    if doc.get("format") != LOOKUP_FORMAT or doc.get("format_version") != 1:
        raise UsageError(
            f"expected a {LOOKUP_FORMAT} document of format_version 1, found "
            f"{doc.get('format')!r} version {doc.get('format_version')!r}"
        )
    params = doc["parameters"]
    lower = np.array([p["min"] for p in params], dtype=float)
    upper = np.array([p["max"] for p in params], dtype=float)
    width = np.array([p["width"] for p in params], dtype=float)
    if not np.array_equal(width, upper - lower):
        raise UsageError("the widths are not max − min rounded once to double")
    sat = doc.get("saturation")
    inf = float("inf")
    return ScheduledLaw(
        parameters=tuple(p["name"] for p in params),
        states=tuple(doc["states"]),
        inputs=tuple(doc["inputs"]),
        lower=lower,
        upper=upper,
        K=np.array([v["K"] for v in doc["vertices"]], dtype=float),
        policy=doc["out_of_box"]["policy"],
        saturate=sat is not None,
        input_lower=None
        if sat is None
        else np.array([-inf if v is None else v for v in sat["lower"]]),
        input_upper=None
        if sat is None
        else np.array([inf if v is None else v for v in sat["upper"]]),
        scheduling=_scheduling_from(doc.get("scheduling")),
    )
