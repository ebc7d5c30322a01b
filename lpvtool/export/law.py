"""The exported control law, K(θ) = Σ α_i(θ) K_i and u = −K(θ)x (eqs. 8–10), in one fixed order.

Every generated file (C, Python, the JSON lookup form) evaluates exactly the
operations written here, in this order, so that in double precision they give the
same bits as :meth:`ScheduledLaw.gain`:

1. θ_j is clipped to [θ_j_lower, θ̄_j] (policy ``clip``; ``flag`` clips too and
   reports that it did), then s_j = (θ_j − θ_j_lower) / w_j with w_j = θ̄_j − θ_j_lower
   rounded once to double, as :func:`lpvtool.plant.polytope.alpha_from_theta` does;
2. α of eq. (8) is built axis by axis, j = 1, …, q: the weights over the first j
   axes are those over the first j − 1 times (1 − s_j), then times s_j, starting
   from 1 — the arithmetic of :func:`~lpvtool.plant.polytope.alpha_from_theta`, so
   α is bit-identical to lpvtool's own;
3. K(θ) entry by entry: α_1 K_1 + α_2 K_2 + … + α_N K_N, added left to right;
4. u_r = −(K_r1 x_1 + … + K_rn x_n), added left to right, then clipped to the
   declared input bounds when saturation is asked for;
5. the tracking law of ``tracking2`` (Fig. 8, eq. 34), u = u_d − K(θ)(x − x_d): first
   e_c = x_c − x_d,c, then u_r = u_d,r − (K_r1 e_1 + … + K_rn e_n), added left to right,
   then clipped. The caller passes x_d and u_d (u_d(θ) solves 0 = A(θ) x_d + B(θ) u_d;
   ``check``'s test under actuator limits certifies the region around x_d).

lpvtool's analysis and simulation form Σ α_i K_i with a BLAS call
(:meth:`lpvtool.plant.polytope.Polytope.interpolate`), whose summation order is the
library's. Both sums are within γ_N Σ α_i |K_i| of the exact value (γ_N = N u /
(1 − N u), u = 2⁻⁵³: Higham, *Accuracy and Stability of Numerical Algorithms*,
§4.2, for any order, with or without fused multiply-add), hence within
:func:`blas_difference_bound` of each other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from lpvtool.errors import ModelError
from lpvtool.export.schedule import Scheduling
from lpvtool.numerics.arrays import readonly
from lpvtool.plant.polytope import alpha_from_theta

__all__ = [
    "DOUBLE_UNIT",
    "FLOAT_UNIT",
    "OperationCount",
    "OutOfBoxPolicy",
    "ScheduledLaw",
    "Status",
    "blas_difference_bound",
]

OutOfBoxPolicy = Literal["clip", "flag"]

#: Unit roundoff of float64 and float32.
DOUBLE_UNIT = 2.0**-53
FLOAT_UNIT = 2.0**-24


class Status:
    """The status codes every generated function returns (the same numbers in every format)."""

    OK = 0
    #: Policy ``flag`` only: some θ_j lay outside the box; the outputs are those at θ
    #: clipped onto the box, which no certificate covers outside it.
    OUT_OF_BOX = 1
    #: Some θ_j is NaN or infinite: nothing was written.
    NOT_FINITE = 2


@dataclass(frozen=True)
class OperationCount:
    """Floating-point operations per call (+, −, ×, ÷, negation) and comparisons."""

    gain_flops: int
    gain_comparisons: int
    control_flops: int
    control_comparisons: int
    #: The tracking law u = u_d − K(θ)(x − x_d): n subtractions more than the control.
    track_flops: int = 0

    def lines(self, prefix: str) -> list[str]:
        """One line per function, for the CLI and the generated comments."""
        return [
            f"{prefix}_gain: {self.gain_flops} floating-point operations and "
            f"{self.gain_comparisons} comparisons per call",
            f"{prefix}_control: {self.control_flops} floating-point operations and "
            f"{self.control_comparisons} comparisons per call",
            f"{prefix}_track: {self.track_flops} floating-point operations and "
            f"{self.control_comparisons} comparisons per call",
        ]


@dataclass(frozen=True, eq=False)
class ScheduledLaw:
    """The box, the vertex gains in eq. (8) order, the out-of-box policy and input bounds.

    ``parameters``, ``lower`` and ``upper`` are the box of the controller's coordinates:
    θ itself, or ξ = f(θ) when ``scheduling`` is given (θ is then clipped onto
    ``scheduling``'s box, ξ computed from it, and clipped onto this box, as ``simulate``
    does). ``K`` has shape (N, m, n) with N = 2^q; ``input_lower``/``input_upper``
    (shape (m,), −inf/+inf for an open side) are applied only when ``saturate`` is true.
    """

    parameters: tuple[str, ...]
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    K: np.ndarray
    policy: OutOfBoxPolicy = "clip"
    saturate: bool = False
    input_lower: np.ndarray | None = None
    input_upper: np.ndarray | None = None
    scheduling: Scheduling | None = None

    def __post_init__(self) -> None:
        lower = readonly(np.asarray(self.lower, dtype=float).ravel())
        upper = readonly(np.asarray(self.upper, dtype=float).ravel())
        K = readonly(np.asarray(self.K, dtype=float))
        q, n, m = len(self.parameters), len(self.states), len(self.inputs)
        if lower.shape != (q,) or upper.shape != (q,) or not np.all(lower < upper):
            raise ModelError(
                f"ScheduledLaw: expected {q} bounds with min < max for {self.parameters}, "
                f"found {lower.tolist()} and {upper.tolist()}"
            )
        if K.shape != (2**q, m, n) or not np.all(np.isfinite(K)):
            raise ModelError(
                f"ScheduledLaw: expected {2**q} finite gains of shape ({m}, {n}) "
                f"(2^q vertices, m inputs, n states), found shape {K.shape}"
            )
        if self.policy not in ("clip", "flag"):
            raise ModelError(f"ScheduledLaw: expected policy clip or flag, found {self.policy}")
        lo = np.full(m, -np.inf) if self.input_lower is None else self.input_lower
        hi = np.full(m, np.inf) if self.input_upper is None else self.input_upper
        lo = readonly(np.asarray(lo, dtype=float).ravel())
        hi = readonly(np.asarray(hi, dtype=float).ravel())
        if lo.shape != (m,) or hi.shape != (m,) or not np.all(lo < hi):
            raise ModelError(
                f"ScheduledLaw: expected {m} input bounds with min < max, found "
                f"{lo.tolist()} and {hi.tolist()}"
            )
        if self.scheduling is not None and self.scheduling.coordinates != self.parameters:
            raise ModelError(
                f"ScheduledLaw: the scheduling computes {self.scheduling.coordinates}, but "
                f"the gains are scheduled on {self.parameters}"
            )
        for name, value in (("lower", lower), ("upper", upper), ("K", K)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "input_lower", lo)
        object.__setattr__(self, "input_upper", hi)

    @property
    def width(self) -> np.ndarray:
        """w_j = θ̄_j − θ_j_lower, rounded once to double (eq. 8's Γ is their product)."""
        return self.upper - self.lower

    @property
    def n_vertices(self) -> int:
        """N = 2^q."""
        return int(self.K.shape[0])

    @property
    def measured(self) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
        """The names and box of what the functions take: θ (the scheduling's, if any)."""
        if self.scheduling is None:
            return self.parameters, self.lower, self.upper
        return self.scheduling.parameters, self.scheduling.lower, self.scheduling.upper

    def status(self, theta: np.ndarray) -> np.ndarray:
        """The status code of each θ (shape (M,)), as the generated functions return it."""
        _, lower, upper = self.measured
        th = np.atleast_2d(np.asarray(theta, dtype=float))
        code = np.zeros(th.shape[0], dtype=int)
        if self.policy == "flag":
            outside = np.any((th < lower) | (th > upper), axis=1)
            code[outside] = Status.OUT_OF_BOX
        code[~np.all(np.isfinite(th), axis=1)] = Status.NOT_FINITE
        return code

    def coordinates(self, theta: np.ndarray) -> np.ndarray:
        """The controller's coordinates at θ clipped onto its box: θ, or ξ = f(θ)."""
        _, lower, upper = self.measured
        th = np.clip(np.atleast_2d(np.asarray(theta, dtype=float)), lower, upper)
        return th if self.scheduling is None else self.scheduling.evaluate(th)

    def alpha(self, theta: np.ndarray) -> np.ndarray:
        """α of eq. (8) at the coordinates clipped onto the box, shape (M, N); θ finite."""
        clipped = np.clip(self.coordinates(theta), self.lower, self.upper)
        return np.asarray(alpha_from_theta(clipped, self.lower, self.upper, names=self.parameters))

    def gain(self, theta: np.ndarray) -> np.ndarray:
        """K(θ) = Σ α_i K_i, added left to right, at θ clipped onto the box: (M, m, n)."""
        alpha = self.alpha(theta)
        K = alpha[:, 0, None, None] * self.K[0]
        for i in range(1, self.n_vertices):
            K = K + alpha[:, i, None, None] * self.K[i]
        return K

    def control(self, theta: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The control u = −K(θ)x, added left to right, then saturated when asked: (M, m)."""
        K = self.gain(theta)
        xs = np.atleast_2d(np.asarray(x, dtype=float))
        acc = K[:, :, 0] * xs[:, None, 0]
        for c in range(1, K.shape[2]):
            acc = acc + K[:, :, c] * xs[:, None, c]
        u = -acc
        if self.saturate:
            assert self.input_lower is not None and self.input_upper is not None
            u = np.where(u < self.input_lower, self.input_lower, u)
            u = np.where(u > self.input_upper, self.input_upper, u)
        return u

    def track(
        self, theta: np.ndarray, x: np.ndarray, x_d: np.ndarray, u_d: np.ndarray
    ) -> np.ndarray:
        """The tracking law u = u_d − K(θ)(x − x_d) (step 5 of the module's order): (M, m)."""
        K = self.gain(theta)
        e = np.atleast_2d(np.asarray(x, dtype=float)) - np.atleast_2d(np.asarray(x_d, dtype=float))
        acc = K[:, :, 0] * e[:, None, 0]
        for c in range(1, K.shape[2]):
            acc = acc + K[:, :, c] * e[:, None, c]
        u = np.atleast_2d(np.asarray(u_d, dtype=float)) - acc
        if self.saturate:
            assert self.input_lower is not None and self.input_upper is not None
            u = np.where(u < self.input_lower, self.input_lower, u)
            u = np.where(u > self.input_upper, self.input_upper, u)
        return u

    def operations(self) -> OperationCount:
        """Operations per call of the generated gain and control functions.

        K(θ): ξ = f(θ) when scheduled (the operations of its expressions); per axis
        a subtraction, a division and 1 − s_j (3q); α: 2(N − 1)
        products; K: mn (N products and N − 1 sums). u: mn products, m(n − 1) sums and
        m negations on top; the tracking law n subtractions more (x − x_d; u_d − acc
        replaces the negation). Comparisons: two per axis for the box (and per θ_j when
        scheduled), two per input for saturation.
        """
        q, N = len(self.parameters), self.n_vertices
        m, n = len(self.inputs), len(self.states)
        gain = 3 * q + 2 * (N - 1) + m * n * (2 * N - 1)
        if self.scheduling is not None:
            gain += sum(code.flops for code in self.scheduling.codes)
        control = gain + m * n + m * (n - 1) + m
        compare = 2 * q + (2 * len(self.measured[0]) if self.scheduling is not None else 0)
        return OperationCount(
            gain, compare, control, compare + (2 * m if self.saturate else 0), control + n
        )

    def float_error_factor(self) -> float:
        """The c of |K_float(θ) − K(θ)| ≤ c · u · max_i |K_i| per entry, u = 2⁻²⁴, θ float32.

        K_float is the ``--precision float`` build: constants rounded to float32, every
        operation in float32. First-order error analysis: s_j is off by at most
        u (|θ_j_lower| / w_j + 4) from the rounded bounds, the subtraction and the
        division; 1 − s_j adds u; a product of q factors in [0, 1] adds q u relative;
        for each j the products of the other factors sum to 2 over the vertices, and the
        weights to 1; rounding K_i, the N products and the N − 1 sums add (N + 1) u
        relative. So c = 2 Σ_j (|θ_j_lower| / w_j + 5) + q + N + 1, plus 1 for the
        float64 reference's own rounding and the second-order terms. Scheduled on ξ = f(θ),
        each ξ_j is itself off by ε_j (:meth:`lpvtool.export.schedule.Scheduling.float_errors`),
        which adds ε_j / (u w_j) inside the sum.
        """
        q, N = len(self.parameters), self.n_vertices
        axes = float(np.sum(np.abs(self.lower) / self.width + 5.0))
        if self.scheduling is not None:  # ξ_j off by ε_j moves s_j by ε_j / w_j (clip: 1-Lipschitz)
            eps = self.scheduling.float_errors(FLOAT_UNIT)
            axes += float(np.sum(eps / (FLOAT_UNIT * self.width)))
        return 2.0 * axes + q + N + 2

    def float_error_bound(self) -> np.ndarray:
        """The bound of :meth:`float_error_factor` per entry of K, shape (m, n)."""
        return np.max(np.abs(self.K), axis=0) * FLOAT_UNIT * self.float_error_factor()


def blas_difference_bound(law: ScheduledLaw, theta: np.ndarray) -> np.ndarray:
    """Bound |our order − any other| of Σ α_i K_i at each θ: 2 γ_N Σ α_i |K_i|, (M, m, n)."""
    N = law.n_vertices
    gamma_n = N * DOUBLE_UNIT / (1 - N * DOUBLE_UNIT)
    alpha = law.alpha(theta)
    return 2 * gamma_n * np.tensordot(alpha, np.abs(law.K), axes=(1, 0))
