"""Zero-order-hold discretisation of a continuous LPV plant, with a rigorous remainder.

With the input held over each sample period Ts, the continuous plant ẋ = A(θ)x + B(θ)u
+ B_w(θ)w (θ held too) gives x[k+1] = A_d x[k] + B_d u[k] + B_w,d w[k] with

    A_d(θ) = exp(A(θ) Ts),   [B_d  B_w,d](θ) = ∫₀^Ts exp(A(θ)s) ds [B(θ)  B_w(θ)],

and C, D, D_w unchanged. All three are blocks of one exponential (Van Loan 1978):

    exp(M(θ)) = [[A_d, B_d, B_w,d], [0, I, 0], [0, 0, I]],   M(θ) = Ts [[A, B, B_w], [0, 0, 0]].

Neither is polynomial in θ, so the discrete model is a **polynomial model plus a
rigorous remainder** (:class:`~lpvtool.plant.remainder.ModelRemainder`): on a box (or on
each cell of a subdivision), P(θ) is the tensor Lagrange interpolant of exp(M(θ)) of
degree d_k in θ_k, with exact rational coefficients, and for every θ in the box

    |exp(M(θ)) − P(θ)| ≤ Λ δ + Σ_k (Λ_1 ⋯ Λ_{k−1}) ‖ω_k‖ sup |∂_k^{d_k+1} exp(M)| / (d_k+1)!   (Z1)

entrywise, where δ bounds the node values' error (an arb ball's radius plus the rounding of
its midpoint to the float64 that P holds), Λ_k is the Lebesgue constant of the nodes of
axis k (Λ = Π Λ_k) and ω_k(θ_k) = Π_j (θ_k − x_kj) (the one-dimensional Lagrange
remainder, applied axis by axis: f − I_1⋯I_q f = Σ_k I_1⋯I_{k−1}(f − I_k f), and
|I_k g| ≤ Λ_k sup |g|). Every quantity in (Z1) is computed in ball arithmetic (arb,
outward rounded):

- the Taylor coefficients of θ_k ↦ exp(M(θ)) are the top-right blocks of the exponential
  of the block upper-triangular Toeplitz matrix of the Taylor coefficients of M (the map
  from truncated power series to block Toeplitz matrices is an algebra homomorphism); the
  coefficients of M (rational in θ) are power series in ball arithmetic;
- the matrix exponential of a ball matrix is a Taylor series of the scaled matrix with a
  tail bound in the ∞-norm (added only where the entry can be nonzero: structural zeros
  stay exact), squared back;
- the supremum over a cell is the maximum over sub-boxes, bisected until each ball is
  finite and no wider than its value (or a depth limit);
- ‖ω_k‖ and Λ_k are bounded on sub-intervals of the axis in ball arithmetic.

A parameter that enters only B and B_w, polynomially of degree e, gets degree e (the
interpolation is exact there, and (Z1) says so); one that M does not contain gets degree 0.

References: C. F. Van Loan, "Computing integrals involving the matrix exponential",
IEEE TAC 23 (1978); N. J. Higham, *Functions of Matrices*, SIAM (2008), §10 and Thm 4.12
(block Toeplitz); T. J. Rivlin, *An Introduction to the Approximation of Functions* (1969).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import product
from typing import Any, Literal

import flint
import numpy as np

from lpvtool.errors import ModelError
from lpvtool.numerics.exact import Exact, atom_value, exact_number, exact_symbol
from lpvtool.plant.model import LPVModel, ModelOrigin
from lpvtool.plant.polytope import Polytope
from lpvtool.plant.remainder import ModelRemainder
from lpvtool.plant.time import discrete
from lpvtool.spec.lazy import LazyMatrices
from lpvtool.spec.types import DISCRETIZE_MAX_CELLS, DISCRETIZE_MAX_DEGREE

__all__ = [
    "ZOH_MAX_CELLS",
    "ZOH_MAX_DEGREE",
    "ZohDiscretisation",
    "discretize_zoh",
]

#: The largest interpolation degree per parameter, and the largest number of cells.
ZOH_MAX_DEGREE = DISCRETIZE_MAX_DEGREE
ZOH_MAX_CELLS = DISCRETIZE_MAX_CELLS

#: Working precision of the ball arithmetic, in bits.
_PREC = 128
#: The tail bound of the scaled Taylor series is at most 2^-bits: tight for the node
#: values (their error δ enters (Z1) directly), looser for the derivatives (whose term of
#: (Z1) is about their size, 2^-d times, so 2^-40 is far below any remainder worth having).
_NODE_TAIL_BITS = 80
_DERIVATIVE_TAIL_BITS = 40
#: Sub-intervals for the bounds on ‖ω_k‖ and Λ_k.
_AXIS_PIECES = 128
#: Bisection depth of a cell in the supremum of (Z1).
_MAX_DEPTH = 4

_DISCRETISED = ("A", "B", "Bw")


@dataclass(frozen=True)
class ZohCell:
    """One cell [lower, upper] of the subdivision: its polynomial and its bound (Z1)."""

    lower: np.ndarray
    upper: np.ndarray
    entries: tuple[Exact, ...]  # the first n rows of P, row-major, n × (n + m + n_w)
    bounds: Mapping[str, np.ndarray]


@dataclass(frozen=True)
class ZohDiscretisation:
    """The zoh discretisation of a continuous model: the model on the box and on each cell.

    ``model`` is the discrete model on the whole box: one polynomial, and a remainder
    that covers the whole box (with several cells, on each cell the cell's bound (Z1) plus
    the distance between the cell's polynomial and the box's, so that the cells tighten
    the bound but not the polynomial). :meth:`cell_models` gives one model per cell, on
    its own box, for a proof made cell by cell; with one cell it is ``(model,)``.
    """

    model: LPVModel
    cells: tuple[ZohCell, ...]
    sample_time: float
    degree: Mapping[str, int]
    continuous: LPVModel = field(repr=False, compare=False)
    method: Literal["zoh"] = "zoh"

    def cell_models(self) -> tuple[LPVModel, ...]:
        """One discrete model per cell, each on its cell's box with its own remainder.

        They are also ``model.cells``, so that ``check`` proves cell by cell with one Q.
        """
        return self.model.cells or (self.model,)

    def cell_bound_max(self) -> dict[str, float]:
        """The largest entry of the cells' bounds (Z1), per matrix."""
        return {
            name: max(float(np.max(c.bounds[name], initial=0.0)) for c in self.cells)
            for name in _DISCRETISED
        }

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form for reports: method, Ts, degree and cells, and the remainder."""
        assert self.model.remainder is not None
        names = self.model.parameter_names
        return {
            "method": self.method,
            "sample_time": self.sample_time,
            "degree": dict(self.degree),
            "cells": len(self.cells),
            "smallest_cell": {
                p: min(float(c.upper[k] - c.lower[k]) for c in self.cells)
                for k, p in enumerate(names)
            },
            "remainder": self.model.remainder.as_dict(),
            "cell_remainder_max": self.cell_bound_max(),
        }


def discretize_zoh(
    model: LPVModel,
    sample_time: float,
    *,
    degree: int = 2,
    cells: int = 1,
) -> ZohDiscretisation:
    """The zero-order-hold discretisation of ``model`` at ``sample_time``, with (Z1).

    Parameters
    ----------
    model
        A continuous-time model read exactly (``model.exact``), with no remainder.
    sample_time
        Ts > 0 in seconds (read as the exact binary value of the float).
    degree
        Interpolation degree in each parameter that A depends on (1: multi-affine).
    cells
        The number of cells: starting from the box, the cell with the largest bound is
        bisected (along the parameter of A whose term of (Z1) is largest) until there
        are ``cells``.

    Raises
    ------
    ModelError
        If the model is not continuous, has no exact reading or a remainder already, the
        options are out of range, or the remainder is not finite (a pole in the box, or a
        ball that cannot be made narrow).
    """
    _check_inputs(model, sample_time, degree, cells)
    M = _augmented(model, Fraction(float(sample_time)))
    names = model.parameter_names
    assert model.exact is not None
    in_A = {p for e in model.exact["A"] for p in e.free_parameters()}
    in_M = {p for e in M for p in e.free_parameters()}
    degrees = {
        p: degree if p in in_A else (_poly_degree(M, p, degree) if p in in_M else 0) for p in names
    }
    deg = tuple(degrees[p] for p in names)
    splittable = [k for k, p in enumerate(names) if p in in_A]
    lo, hi = model.polytope.lower, model.polytope.upper
    with flint.ctx.workprec(_PREC):
        found = [_cell_model(model, M, lo, hi, deg, splittable)]
        while len(found) < cells and splittable:
            worst = max(range(len(found)), key=lambda i: float(np.max(found[i][0].bounds["A"])))
            cell, terms = found.pop(worst)
            k = max(splittable, key=lambda j: terms[j])
            mid = float((Fraction(float(cell.lower[k])) + Fraction(float(cell.upper[k]))) / 2)
            if not cell.lower[k] < mid < cell.upper[k]:  # as narrow as float64 allows
                found.append((cell, terms))
                break
            left_hi, right_lo = cell.upper.copy(), cell.lower.copy()
            left_hi[k], right_lo[k] = mid, mid
            found.append(_cell_model(model, M, cell.lower, left_hi, deg, splittable))
            found.append(_cell_model(model, M, right_lo, cell.upper, deg, splittable))
        found.sort(key=lambda ct: tuple(ct[0].lower))
        pieces = tuple(ct[0] for ct in found)
        whole = pieces[0] if len(pieces) == 1 else _whole_box(model, M, deg, pieces)
    source = (
        f"zoh at Ts = {float(sample_time):g} s: tensor interpolation of degree "
        f"{', '.join(f'{degrees[p]} in {p}' for p in names)}, bound (Z1) in arb on "
        f"{len(pieces)} cell{'s' if len(pieces) != 1 else ''}"
    )
    details: dict[str, object] = {
        "method": "zoh",
        "sample_time": float(sample_time),
        "degree": dict(degrees),
        "cells": len(pieces),
        "cell_max_entry": {
            name: max(float(np.max(c.bounds[name], initial=0.0)) for c in pieces)
            for name in _DISCRETISED
        },
    }
    cell_models = (
        tuple(
            _discrete_model(
                model,
                sample_time,
                c.lower,
                c.upper,
                c.entries,
                c.bounds,
                source,
                {**details, "cell": True},
            )
            for c in pieces
        )
        if len(pieces) > 1
        else ()
    )
    discrete_model = _discrete_model(
        model, sample_time, lo, hi, whole.entries, whole.bounds, source, details, cell_models
    )
    return ZohDiscretisation(
        model=discrete_model,
        cells=pieces,
        sample_time=float(sample_time),
        degree=degrees,
        continuous=model,
    )


def _check_inputs(model: LPVModel, sample_time: float, degree: int, cells: int) -> None:
    if not model.domain.is_continuous:
        raise ModelError(
            f"zoh discretisation needs a continuous-time plant; {model.name} is "
            f"{model.domain.describe()}"
        )
    Ts = float(sample_time)
    if not math.isfinite(Ts) or Ts <= 0:
        raise ModelError(f"the sample time must be a finite number > 0, not {sample_time!r}")
    if not 1 <= int(degree) <= ZOH_MAX_DEGREE:
        raise ModelError(f"the zoh degree must be 1 … {ZOH_MAX_DEGREE}, not {degree!r}")
    if not 1 <= int(cells) <= ZOH_MAX_CELLS:
        raise ModelError(f"the zoh cells must be 1 … {ZOH_MAX_CELLS}, not {cells!r}")
    if model.exact is None:
        raise ModelError(
            f"zoh discretisation of {model.name} needs the model's exact reading, which this "
            "spec's entries do not have (an atom of a parameter, such as sin(θ) or sqrt(θ))"
        )
    if model.remainder is not None:
        raise ModelError(f"{model.name} carries a remainder already; discretise the plant itself")


def _augmented(model: LPVModel, Ts: Fraction) -> list[Exact]:
    """The entries of M = Ts [[A, B, Bw], [0, 0, 0]] (row-major), exactly."""
    assert model.exact is not None
    params = model.parameter_names
    n, m, nw = len(model.states), len(model.inputs), len(model.disturbances)
    N = n + m + nw
    ts = exact_number(Ts, params)
    zero = exact_number(Fraction(0), params)
    out = [zero] * (N * N)
    for name, offset, width in (("A", 0, n), ("B", n, m), ("Bw", n + m, nw)):
        entries = model.exact[name]
        for r in range(n):
            for c in range(width):
                e = entries[r * width + c]
                _check_entry(model, name, r, c, e)
                out[r * N + offset + c] = ts * e
    return out


def _check_entry(model: LPVModel, name: str, r: int, c: int, e: Exact) -> None:
    if e.theta_atoms():
        raise ModelError(
            f"zoh discretisation: {name}[{r}][{c}] = {e} is not a rational function of the "
            "parameters"
        )


def _poly_degree(M: list[Exact], p: str, cap: int) -> int:
    """The degree of the entries in ``p`` when they are polynomials in it, else ``cap``."""
    top = 0
    for e in M:
        if p not in e.free_parameters():
            continue
        k = e.parameters.index(p)
        if any(mon[k] for mon in e.den.monoms()):
            return cap
        top = max(top, max((int(mon[k]) for mon in e.num.monoms()), default=0))
    return min(top, cap)


# -- ball arithmetic ----------------------------------------------------------


def _ball(lo: float, hi: float) -> Any:
    """An arb ball containing [lo, hi] (floats are exact binary numbers)."""
    a, b = flint.arb(lo), flint.arb(hi)
    return (a + b) / 2 + flint.arb(0, 1) * ((b - a) / 2)


def _upper(x: Any) -> float:
    """A float ≥ |x| for every x in the ball (inf when it is not finite)."""
    if not x.is_finite():
        return math.inf
    u = x.abs_upper()  # an exact binary number ≥ |x|
    if u.is_zero():
        return 0.0
    f = float(u)  # the nearest float: one step up is ≥ u (and inf past the range)
    return math.nextafter(f, math.inf)


def _atom_values(e: Exact) -> list[Any]:
    return [atom_value(a, e.parameters).enclose({}) for a in e.atoms]


def _poly_series(
    poly: Any, point: Sequence[Any], atoms: Sequence[Any], axis: int | None, rho: Any, order: int
) -> list[Any]:
    """Coefficients of t^0 … t^order of poly(θ + ρ t e_axis) at the ball point θ."""
    out = [flint.arb(0)] * (order + 1)
    q = len(point)
    values = [*point, *atoms]
    for monom, coeff in zip(poly.monoms(), poly.coeffs(), strict=True):
        c = flint.arb(coeff.p) / flint.arb(coeff.q)
        for g, e in enumerate(monom):
            if e and g != axis:
                c = c * values[g] ** e
        if axis is None or axis >= q or monom[axis] == 0:
            out[0] = out[0] + c
            continue
        e = monom[axis]
        x = values[axis]
        for i in range(min(e, order) + 1):
            out[i] = out[i] + c * math.comb(e, i) * x ** (e - i) * rho**i
    return out


def _entry_series(e: Exact, point: Sequence[Any], axis: int | None, rho: Any, order: int) -> list:
    """Taylor coefficients of t ↦ e(θ + ρ t e_axis), t^0 … t^order, in ball arithmetic."""
    if e.num.is_zero():
        return [flint.arb(0)] * (order + 1)
    atoms = _atom_values(e)
    num = _poly_series(e.num, point, atoms, axis, rho, order)
    den = _poly_series(e.den, point, atoms, axis, rho, order)
    if den[0].contains(0):
        raise ModelError(f"the entry {e} has a pole in the cell (its denominator may be 0)")
    out: list[Any] = []
    for j in range(order + 1):
        acc = num[j]
        for i in range(1, j + 1):
            acc = acc - den[i] * out[j - i]
        out.append(acc / den[0])
    return out


def _expm(T: Any, tail_bits: int) -> Any:
    """A ball enclosure of exp(T) for a square arb_mat T (structural zeros stay exact).

    The Taylor series of T/2^s is cut where its tail is below 2^-tail_bits.
    """
    n = T.nrows()
    pattern = np.array([[not T[i, j].is_zero() for j in range(n)] for i in range(n)])
    reach = pattern | np.eye(n, dtype=bool)
    while True:
        nxt = (reach.astype(int) @ reach.astype(int)) > 0
        if np.array_equal(nxt, reach):
            break
        reach = nxt
    norm = max(
        (sum((abs(T[i, j]) for j in range(n)), flint.arb(0)) for i in range(n)),
        key=_upper,
    )
    N = _upper(norm)
    if not math.isfinite(N):
        return None
    s = max(0, math.ceil(math.log2(N / 0.5))) if N > 0.5 else 0
    x = N / 2**s  # ≤ 1/2: the tail after K terms is ≤ x^(K+1)/(K+1)! · 1/(1 − x/(K+2)) ≤ 2 · …
    K, term = 1, x
    while 2 * term > 2.0**-tail_bits:
        K += 1
        term = term * x / K
    Y = T * (flint.arb(2) ** (-s))
    eye = flint.arb_mat(n, n)
    for i in range(n):
        eye[i, i] = 1
    S = eye
    for k in range(K, 0, -1):
        S = eye + (Y * S) * (flint.arb(1) / k)
    tail = flint.arb(0, 2 * term * 1.0000001)
    for i in range(n):
        for j in range(n):
            if reach[i, j]:
                S[i, j] = S[i, j] + tail
    for _ in range(s):
        S = S * S
    return S


def _series_exp(
    M: list[Exact], point: Sequence[Any], axis: int | None, rho: Any, order: int, rows: int
) -> np.ndarray | None:
    """Balls of the t^order coefficient of exp(M(θ + ρ t e_axis)), first ``rows`` rows.

    Shape (rows, N) of arb; None when the enclosure is not finite.
    """
    N = int(math.isqrt(len(M)))
    series = [_entry_series(e, point, axis, rho, order) for e in M]
    size = N * (order + 1)
    T = flint.arb_mat(size, size)
    for bi in range(order + 1):
        for bj in range(bi, order + 1):
            j = bj - bi
            for idx, s in enumerate(series):
                if not s[j].is_zero():
                    T[bi * N + idx // N, bj * N + idx % N] = s[j]
    E = _expm(T, _NODE_TAIL_BITS if order == 0 else _DERIVATIVE_TAIL_BITS)
    if E is None:
        return None
    out = np.empty((rows, N), dtype=object)
    for r in range(rows):
        for c in range(N):
            out[r, c] = E[r, order * N + c]
    return out


# -- one cell -----------------------------------------------------------------


def _nodes(lo: float, hi: float, d: int) -> list[Fraction]:
    """Interpolation nodes of degree d on [lo, hi].

    The end points for d = 1, else Chebyshev points of the first kind rounded to float64
    (any distinct nodes will do for (Z1): ω and Λ are bounded for the nodes used).
    """
    if d == 0:
        return [Fraction(float((Fraction(lo) + Fraction(hi)) / 2))]
    if d == 1:
        return [Fraction(lo), Fraction(hi)]
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    pts = sorted(mid - half * math.cos((2 * j + 1) * math.pi / (2 * d + 2)) for j in range(d + 1))
    return [Fraction(p) for p in pts]


def _axis_constants(lo: float, hi: float, nodes: Sequence[Fraction]) -> tuple[float, float]:
    """Upper bounds on ‖ω‖ = sup |Π_j (x − x_j)| and Λ = sup Σ_j |ℓ_j(x)| on [lo, hi]."""
    if len(nodes) == 1:
        return _upper(_ball(lo, hi) - flint.arb(nodes[0].numerator) / nodes[0].denominator), 1.0
    xs = [flint.arb(x.numerator) / x.denominator for x in nodes]
    omega, lebesgue = 0.0, 1.0 if len(nodes) == 2 else 0.0
    step = (hi - lo) / _AXIS_PIECES
    for i in range(_AXIS_PIECES):
        a, b = lo + i * step, (lo + (i + 1) * step if i < _AXIS_PIECES - 1 else hi)
        x = _ball(a, b)
        w = flint.arb(1)
        for xj in xs:
            w = w * (x - xj)
        omega = max(omega, _upper(w))
        if len(nodes) > 2:
            total = flint.arb(0)
            for j, xj in enumerate(xs):
                ell = flint.arb(1)
                for i2, xi in enumerate(xs):
                    if i2 != j:
                        ell = ell * (x - xi) / (xj - xi)
                total = total + abs(ell)
            lebesgue = max(lebesgue, _upper(total))
    return omega, lebesgue


def _lagrange(p: str, params: tuple[str, ...], nodes: Sequence[Fraction]) -> list[Exact]:
    """ℓ_j(θ_p) for the nodes, as exact polynomials."""
    theta = exact_symbol(p, params)
    out = []
    for j, xj in enumerate(nodes):
        ell = exact_number(Fraction(1), params)
        for i, xi in enumerate(nodes):
            if i != j:
                ell = ell * (theta - exact_number(xi, params)) * exact_number(1 / (xj - xi), params)
        out.append(ell)
    return out


def _interpolant(
    model: LPVModel, M: list[Exact], lo: np.ndarray, hi: np.ndarray, deg: tuple[int, ...]
) -> tuple[list[Exact], np.ndarray, list[list[Fraction]]]:
    """The tensor interpolant P of the first n rows of exp(M) on [lo, hi], exactly.

    Returns P's entries (row-major), δ (the node values' error: each arb ball's radius
    plus the rounding of its midpoint to the float64 that P holds) and the nodes.
    """
    params = model.parameter_names
    n = len(model.states)
    N = int(math.isqrt(len(M)))
    nodes = [_nodes(float(a), float(b), d) for a, b, d in zip(lo, hi, deg, strict=True)]
    basis = [_lagrange(p, params, x) for p, x in zip(params, nodes, strict=True)]
    poly = [exact_number(Fraction(0), params)] * (n * N)
    delta = np.zeros((n, N))
    for index in product(*[range(len(x)) for x in nodes]):
        point = [
            flint.arb(x[i].numerator) / x[i].denominator for x, i in zip(nodes, index, strict=True)
        ]
        values = _series_exp(M, point, None, flint.arb(1), 0, n)
        if values is None:
            raise ModelError(f"exp(M) at a node of the cell {_box_text(params, lo, hi)} overflows")
        weight = exact_number(Fraction(1), params)
        for b, i in zip(basis, index, strict=True):
            weight = weight * b[i]
        for r in range(n):
            for c in range(N):
                if values[r, c].is_zero():
                    continue  # an exact zero (a structural one)
                v = float(values[r, c].mid())
                delta[r, c] = max(delta[r, c], _upper(values[r, c] - flint.arb(v)))
                poly[r * N + c] = poly[r * N + c] + weight * exact_number(Fraction(v), params)
    return poly, delta, nodes


def _cell_model(
    model: LPVModel,
    M: list[Exact],
    lo: np.ndarray,
    hi: np.ndarray,
    deg: tuple[int, ...],
    splittable: Sequence[int],
) -> tuple[ZohCell, list[float]]:
    """P on the cell [lo, hi] (the first n rows of exp(M)) with its bound (Z1).

    Also returns the largest entry of each axis's term of (Z1), to choose the next split.
    """
    params = model.parameter_names
    n = len(model.states)
    poly, delta, nodes = _interpolant(model, M, lo, hi, deg)
    axis = [_axis_constants(float(a), float(b), x) for a, b, x in zip(lo, hi, nodes, strict=True)]
    lebesgue = [lam for _, lam in axis]
    bound = delta * math.prod(lebesgue)
    terms = [0.0] * len(deg)
    for k, d in enumerate(deg):
        if d == 0:
            continue  # M does not contain θ_k: exp(M) is constant along it
        sup = _sup_coefficient(M, lo, hi, k, d + 1, n, splittable)
        term = math.prod(lebesgue[:k]) * axis[k][0] * sup
        terms[k] = float(np.max(term))
        bound = bound + term
    # each float product and sum above rounds to nearest: a relative 2^-50 per operation
    # (far fewer than 2^10 of them), then one step up
    bound = np.nextafter(bound * (1 + 2.0**-40), np.inf)
    if not np.all(np.isfinite(bound)):
        raise ModelError(f"the zoh remainder on the cell {_box_text(params, lo, hi)} is not finite")
    cell = ZohCell(
        np.array(lo, dtype=float),
        np.array(hi, dtype=float),
        tuple(poly),
        _split_bounds(model, bound),
    )
    return cell, terms


def _sup_coefficient(
    M: list[Exact],
    lo: np.ndarray,
    hi: np.ndarray,
    axis: int,
    order: int,
    rows: int,
    splittable: Sequence[int],
) -> np.ndarray:
    """Upper bounds on sup over the cell of |∂_axis^order exp(M)| / order!, entrywise.

    The cell is bisected along the ``splittable`` axes (the parameters of A) while a ball
    is much wider than its value (up to a depth limit).
    """
    N = int(math.isqrt(len(M)))
    rho_f = (float(hi[axis]) - float(lo[axis])) / 2
    rho = flint.arb(rho_f)
    scale = 1.0 / rho_f**order
    out = np.zeros((rows, N))
    # The size of the coefficient at the centre sets how wide a sub-box's ball may be
    # (a heuristic: it decides the work and the tightness, never the soundness).
    centre = [flint.arb((float(x) + float(y)) / 2) for x, y in zip(lo, hi, strict=True)]
    at_centre = _series_exp(M, centre, axis, rho, order, rows)
    size = (
        np.zeros((rows, N))
        if at_centre is None
        else np.vectorize(_upper, otypes=[float])(at_centre)
    )
    allowed = np.maximum(size, 1e-3 * float(np.max(size, initial=0.0)))
    stack = [(np.asarray(lo, dtype=float), np.asarray(hi, dtype=float), 0)]
    while stack:
        a, b, depth = stack.pop()
        point = [_ball(float(x), float(y)) for x, y in zip(a, b, strict=True)]
        try:
            coeff = _series_exp(M, point, axis, rho, order, rows)
        except ModelError:
            coeff = None  # a pole of the ball's wide enclosure: split further
        wide = coeff is None or any(
            not x.is_finite() or float(x.rad()) > 2 * max(abs(float(x.mid())), allowed.flat[i])
            for i, x in enumerate(coeff.ravel())
        )
        if wide and depth < _MAX_DEPTH:
            widths = (b - a) / np.maximum(hi - lo, 1e-300)
            k = max(list(splittable) or [axis], key=lambda j: widths[j])
            m = (a[k] + b[k]) / 2
            left_b, right_a = b.copy(), a.copy()
            left_b[k], right_a[k] = m, m
            stack += [(a, left_b, depth + 1), (right_a, b, depth + 1)]
            continue
        if coeff is None:
            return np.full((rows, N), np.inf)
        ups = np.vectorize(_upper, otypes=[float])(coeff)
        out = np.maximum(out, ups)
    return np.nextafter(out * scale * (1 + 1e-12), np.inf)


def _split_bounds(model: LPVModel, bound: np.ndarray) -> dict[str, np.ndarray]:
    n, m = len(model.states), len(model.inputs)
    return {"A": bound[:, :n], "B": bound[:, n : n + m], "Bw": bound[:, n + m :]}


def _box_text(params: Sequence[str], lo: np.ndarray, hi: np.ndarray) -> str:
    return ", ".join(f"{p} ∈ [{a:g}, {b:g}]" for p, a, b in zip(params, lo, hi, strict=True))


# -- the whole box, and the models --------------------------------------------


def _whole_box(
    model: LPVModel,
    M: list[Exact],
    deg: tuple[int, ...],
    pieces: Sequence[ZohCell],
) -> ZohCell:
    """The box's interpolant, and on each cell its cell's bound plus |P_cell − P_box|."""
    lo, hi = model.polytope.lower, model.polytope.upper
    params = model.parameter_names
    n = len(model.states)
    N = int(math.isqrt(len(M)))
    poly, _, _ = _interpolant(model, M, lo, hi, deg)
    total = np.zeros((n, N))
    for piece in pieces:
        cell = np.hstack([piece.bounds[name] for name in _DISCRETISED])
        gap = _polynomial_gap(piece.entries, poly, piece.lower, piece.upper, params, (n, N))
        total = np.maximum(total, np.nextafter(cell + gap, np.inf))
    return ZohCell(
        np.array(lo, dtype=float),
        np.array(hi, dtype=float),
        tuple(poly),
        _split_bounds(model, total),
    )


def _polynomial_gap(
    p: Sequence[Exact],
    q: Sequence[Exact],
    lo: np.ndarray,
    hi: np.ndarray,
    params: tuple[str, ...],
    shape: tuple[int, int],
    pieces: int = 4,
) -> np.ndarray:
    """Upper bounds on sup over [lo, hi] of |p − q|, entrywise, by ball evaluation."""
    out = np.zeros(shape)
    diffs = [x - y for x, y in zip(p, q, strict=True)]
    grids = [
        np.linspace(float(a), float(b), pieces + 1) if b > a else np.array([a, b])
        for a, b in zip(lo, hi, strict=True)
    ]
    for index in product(*[range(len(g) - 1) for g in grids]):
        point = {
            name: _ball(float(g[i]), float(g[i + 1]) if i + 1 < len(g) - 1 else float(hi[k]))
            for k, (name, g, i) in enumerate(zip(params, grids, index, strict=True))
        }
        for k, d in enumerate(diffs):
            if not d.num.is_zero():
                out.flat[k] = max(out.flat[k], _upper(d.enclose(point)))
    return out


def _symbolic(entry: Exact, model: LPVModel) -> Any:
    """The symbolic form (``LPVModel.matrices``) of a polynomial entry.

    Built from the model's own symbols by arithmetic: no text is parsed, and no symbolic
    package is imported here.
    """
    one = model.symbols[0] ** 0
    den = entry.den.leading_coefficient()
    total = one * 0
    for monom, coeff in zip(entry.num.monoms(), entry.num.coeffs(), strict=True):
        term = one * int(coeff.p) * int(den.q) / (int(coeff.q) * int(den.p))
        for symbol, power in zip(model.symbols, monom, strict=False):
            if power:
                term = term * symbol ** int(power)
        total = total + term
    return total


def _discrete_model(
    model: LPVModel,
    sample_time: float,
    lo: np.ndarray,
    hi: np.ndarray,
    poly: Sequence[Exact],
    bounds: Mapping[str, np.ndarray],
    source: str,
    details: Mapping[str, object],
    cells: tuple[LPVModel, ...] = (),
) -> LPVModel:
    """The discrete LPVModel on [lo, hi] with the polynomial entries and the remainder."""
    assert model.exact is not None
    n = len(model.states)
    N = len(poly) // n
    n_cols = {"A": (0, n), "B": (n, len(model.inputs)), "Bw": (n + len(model.inputs), 0)}
    widths = {"A": n, "B": len(model.inputs), "Bw": len(model.disturbances)}
    exact = dict(model.exact)
    for name in _DISCRETISED:
        off, w = n_cols[name][0], widths[name]
        exact[name] = tuple(poly[r * N + off + c] for r in range(n) for c in range(w))

    def symbolic() -> dict[str, Any]:
        """The symbolic matrices, built only when asked for (never on a spec's path)."""
        out = dict(model.matrices)
        for name in _DISCRETISED:
            w, entries = widths[name], exact[name]
            rows = [[_symbolic(entries[r * w + c], model) for c in range(w)] for r in range(n)]
            out[name] = type(model.matrices[name])(rows) if w else model.matrices[name]
        return out

    matrices = LazyMatrices({k: model.shape(k) for k in model.matrices}, symbolic)
    whole = bool(
        np.array_equal(lo, model.polytope.lower) and np.array_equal(hi, model.polytope.upper)
    )
    polytope = model.polytope if whole else Polytope(model.parameter_names, lo, hi)
    remainder = ModelRemainder(
        bounds={k: np.asarray(v, dtype=float) for k, v in bounds.items()},
        source=source,
        details=details,
    )
    return LPVModel(
        name=model.name,
        polytope=polytope,
        symbols=model.symbols,
        matrices=matrices,
        states=model.states,
        inputs=model.inputs,
        outputs=model.outputs,
        disturbances=model.disturbances,
        origin=ModelOrigin(model.origin.file if model.origin is not None else "-"),
        declared=model.declared if whole else None,
        domain=discrete(sample_time),
        exact=exact,
        remainder=remainder,
        cells=cells,
    )
