"""The integral-action system of eq. (35) (LPV control 3) as an LPV model, for the LMI tests.

z = [x_o; x],  ż = [[0, −I], [εI, A(θ)]] z + [[0], [B(θ)]] u + [[I], [0]] x_d.

The regulated output is y = [0 I] z as in eq. (35), weighted by C(θ) (so
z_out = [0, C(θ)] z + D(θ) u), and the disturbance enters as it does in the plant
(B_w,aug = [[0], [B_w(θ)]], D_w,aug = D_w).  The gains [K_o,i K_i] are the LQR
redesign at the vertices of :func:`lpvtool.simulate.augmented_model_vertices`, and
``check`` runs the same tests on this closed loop.
"""

from __future__ import annotations

import sympy

from .model import LPVModel

__all__ = ["augmented_model"]


def augmented_model(model: LPVModel, epsilon: float) -> LPVModel:
    """The model of eq. (35) with ε (exact as its decimal text)."""
    n = len(model.states)
    eps = sympy.Rational(repr(float(epsilon)))
    M = model.matrices
    zero_n = sympy.zeros(n, n)
    eye = sympy.eye(n)
    A = sympy.Matrix(sympy.BlockMatrix([[zero_n, -eye], [eps * eye, M["A"]]]))
    B = sympy.Matrix.vstack(sympy.zeros(n, M["B"].shape[1]), M["B"])
    C = sympy.Matrix.hstack(sympy.zeros(M["C"].shape[0], n), M["C"])
    Bw = sympy.Matrix.vstack(sympy.zeros(n, M["Bw"].shape[1]), M["Bw"])
    return LPVModel(
        name=f"{model.name} (augmented, eq. 35, ε = {epsilon:g})",
        polytope=model.polytope,
        symbols=model.symbols,
        matrices={
            "A": sympy.ImmutableMatrix(A),
            "B": sympy.ImmutableMatrix(B),
            "C": sympy.ImmutableMatrix(C),
            "D": sympy.ImmutableMatrix(M["D"]),
            "Bw": sympy.ImmutableMatrix(Bw),
            "Dw": sympy.ImmutableMatrix(M["Dw"]),
        },
        states=tuple(f"{s}_o" for s in model.states) + tuple(model.states),
        inputs=model.inputs,
        outputs=model.outputs,
        disturbances=model.disturbances,
    )
