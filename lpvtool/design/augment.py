"""The integral-action system of eq. (35) (LPV control 3) as an LPV model, for the LMI tests.

z = [x_o; x],  ż = [[0, −I], [εI, A(θ)]] z + [[0], [B(θ)]] u + [[I], [0]] x_d.

The regulated output is y = [0 I] z as in eq. (35), weighted by C(θ) (so
z_out = [0, C(θ)] z + D(θ) u), and the disturbance enters as it does in the plant
(B_w,aug = [[0], [B_w(θ)]], D_w,aug = D_w).  The gains [K_o,i K_i] are the LQR
redesign at the vertices of this model (:func:`augmented_model_vertices`); ``check``
runs the same tests on this closed loop and ``simulate`` integrates it. This module is
the one place where eq. (35) is built.

Eq. (35) is a continuous-time construction (ẋ_o = x_d − x integrates the error): both
entry points refuse a discrete plant (:func:`lpvtool.plant.time.require_domain`), and
the augmented model carries the plant's domain.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING

import numpy as np

from lpvtool.design import DesignOptions, GainResult, VertexGains, lqr_gain
from lpvtool.errors import DesignError
from lpvtool.numerics.arrays import readonly as _readonly
from lpvtool.numerics.exact import exact_number
from lpvtool.plant.model import LPVModel
from lpvtool.plant.time import require_domain
from lpvtool.spec.lazy import LazyMatrices

if TYPE_CHECKING:
    from lpvtool.numerics.exact import Exact

__all__ = [
    "AugmentedOptions",
    "AugmentedVertices",
    "augmented_model",
    "augmented_model_vertices",
]


@dataclass(frozen=True)
class AugmentedOptions:
    """How the eq. (35) vertex design is relaxed.

    Attributes
    ----------
    hurwitz_rtol
        Hurwitz margin relative to ‖A_cl‖ accepted for a vertex whose LQR design fails
        the design default of 1e-10 (default 1e-14): the integrator modes that only ε
        stabilises sit near −ε/|λ(A_i)|, far inside 1e-10‖A_cl‖.
    """

    hurwitz_rtol: float = 1e-14

    def __post_init__(self) -> None:
        if not 0.0 < self.hurwitz_rtol < 1.0:
            raise ValueError(f"hurwitz_rtol: expected 0 < value < 1, found {self.hurwitz_rtol!r}")


def augmented_model(model: LPVModel, epsilon: float) -> LPVModel:
    """The model of eq. (35) with ε (exact as its decimal text), in the plant's time domain.

    With the plant's exact reading (python-flint), the augmented one is built from it and
    its sympy matrices only when first used; otherwise from the sympy matrices.
    """
    require_domain(
        model.domain, supported=("continuous",), what="the integral-action model of eq. (35)"
    )
    n = len(model.states)
    shapes = {name: model.shape(name) for name in model.matrices}
    m, p, nw = shapes["B"][1], shapes["C"][0], shapes["Bw"][1]
    aug_shapes = {"A": (2 * n, 2 * n), "B": (2 * n, m), "C": (p, 2 * n)}
    aug_shapes.update({"D": (p, m), "Bw": (2 * n, nw), "Dw": (p, nw)})
    exact = None if model.exact is None else _augmented_exact(model, epsilon)
    return LPVModel(
        name=f"{model.name} (augmented, eq. 35, ε = {epsilon:g})",
        polytope=model.polytope,
        symbols=model.symbols,
        matrices=LazyMatrices(aug_shapes, lambda: _augmented_sympy(model, epsilon)),
        states=tuple(f"{s}_o" for s in model.states) + tuple(model.states),
        inputs=model.inputs,
        outputs=model.outputs,
        disturbances=model.disturbances,
        declared=model.declared,
        domain=model.domain,
        exact=exact,
    )


def _augmented_sympy(model: LPVModel, epsilon: float) -> dict[str, object]:
    """Eq. (35)'s matrices from the plant's sympy matrices."""
    import sympy

    n = len(model.states)
    eps = sympy.Rational(repr(float(epsilon)))
    M = model.matrices
    zero_n = sympy.zeros(n, n)
    eye = sympy.eye(n)
    A = sympy.Matrix(sympy.BlockMatrix([[zero_n, -eye], [eps * eye, M["A"]]]))
    B = sympy.Matrix.vstack(sympy.zeros(n, M["B"].shape[1]), M["B"])
    C = sympy.Matrix.hstack(sympy.zeros(M["C"].shape[0], n), M["C"])
    Bw = sympy.Matrix.vstack(sympy.zeros(n, M["Bw"].shape[1]), M["Bw"])
    return {
        "A": sympy.ImmutableMatrix(A),
        "B": sympy.ImmutableMatrix(B),
        "C": sympy.ImmutableMatrix(C),
        "D": sympy.ImmutableMatrix(M["D"]),
        "Bw": sympy.ImmutableMatrix(Bw),
        "Dw": sympy.ImmutableMatrix(M["Dw"]),
    }


def _augmented_exact(model: LPVModel, epsilon: float) -> dict[str, tuple[Exact, ...]]:
    """Eq. (35)'s matrices (row-major) from the plant's exact reading."""
    assert model.exact is not None
    params = model.parameter_names
    zero, one = exact_number(Fraction(0), params), exact_number(Fraction(1), params)
    eps = exact_number(Fraction(repr(float(epsilon))), params)
    n = len(model.states)
    X = model.exact

    def rows(name: str) -> list[list[Exact]]:
        r, c = model.shape(name)
        return [list(X[name][i * c : (i + 1) * c]) for i in range(r)]

    top = [[zero] * n + [-one if j == i else zero for j in range(n)] for i in range(n)]
    low = [[eps if j == i else zero for j in range(n)] + row for i, row in enumerate(rows("A"))]
    m, nw = model.shape("B")[1], model.shape("Bw")[1]
    B = [[zero] * m for _ in range(n)] + rows("B")
    C = [[zero] * n + row for row in rows("C")]
    Bw = [[zero] * nw for _ in range(n)] + rows("Bw")
    out = {"A": top + low, "B": B, "C": C, "Bw": Bw, "D": rows("D"), "Dw": rows("Dw")}
    return {k: tuple(e for row in out[k] for e in row) for k in ("A", "B", "C", "D", "Bw", "Dw")}


@dataclass(frozen=True, eq=False)
class AugmentedVertices:
    """The ε-augmented vertex systems of eq. (35) and their LQR gains.

    z = [x_o; x], ż = A_aug,i z + B_aug,i u + B_ref x_d, with
    A_aug,i = [[0, −I], [εI, A_i]], B_aug,i = [[0], [B_i]], B_ref = [[I], [0]].

    Attributes
    ----------
    A, B
        Shapes (N, 2n, 2n) and (N, 2n, m).
    B_ref
        (2n, n), the x_d input of eq. (35).
    gains
        The LQR design on (A_aug,i, B_aug,i) with Q = I_2n and the given R;
        ``gains.K`` is (N, m, 2n) = [K_o,i K_i].
    K_o, K
        The integral and state parts, each (N, m, n).
    epsilon
        ε.
    notes
        What the design had to relax (see :func:`augmented_model_vertices`).
    """

    A: np.ndarray
    B: np.ndarray
    B_ref: np.ndarray
    gains: VertexGains
    K_o: np.ndarray
    K: np.ndarray
    epsilon: float
    notes: tuple[str, ...] = ()


def augmented_model_vertices(
    model: LPVModel,
    epsilon: float,
    *,
    R: np.ndarray | None = None,
    options: AugmentedOptions | None = None,
) -> AugmentedVertices:
    """Build eq. (35) at every vertex and redesign the LQR gains on it (LPV control 3).

    Parameters
    ----------
    model
        The LPV model.
    epsilon
        ε > 0 of eq. (35).
    R
        Input weight (m×m); default I. The state weight is Q = I_2n as in the paper.
    options
        The relaxed Hurwitz margin (default :class:`AugmentedOptions`).

    Returns
    -------
    AugmentedVertices
        The augmented matrices, the gains [K_o,i K_i] and notes.

    Raises
    ------
    DesignError
        If a vertex cannot be designed even with the relaxed Hurwitz margin.
    UnsupportedDomain
        If the plant is not continuous-time (eq. 35 and the CARE are).
    """
    if not epsilon > 0:
        raise DesignError(f"augmented design: expected ε > 0, found {epsilon!r}")
    options = options if options is not None else AugmentedOptions()
    rtol = options.hurwitz_rtol
    augmented = augmented_model(model, epsilon)
    A_aug = augmented.at_vertices("A")
    B_aug = augmented.at_vertices("B")
    N, n2, m = B_aug.shape
    n = n2 // 2
    zero, eye = np.zeros((n, n)), np.eye(n)
    R_ = np.eye(m) if R is None else np.asarray(R, dtype=float)
    labels = model.polytope.labels
    results: list[GainResult] = []
    notes: list[str] = []
    relaxed = DesignOptions(hurwitz_rtol=rtol)
    for i in range(N):
        try:
            g = lqr_gain(A_aug[i], B_aug[i], np.eye(2 * n), R_, label=labels[i])
        except DesignError:
            g = lqr_gain(A_aug[i], B_aug[i], np.eye(2 * n), R_, label=labels[i], options=relaxed)
            slow = max(p.real for p in g.poles_achieved)
            notes.append(
                f"{labels[i]}: the augmented closed loop's slowest pole is {slow:.3g} "
                f"(an integrator direction that only ε stabilises); it is Hurwitz with a "
                f"margin of {rtol:g}·‖A_cl‖, below the design default"
            )
        results.append(g)
    gains = VertexGains(method="lqr", gains=tuple(results), labels=labels, domain=model.domain)
    K_aug = gains.K
    B_ref = np.vstack([eye, zero])
    return AugmentedVertices(
        A=_readonly(A_aug),
        B=_readonly(B_aug),
        B_ref=_readonly(B_ref),
        gains=gains,
        K_o=_readonly(K_aug[:, :, :n]),
        K=_readonly(K_aug[:, :, n:]),
        epsilon=float(epsilon),
        notes=tuple(notes),
    )
