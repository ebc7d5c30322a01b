"""The integral-action system of eq. (35) (LPV control 3) as an LPV model, for the LMI tests.

Continuous time, as in the paper:

    z = [x_o; x],  ż = [[0, −I], [εI, A(θ)]] z + [[0], [B(θ)]] u + [[I], [0]] x_d.

Discrete time (a declared discrete plant, or a ``discretize:``d one, x[k+1] = A x[k] + B u[k]
with sample time Ts): the integrator is the controller's own accumulator, run on the
processor at each sample, x_o[k+1] = x_o[k] + Ts·(x_d − x[k]) (the rectangle rule, exact for
the integrator as implemented: it is not an approximation of a continuous one), and the
ε-coupling of eq. (35) enters as its forward-Euler term εTs·x_o:

    z[k+1] = [[I, −Ts I], [εTs I, A(θ)]] z[k] + [[0], [B(θ)]] u[k] + [[Ts I], [0]] x_d.

So A_aug,d = I + Ts·A_aug,c + O(Ts²) when A = exp(A_c Ts) (the two agree as Ts → 0, which
is why dlqr on it approaches the continuous design), and a fixed point z* of the closed loop
has x = x_d whatever ε (the first block row is x_o = x_o + Ts(x_d − x)). The εTs term is a
definition, as εx_o is in continuous time: the loop certified is this one.

The regulated output is y = [0 I] z as in eq. (35), weighted by C(θ) (so
z_out = [0, C(θ)] z + D(θ) u), and the disturbance enters as it does in the plant
(B_w,aug = [[0], [B_w(θ)]], D_w,aug = D_w).  The gains [K_o,i K_i] are the LQR (or dlqr)
redesign at the vertices of this model (:func:`augmented_model_vertices`); ``check`` runs
the same tests on this closed loop and ``simulate`` integrates it. This module is the one
place where eq. (35) is built.

**A model with a remainder** (a zoh discretisation, :mod:`lpvtool.plant.remainder`) keeps it
on the plant blocks of the augmented matrices and zeros elsewhere: the integrator rows and
the coupling are exact (Ts is the float's exact binary value, as in the discretisation), so
the true augmented plant lies within that bound of this model for every θ in the box.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from lpvtool.design import DesignOptions, GainResult, VertexGains, lqr_gain
from lpvtool.errors import DesignError, SolverError
from lpvtool.numerics.arrays import readonly as _readonly
from lpvtool.numerics.exact import Exact, exact_number
from lpvtool.plant.model import LPVModel
from lpvtool.plant.remainder import ModelRemainder
from lpvtool.plant.time import require_domain
from lpvtool.spec.lazy import LazyMatrices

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

    Continuous: A_aug = [[0, −I], [εI, A]]; discrete (sample time Ts, the float's exact
    binary value): A_aug = [[I, −Ts I], [εTs I, A]] (see the module note). With the plant's
    exact reading (python-flint) the augmented one is built from it, and its sympy matrices
    only when first used; the remainder, when the model has one, is carried on the plant
    blocks, zeros elsewhere.
    """
    require_domain(
        model.domain,
        supported=("continuous", "discrete"),
        what="the integral-action model of eq. (35)",
    )
    n = len(model.states)
    eps = Fraction(repr(float(epsilon)))
    if model.domain.is_continuous:
        diagonal, step = Fraction(0), Fraction(1)
    else:
        assert model.domain.sample_time is not None
        diagonal, step = Fraction(1), Fraction(float(model.domain.sample_time))
    blocks = (diagonal, -step, eps * step)
    shapes = {name: model.shape(name) for name in model.matrices}
    m, p, nw = shapes["B"][1], shapes["C"][0], shapes["Bw"][1]
    aug_shapes = {"A": (2 * n, 2 * n), "B": (2 * n, m), "C": (p, 2 * n)}
    aug_shapes.update({"D": (p, m), "Bw": (2 * n, nw), "Dw": (p, nw)})
    return LPVModel(
        name=f"{model.name} (augmented, eq. 35, ε = {epsilon:g})",
        polytope=model.polytope,
        symbols=model.symbols,
        matrices=LazyMatrices(aug_shapes, lambda: _augmented_sympy(model, blocks)),
        states=tuple(f"{s}_o" for s in model.states) + tuple(model.states),
        inputs=model.inputs,
        outputs=model.outputs,
        disturbances=model.disturbances,
        declared=model.declared,
        domain=model.domain,
        exact=_augmented_exact(model, blocks),
        remainder=_augmented_remainder(model.remainder, n),
    )


def _augmented_sympy(
    model: LPVModel, blocks: tuple[Fraction, Fraction, Fraction]
) -> dict[str, object]:
    """Eq. (35)'s matrices from the plant's sympy matrices."""
    import sympy

    n = len(model.states)
    M = model.matrices
    eye = sympy.eye(n)
    top_left, top_right, coupling = (sympy.Rational(q.numerator, q.denominator) for q in blocks)
    A = sympy.Matrix(
        sympy.BlockMatrix([[top_left * eye, top_right * eye], [coupling * eye, M["A"]]])
    )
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


def _augmented_exact(
    model: LPVModel, blocks: tuple[Fraction, Fraction, Fraction]
) -> dict[str, tuple[Exact, ...]] | None:
    """The exact entries (row-major) of eq. (35)'s matrices, from the plant's exact reading."""
    if model.exact is None:
        return None
    params = model.parameter_names
    E = model.exact
    n, m = len(model.states), len(model.inputs)
    p, nw = len(model.outputs), len(model.disturbances)
    zero = exact_number(Fraction(0), params)
    diagonal, top_right, coupling = (exact_number(q, params) for q in blocks)

    def a_entry(r: int, c: int) -> Exact:
        if r < n and c < n:
            return diagonal if r == c else zero
        if r < n:
            return top_right if c - n == r else zero
        if c < n:
            return coupling if c == r - n else zero
        return E["A"][(r - n) * n + (c - n)]

    def below(name: str, width: int) -> tuple[Exact, ...]:  # [[0], [M]]
        return tuple(zero for _ in range(n * width)) + tuple(E[name])

    def right(name: str, rows: int) -> tuple[Exact, ...]:  # [0, M]
        return tuple(
            zero if c < n else E[name][r * n + (c - n)] for r in range(rows) for c in range(2 * n)
        )

    return {
        "A": tuple(a_entry(r, c) for r in range(2 * n) for c in range(2 * n)),
        "B": below("B", m),
        "C": right("C", p),
        "D": tuple(E["D"]),
        "Bw": below("Bw", nw),
        "Dw": tuple(E["Dw"]),
    }


def _augmented_remainder(remainder: ModelRemainder | None, n: int) -> ModelRemainder | None:
    """The plant's remainder on the plant blocks of eq. (35)'s matrices, zeros elsewhere."""
    if remainder is None:
        return None
    bounds: dict[str, np.ndarray] = {}
    for name, bound in remainder.bounds.items():
        b = np.asarray(bound, dtype=float)
        if name == "A":
            padded = np.zeros((2 * n, 2 * n))
            padded[n:, n:] = b
        elif name in ("B", "Bw"):
            padded = np.vstack([np.zeros((n, b.shape[1])), b])
        elif name == "C":
            padded = np.hstack([np.zeros((b.shape[0], n)), b])
        else:  # D, D_w: unchanged by the augmentation
            padded = b
        bounds[name] = padded
    return ModelRemainder(
        bounds=bounds,
        source=f"{remainder.source}; on the plant blocks of eq. (35), the integrator exact",
        details=remainder.details,
    )


@dataclass(frozen=True, eq=False)
class AugmentedVertices:
    """The ε-augmented vertex systems of eq. (35) and their LQR gains.

    z = [x_o; x], ż = A_aug,i z + B_aug,i u + B_ref x_d, with
    A_aug,i = [[0, −I], [εI, A_i]], B_aug,i = [[0], [B_i]], B_ref = [[I], [0]]; in discrete
    time z[k+1] = A_aug,i z[k] + B_aug,i u[k] + B_ref x_d with A_aug,i = [[I, −Ts I],
    [εTs I, A_i]] and B_ref = [[Ts I], [0]] (module note).

    Attributes
    ----------
    A, B
        Shapes (N, 2n, 2n) and (N, 2n, m).
    B_ref
        (2n, n), the x_d input of eq. (35).
    gains
        The LQR design (dlqr in discrete time) on (A_aug,i, B_aug,i) with Q = I_2n and the
        given R;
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

    In discrete time (the plant's domain) the design is dlqr on the discrete eq. (35) of
    the module note, with the same Q = I_2n and R.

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
        If the plant's domain is neither continuous nor discrete.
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
    domain = model.domain
    R_ = np.eye(m) if R is None else np.asarray(R, dtype=float)
    labels = model.polytope.labels
    results: list[GainResult] = []
    notes: list[str] = []
    relaxed = DesignOptions(hurwitz_rtol=rtol)
    for i in range(N):
        Q = np.eye(2 * n)
        try:
            g = lqr_gain(A_aug[i], B_aug[i], Q, R_, label=labels[i], domain=domain)
        except (DesignError, SolverError):  # the DARE checks ρ < 1 as a SolverError
            g = lqr_gain(A_aug[i], B_aug[i], Q, R_, label=labels[i], options=relaxed, domain=domain)
            if domain.is_continuous:
                slow = f"{max(p.real for p in g.poles_achieved):.3g}"
                kind = "Hurwitz with a margin of"
            else:
                rho = max(abs(p) for p in g.poles_achieved)
                slow = f"of modulus 1 − {1.0 - rho:.3g}"
                kind = "Schur stable with a margin of"
            notes.append(
                f"{labels[i]}: the augmented closed loop's slowest pole is {slow} "
                f"(an integrator direction that only ε stabilises); it is {kind} "
                f"{rtol:g}·‖A_cl‖, below the design default"
            )
        results.append(g)
    gains = VertexGains(method="lqr", gains=tuple(results), labels=labels, domain=domain)
    K_aug = gains.K
    step = 1.0 if domain.is_continuous else float(Fraction(float(domain.sample_time or 0)))
    B_ref = np.vstack([step * eye, zero])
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
