"""Spec texts that several test files need: one copy each, with what makes the plant special.

Imported as ``plants`` (like ``peers_cvxpy``); every name here is a string or a function
that returns one, so a test parses it with the file name it reports against.
"""

from __future__ import annotations

from collections.abc import Iterable

# a(θ) = −1 + 8θ(1−θ): −1 at both vertices, +1 at θ = 0.5. The vertex conditions alone
# would pass; the frozen closed loop at θ = 0.5 is unstable, so nothing may certify it.
NON_AFFINE_TRAP = """\
name: trap
parameters: {theta: [0, 1]}
states: [x]
inputs: [u]
model: {A: [["-1 + 8*theta*(1 - theta)"]], B: [[0]]}
design: {method: gains, gains: [[[0]], [[0]]]}
"""

# -- the choice of conditions: two parameters, A and B written per plant ----------------

_CONDITIONS_PLANT = """
name: c
parameters: {{a: [0, 1], b: [1, 2]}}
states: [x1, x2]
inputs: [u]
model:
  A: {A}
  B: {B}
design: {{method: gains, gains: {gains}}}
"""
DIFFERENT = "[[[1, 1]], [[2, 1]], [[1, 2]], [[2, 2]]]"  # K_i differ: K(θ) depends on θ
SAME = "[[[1, 1]], [[1, 1]], [[1, 1]], [[1, 1]]]"  # one K for every vertex
VERTEX = ('[[0, 1], ["-a", "-b"]]', "[[0], [1]]", DIFFERENT)  # B constant: vertex conditions
PAIRWISE = ('[[0, 1], ["-a*b", -1]]', '[[0], ["b"]]', DIFFERENT)  # multi-affine A, B(θ)
ALL_PAIRS = ('[[0, 1], ["-1/b", -1]]', '[[0], ["a/b"]]', DIFFERENT)  # rational in b
RATIONAL_SAME_K = ('[[0, 1], ["-1/b", -1]]', '[[0], ["a/b"]]', SAME)  # rational, K constant


def conditions_plant(A: str, B: str, gains: str) -> str:
    """The two-parameter plant (a ∈ [0, 1], b ∈ [1, 2]) with these A, B and vertex gains."""
    return _CONDITIONS_PLANT.format(A=A, B=B, gains=gains)


# -- exp(1) next to a name that numpy, math or sympy give a meaning -----------------------


def exp1_plant(name: str, role: str) -> str:
    """A one-state plant whose A holds exp(1) next to ``name``, used in one ``role``.

    ``role`` is ``"parameter"`` (A = −exp(1)·name), ``"constant"`` (A = −exp(1)·name·th)
    or ``"state"`` (A = −exp(1)·th, the state named ``name``); θ ∈ [1, 2], design LQR.
    """
    if role == "parameter":
        return f"""
name: r
parameters: {{{name}: [1, 2]}}
states: [x1]
inputs: [u]
model: {{A: [["-exp(1)*{name}"]], B: [[1]]}}
design: {{method: lqr}}
"""
    if role == "constant":
        return f"""
name: r
constants: {{{name}: 3}}
parameters: {{th: [1, 2]}}
states: [x1]
inputs: [u]
model: {{A: [["-exp(1)*{name}*th"]], B: [[1]]}}
design: {{method: lqr}}
"""
    return f"""
name: r
parameters: {{th: [1, 2]}}
states: [{name}]
inputs: [u]
model: {{A: [["-exp(1)*th"]], B: [[1]]}}
design: {{method: lqr}}
"""


# -- a constant (LTI) plant over a dummy parameter, for the discrete-time simulations ----


def _rows(matrix: object) -> str:
    """A matrix (rows of floats) as spec text, every float in full (repr round-trips)."""
    return (
        "[" + ", ".join("[" + ", ".join(repr(float(v)) for v in row) + "]" for row in matrix) + "]"
    )  # type: ignore[attr-defined]


def lti_plant(
    A: Iterable[Iterable[float]],
    B: Iterable[Iterable[float]],
    K: Iterable[Iterable[float]],
    simulations: str,
) -> str:
    """x1, x2 with constant A, B over p ∈ [0, 1]; both vertices hold the given gain K.

    Written with the floats in full, so that A_d = exp(A Ts) of a constant plant (a real
    discrete plant) reaches the model exactly as computed.
    """
    gains = f"[{_rows(K)}, {_rows(K)}]"
    return f"""
name: lti
parameters: {{p: [0, 1]}}
states: [x1, x2]
inputs: [u]
model: {{A: {_rows(A)}, B: {_rows(B)}}}
design: {{method: gains, gains: {gains}}}
simulations:
{simulations}
"""
