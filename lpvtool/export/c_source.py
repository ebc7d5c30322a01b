"""The C99 form of the exported law: a header and a source file, no allocation.

The functions evaluate the operations of :mod:`lpvtool.export.law` in its order.
Constants are written as hexadecimal floating literals (C99 §6.4.4.2), which are
exact: in ``double`` the source holds the very bits lpvtool used. In ``float`` they
are the doubles rounded to nearest float32, and every operation is float32.

Bit-exactness with lpvtool in ``double`` needs what the C standard leaves to the
platform: ``FLT_EVAL_METHOD == 0`` (SSE2 on x86-64, AArch64; not the x87 unit) and
no contraction of a*b + c into a fused multiply-add. The source asks for the latter
with ``#pragma STDC FP_CONTRACT OFF``; GCC ignores that pragma but contracts only
outside ISO mode or with ``-mfma``/``-march=native``: compile with ``-std=c99`` (or
``-ffp-contract=off``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from lpvtool.errors import UsageError
from lpvtool.export.identity import CertificateIdentity
from lpvtool.export.law import ScheduledLaw, Status

__all__ = ["CSource", "c_identifier", "c_source"]

Precision = Literal["double", "float"]


@dataclass(frozen=True)
class CSource:
    """The two files: ``header`` (``<prefix>.h``) and ``source`` (``<prefix>.c``)."""

    prefix: str
    header: str
    source: str


def c_identifier(name: str) -> str:
    """A C identifier from a spec name: letters, digits and _, not starting with a digit."""
    out = "".join(ch if (ch.isascii() and (ch.isalnum() or ch == "_")) else "_" for ch in name)
    if not out or out[0].isdigit():
        out = "lpv_" + out
    return out


def _literal(value: float, precision: Precision) -> str:
    """An exact C literal: the double itself, or the double rounded to nearest float."""
    if precision == "double":
        return float(value).hex()
    with np.errstate(over="ignore"):
        as_float = np.float32(value)
    if not np.isfinite(as_float):
        raise UsageError(
            f"--precision float: the constant {value!r} overflows float32 (|x| > 3.4e38); "
            "export in double precision"
        )
    return float(as_float).hex() + "f"


def _bound(value: float, precision: Precision) -> str:
    if np.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    return _literal(value, precision)


def _c_string(text: str) -> str:
    """A C string literal; non-ASCII characters as octal escapes of their UTF-8 bytes."""
    out = []
    for byte in text.encode("utf-8"):
        ch = chr(byte)
        if ch in '"\\':
            out.append("\\" + ch)
        elif 32 <= byte < 127:
            out.append(ch)
        else:
            out.append(f"\\{byte:03o}")
    return '"' + "".join(out) + '"'


def _comment(lines: list[str]) -> str:
    body = [line.replace("*/", "* /") for line in lines]
    return (
        "/* " + body[0] + "\n" + "".join(f" * {line}".rstrip() + "\n" for line in body[1:]) + " */"
    )


def _array(values: np.ndarray, precision: Precision) -> str:
    return "{" + ", ".join(_literal(float(v), precision) for v in np.ravel(values)) + "}"


def _law_lines(law: ScheduledLaw, prefix: str, precision: Precision) -> list[str]:
    ops = law.operations()
    lines = [
        "",
        "The law: u = -K(theta) x, K(theta) = sum_i alpha_i(theta) K_i (eqs. 8-10 of the paper),",
        "or the tracking law u = u_d - K(theta) (x - x_d) of Fig. 8 (eq. 34): _track.",
        f"with the {law.n_vertices} vertex gains in the order of eq. (8) (theta_1 varies fastest).",
        f"theta = ({', '.join(law.measured[0])}); x = ({', '.join(law.states)}); "
        f"u = ({', '.join(law.inputs)}).",
        f"Out of the box: policy {law.policy}: theta is clipped onto the box"
        + (
            f", and the functions return {prefix.upper()}_OUT_OF_BOX."
            if law.policy == "flag"
            else " (status OK)."
        ),
        "A NaN or infinite theta returns " + f"{prefix.upper()}_NOT_FINITE and writes nothing.",
        "Input saturation: "
        + (
            "u is clipped to the spec's input_bounds; the certificates assume no "
            "saturation, so they do not cover a clipped u."
            if law.saturate
            else "none (u is not clipped; the certificates assume no saturation)."
        ),
        f"Arithmetic: {precision}; " + "; ".join(ops.lines(prefix)) + ".",
    ]
    if law.scheduling is not None:
        lines.append(
            f"The gains are scheduled on ({', '.join(law.parameters)}), computed from theta "
            "clipped onto its box (spec scheduling: or --cover, Remark 2.1.1):"
        )
        lines += [
            f"  {name} = {text}"
            for name, text in zip(law.parameters, law.scheduling.texts, strict=True)
        ]
    if precision == "double":
        lines.append(
            "In double, with FLT_EVAL_METHOD == 0 and no fused multiply-add (gcc -std=c99), "
            "the results equal lpvtool's bit for bit."
        )
    else:
        lines.append(
            f"In float, |K_float - K| <= {law.float_error_factor():.6g} * 2^-24 * max_i |K_i| "
            "per entry (first-order error analysis: lpvtool.export.law)."
        )
    return lines


def c_source(
    law: ScheduledLaw, identity: CertificateIdentity, *, prefix: str, precision: Precision
) -> CSource:
    """The header and the source of the law, each opening with the certificate's identity.

    Raises
    ------
    UsageError
        A constant that overflows float32, or (``float``, scheduled on ξ = f(θ)) a divisor
        of f that comes within its rounding error of 0 on the box.
    """
    comment = _comment(identity.comment_lines() + _law_lines(law, prefix, precision))
    header = _header(law, identity, comment, prefix=prefix, precision=precision)
    source = _constants(law, identity, comment, prefix=prefix, precision=precision)
    return CSource(prefix, header, source + _functions(law, prefix=prefix, precision=precision))


def _header(
    law: ScheduledLaw,
    identity: CertificateIdentity,
    comment: str,
    *,
    prefix: str,
    precision: Precision,
) -> str:
    P = prefix.upper()
    q, N = len(law.parameters), law.n_vertices
    m, n = len(law.inputs), len(law.states)
    real = f"{prefix}_real"
    guard = f"{P}_H"
    clipped = ", clipped" if law.saturate else ""
    return f"""{comment}
#ifndef {guard}
#define {guard}

#include <stddef.h>

#define {P}_N_PARAMETERS {len(law.measured[0])}
#define {P}_N_COORDINATES {q}
#define {P}_N_VERTICES {N}
#define {P}_N_STATES {n}
#define {P}_N_INPUTS {m}
#define {P}_OK {Status.OK}
#define {P}_OUT_OF_BOX {Status.OUT_OF_BOX}
#define {P}_NOT_FINITE {Status.NOT_FINITE}
#define {P}_CERTIFIED {1 if identity.certified else 0}
#define {P}_SATURATES {1 if law.saturate else 0}

typedef {precision} {real};

extern const char {P}_VERDICT[];
extern const char {P}_SPEC_SHA256[];
extern const char {P}_OPTIONS[];
extern const char {P}_OPTIONS_SHA256[];
extern const char {P}_REPORT_SHA256[];
extern const char {P}_REPORT_UNTIMED_SHA256[];

/* alpha(theta) of eq. (8), at theta clipped onto the box. Returns a status code. */
int {prefix}_alpha(const {real} theta[{P}_N_PARAMETERS], {real} alpha[{P}_N_VERTICES]);

/* K(theta), row-major: K[r * {P}_N_STATES + c]. Returns a status code. */
int {prefix}_gain(const {real} theta[{P}_N_PARAMETERS], {real} K[{P}_N_INPUTS * {P}_N_STATES]);

/* u = -K(theta) x{", clipped to the input bounds" if law.saturate else ""}. Returns a status. */
int {prefix}_control(const {real} theta[{P}_N_PARAMETERS], const {real} x[{P}_N_STATES],
    {real} u[{P}_N_INPUTS]);

/* The tracking law of Fig. 8 (eq. 34): u = u_d - K(theta) (x - x_d){clipped}.
 * x_d is the desired state, u_d the input that holds it: 0 = A(theta) x_d + B(theta) u_d. */
int {prefix}_track(const {real} theta[{P}_N_PARAMETERS], const {real} x[{P}_N_STATES],
    const {real} x_d[{P}_N_STATES], const {real} u_d[{P}_N_INPUTS], {real} u[{P}_N_INPUTS]);

/* {prefix}_gain, {prefix}_control and {prefix}_track over count points stored one after
 * another. */
void {prefix}_gain_many(size_t count, const {real} *theta, {real} *K, int *status);
void {prefix}_control_many(size_t count, const {real} *theta, const {real} *x, {real} *u,
    int *status);
void {prefix}_track_many(size_t count, const {real} *theta, const {real} *x,
    const {real} *x_d, const {real} *u_d, {real} *u, int *status);

#endif
"""


def _constants(
    law: ScheduledLaw,
    identity: CertificateIdentity,
    comment: str,
    *,
    prefix: str,
    precision: Precision,
) -> str:
    P = prefix.upper()
    q, N = len(law.parameters), law.n_vertices
    m, n = len(law.inputs), len(law.states)
    real = f"{prefix}_real"
    gains = ",\n    ".join(_array(law.K[i], precision) for i in range(N))
    assert law.input_lower is not None and law.input_upper is not None
    saturation = ""
    if law.scheduling is not None:
        sch = law.scheduling
        saturation += (
            f"/* the box of theta ({', '.join(sch.parameters)}) */\n"
            f"static const {real} TH_LOWER[{len(sch.parameters)}] = "
            f"{_array(sch.lower, precision)};\n"
            f"static const {real} TH_UPPER[{len(sch.parameters)}] = "
            f"{_array(sch.upper, precision)};\n"
        )
    if law.saturate:
        lo = ", ".join(_bound(float(v), precision) for v in law.input_lower)
        hi = ", ".join(_bound(float(v), precision) for v in law.input_upper)
        saturation += (
            f"static const {real} U_LOWER[{m}] = {{{lo}}};\n"
            f"static const {real} U_UPPER[{m}] = {{{hi}}};\n"
        )
    return f"""{comment}
#include "{prefix}.h"

#include <math.h>

/* a*b + c must not become a fused multiply-add; GCC ignores the pragma (and warns),
 * and does not contract in ISO mode (-std=c99) */
#if !defined(__GNUC__) || defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

const char {P}_VERDICT[] = {_c_string(identity.verdict)};
const char {P}_SPEC_SHA256[] = {_c_string(identity.spec_sha256)};
const char {P}_OPTIONS[] = {_c_string(identity.options)};
const char {P}_OPTIONS_SHA256[] = {_c_string(identity.options_sha256)};
const char {P}_REPORT_SHA256[] = {_c_string(identity.report_sha256)};
const char {P}_REPORT_UNTIMED_SHA256[] = {_c_string(identity.report_untimed_sha256)};

static const {real} LOWER[{q}] = {_array(law.lower, precision)};
static const {real} UPPER[{q}] = {_array(law.upper, precision)};
/* w_j = upper_j - lower_j, rounded once, as lpvtool computes it */
static const {real} WIDTH[{q}] = {_array(law.width, precision)};
/* K_i, row-major, vertex i = 1..{N} in the order of eq. (8) */
static const {real} GAINS[{N}][{m * n}] = {{
    {gains}
}};
{saturation}
"""


def _coordinates_block(law: ScheduledLaw, *, prefix: str, precision: Precision) -> str:
    """θ checked and clipped (with its status), then s_j of the controller's coordinates."""
    P = prefix.upper()
    real = f"{prefix}_real"
    q, qm = len(law.parameters), len(law.measured[0])
    head = f"""    {real} s[{q}];
    int status = {P}_OK;
    size_t j, k, half;
    for (j = 0; j < {qm}; ++j) {{
        if (!isfinite(theta[j])) return {P}_NOT_FINITE;
    }}
"""
    if law.scheduling is None:
        return (
            head
            + f"""    for (j = 0; j < {q}; ++j) {{
        {real} t = theta[j];
        if (t < LOWER[j]) {{ t = LOWER[j]; status = {P}_OUT_OF_BOX; }}
        if (t > UPPER[j]) {{ t = UPPER[j]; status = {P}_OUT_OF_BOX; }}
        s[j] = (t - LOWER[j]) / WIDTH[j];
    }}
"""
        )
    xi = "".join(
        f"    xi[{k}] = {code.c};  /* {name} */\n"
        for k, (name, code) in enumerate(zip(law.parameters, law.scheduling.codes, strict=True))
    )
    return (
        head
        + f"""    {real} t[{qm}];
    {real} xi[{q}];
    for (j = 0; j < {qm}; ++j) {{
        t[j] = theta[j];
        if (t[j] < TH_LOWER[j]) {{ t[j] = TH_LOWER[j]; status = {P}_OUT_OF_BOX; }}
        if (t[j] > TH_UPPER[j]) {{ t[j] = TH_UPPER[j]; status = {P}_OUT_OF_BOX; }}
    }}
    /* the controller's coordinates xi = f(theta), then clipped onto their box */
{xi}    for (j = 0; j < {q}; ++j) {{
        {real} v = xi[j];
        if (v < LOWER[j]) v = LOWER[j];
        if (v > UPPER[j]) v = UPPER[j];
        s[j] = (v - LOWER[j]) / WIDTH[j];
    }}
"""
    )


def _functions(law: ScheduledLaw, *, prefix: str, precision: Precision) -> str:
    P = prefix.upper()
    q, N = len(law.parameters), law.n_vertices
    qm = len(law.measured[0])
    m, n = len(law.inputs), len(law.states)
    real = f"{prefix}_real"
    one = _literal(1.0, precision)
    flag = "status" if law.policy == "flag" else f"{P}_OK"
    clip_u = (
        """        if (v < U_LOWER[r]) v = U_LOWER[r];
        if (v > U_UPPER[r]) v = U_UPPER[r];
"""
        if law.saturate
        else ""
    )
    return f"""\
int {prefix}_alpha(const {real} theta[{P}_N_PARAMETERS], {real} alpha[{P}_N_VERTICES])
{{
{_coordinates_block(law, prefix=prefix, precision=precision)}\
    /* eq. (8) axis by axis: the weights over axes 1..j-1 times (1 - s_j), then times s_j */
    alpha[0] = {one};
    for (j = 0, half = 1; j < {q}; ++j, half *= 2) {{
        {real} sj = s[j];
        {real} rj = {one} - sj;
        for (k = 0; k < half; ++k) {{
            alpha[k + half] = alpha[k] * sj;
            alpha[k] = alpha[k] * rj;
        }}
    }}
    (void)status;
    return {flag};
}}

int {prefix}_gain(const {real} theta[{P}_N_PARAMETERS], {real} K[{P}_N_INPUTS * {P}_N_STATES])
{{
    {real} alpha[{N}];
    size_t e, i;
    int status = {prefix}_alpha(theta, alpha);
    if (status == {P}_NOT_FINITE) return status;
    for (e = 0; e < {m * n}; ++e) {{
        {real} acc = alpha[0] * GAINS[0][e];
        for (i = 1; i < {N}; ++i) acc = acc + alpha[i] * GAINS[i][e];
        K[e] = acc;
    }}
    return status;
}}

int {prefix}_control(const {real} theta[{P}_N_PARAMETERS], const {real} x[{P}_N_STATES],
    {real} u[{P}_N_INPUTS])
{{
    {real} K[{m * n}];
    size_t r, c;
    int status = {prefix}_gain(theta, K);
    if (status == {P}_NOT_FINITE) return status;
    for (r = 0; r < {m}; ++r) {{
        {real} acc = K[r * {n}] * x[0];
        {real} v;
        for (c = 1; c < {n}; ++c) acc = acc + K[r * {n} + c] * x[c];
        v = -acc;
{clip_u}        u[r] = v;
    }}
    return status;
}}

int {prefix}_track(const {real} theta[{P}_N_PARAMETERS], const {real} x[{P}_N_STATES],
    const {real} x_d[{P}_N_STATES], const {real} u_d[{P}_N_INPUTS], {real} u[{P}_N_INPUTS])
{{
    {real} K[{m * n}];
    {real} e[{n}];
    size_t r, c;
    int status = {prefix}_gain(theta, K);
    if (status == {P}_NOT_FINITE) return status;
    for (c = 0; c < {n}; ++c) e[c] = x[c] - x_d[c];
    for (r = 0; r < {m}; ++r) {{
        {real} acc = K[r * {n}] * e[0];
        {real} v;
        for (c = 1; c < {n}; ++c) acc = acc + K[r * {n} + c] * e[c];
        v = u_d[r] - acc;
{clip_u}        u[r] = v;
    }}
    return status;
}}

void {prefix}_gain_many(size_t count, const {real} *theta, {real} *K, int *status)
{{
    size_t p;
    for (p = 0; p < count; ++p)
        status[p] = {prefix}_gain(theta + p * {qm}, K + p * {m * n});
}}

void {prefix}_control_many(size_t count, const {real} *theta, const {real} *x, {real} *u,
    int *status)
{{
    size_t p;
    for (p = 0; p < count; ++p)
        status[p] = {prefix}_control(theta + p * {qm}, x + p * {n}, u + p * {m});
}}

void {prefix}_track_many(size_t count, const {real} *theta, const {real} *x,
    const {real} *x_d, const {real} *u_d, {real} *u, int *status)
{{
    size_t p;
    for (p = 0; p < count; ++p)
        status[p] = {prefix}_track(theta + p * {qm}, x + p * {n}, x_d + p * {n}, u_d + p * {m},
            u + p * {m});
}}
"""
