"""The Python form of the exported law: one module that needs only the standard library.

Python floats are IEEE doubles and the module performs the operations of
:mod:`lpvtool.export.law` in its order, so its results equal lpvtool's bit for bit.
Constants are written with ``repr``, which round-trips every double exactly.
"""

from __future__ import annotations

import numpy as np

from lpvtool.export.identity import CertificateIdentity
from lpvtool.export.law import ScheduledLaw, Status

__all__ = ["python_source"]


def _number(value: float) -> str:
    if np.isinf(value):
        return "math.inf" if value > 0 else "-math.inf"
    return repr(float(value))


def _tuple(values: np.ndarray) -> str:
    items = [_number(float(v)) for v in np.ravel(values)]
    return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"


def python_source(law: ScheduledLaw, identity: CertificateIdentity) -> str:
    """The module's text; its first line says whether a certificate covers it."""
    N = law.n_vertices
    names, theta_lower, theta_upper = law.measured
    schedule_note = ""
    if law.scheduling is not None:
        schedule_note = "".join(
            f"\n#   {name} = {text}"
            for name, text in zip(law.parameters, law.scheduling.texts, strict=True)
        )
    lines = identity.comment_lines()
    ops = law.operations()
    docstring = "\n".join(
        [
            *lines[1:],
            "",
            "u = -K(theta) x, K(theta) = sum_i alpha_i(theta) K_i (eqs. 8-10 of the paper), the",
            "vertex gains in the order of eq. (8). Each function returns (status, value):",
            "OK; OUT_OF_BOX (policy flag: theta was clipped onto the box, which no",
            "certificate covers outside it); NOT_FINITE (value None).",
            f"Out-of-box policy: {law.policy}. Input saturation: "
            + (
                "the spec's input_bounds (the certificates assume no saturation, so they "
                "do not cover a clipped u)."
                if law.saturate
                else "none."
            ),
            *(f"{line}." for line in ops.lines("module")),
        ]
    ).replace('"""', "'''")
    assert law.input_lower is not None and law.input_upper is not None
    gains = ",\n    ".join(_tuple(law.K[i]) for i in range(N))
    first = lines[0].replace('"""', "'''")
    return f'''"""{first}

{docstring}
"""

import math

CERTIFIED = {identity.certified!r}
VERDICT = {identity.verdict!r}
SPEC_SHA256 = {identity.spec_sha256!r}
OPTIONS = {identity.options!r}
OPTIONS_SHA256 = {identity.options_sha256!r}
REPORT_SHA256 = {identity.report_sha256!r}
REPORT_UNTIMED_SHA256 = {identity.report_untimed_sha256!r}

OK, OUT_OF_BOX, NOT_FINITE = {Status.OK}, {Status.OUT_OF_BOX}, {Status.NOT_FINITE}
POLICY = {law.policy!r}
SATURATES = {law.saturate!r}
PARAMETERS = {tuple(names)!r}  # theta, what the functions take
THETA_LOWER = {_tuple(theta_lower)}
THETA_UPPER = {_tuple(theta_upper)}
COORDINATES = {tuple(law.parameters)!r}  # what the gains are scheduled on{schedule_note}
STATES = {tuple(law.states)!r}
INPUTS = {tuple(law.inputs)!r}
LOWER = {_tuple(law.lower)}  # the box of COORDINATES
UPPER = {_tuple(law.upper)}
WIDTH = {_tuple(law.width)}  # upper - lower, rounded once, as lpvtool computes it
INPUT_LOWER = {_tuple(law.input_lower)}
INPUT_UPPER = {_tuple(law.input_upper)}
# K_i, row-major, vertex i = 1..{N} in the order of eq. (8)
GAINS = (
    {gains},
)

''' + _functions(law)


def _functions(law: ScheduledLaw) -> str:
    """alpha, gain and control: the operations of :mod:`lpvtool.export.law`, in order."""
    q, N = len(law.parameters), law.n_vertices
    m, n = len(law.inputs), len(law.states)
    qm = len(law.measured[0])
    clipped = ", clipped to the input bounds" if law.saturate else ""
    if law.scheduling is None:
        xi = "t"
    else:
        xi = "[" + ", ".join(code.python for code in law.scheduling.codes) + "]"
    return f'''def alpha(theta):
    """(status, alpha(theta) of eq. (8) at theta clipped onto the box)."""
    if len(theta) != {qm}:
        raise ValueError("expected {qm} values of " + ", ".join(PARAMETERS))
    if not all(math.isfinite(v) for v in theta):
        return NOT_FINITE, None
    status = OK
    t = []
    for j in range({qm}):
        v = float(theta[j])
        if v < THETA_LOWER[j]:
            v, status = THETA_LOWER[j], OUT_OF_BOX
        if v > THETA_UPPER[j]:
            v, status = THETA_UPPER[j], OUT_OF_BOX
        t.append(v)
    xi = {xi}
    s = []
    for j in range({q}):
        v = xi[j]
        if v < LOWER[j]:
            v = LOWER[j]
        if v > UPPER[j]:
            v = UPPER[j]
        s.append((v - LOWER[j]) / WIDTH[j])
    weights = [1.0]
    for sj in s:  # eq. (8) axis by axis: times (1 - s_j), then times s_j
        rj = 1.0 - sj
        weights = [w * rj for w in weights] + [w * sj for w in weights]
    return (status if POLICY == "flag" else OK), weights


def gain(theta):
    """(status, K(theta) as {m} rows of {n})."""
    status, a = alpha(theta)
    if a is None:
        return status, None
    flat = []
    for e in range({m * n}):
        acc = a[0] * GAINS[0][e]
        for i in range(1, {N}):
            acc = acc + a[i] * GAINS[i][e]
        flat.append(acc)
    return status, [flat[r * {n} : (r + 1) * {n}] for r in range({m})]


def control(theta, x):
    """(status, u = -K(theta) x{", clipped to the input bounds" if law.saturate else ""})."""
    if len(x) != {n}:
        raise ValueError("expected {n} values of " + ", ".join(STATES))
    status, K = gain(theta)
    if K is None:
        return status, None
    u = []
    for r in range({m}):
        acc = K[r][0] * x[0]
        for c in range(1, {n}):
            acc = acc + K[r][c] * x[c]
        v = -acc
        if SATURATES:
            if v < INPUT_LOWER[r]:
                v = INPUT_LOWER[r]
            if v > INPUT_UPPER[r]:
                v = INPUT_UPPER[r]
        u.append(v)
    return status, u


def track(theta, x, x_d, u_d):
    """(status, u = u_d - K(theta) (x - x_d){clipped}): the tracking law of Fig. 8 (eq. 34)."""
    if len(x) != {n} or len(x_d) != {n}:
        raise ValueError("expected {n} values of " + ", ".join(STATES) + " in x and x_d")
    if len(u_d) != {m}:
        raise ValueError("expected {m} values of " + ", ".join(INPUTS) + " in u_d")
    status, K = gain(theta)
    if K is None:
        return status, None
    e = [x[c] - x_d[c] for c in range({n})]
    u = []
    for r in range({m}):
        acc = K[r][0] * e[0]
        for c in range(1, {n}):
            acc = acc + K[r][c] * e[c]
        v = u_d[r] - acc
        if SATURATES:
            if v < INPUT_LOWER[r]:
                v = INPUT_LOWER[r]
            if v > INPUT_UPPER[r]:
                v = INPUT_UPPER[r]
        u.append(v)
    return status, u
'''
