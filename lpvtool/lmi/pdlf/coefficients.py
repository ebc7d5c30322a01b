"""The Bernstein coefficients of the PDLF conditions of :mod:`lpvtool.lmi.pdlf.solve`.

On a sub-box Θ_s of the parameter box (the box itself, or one cell of a subdivision),
with the plant's common denominator d of sign s (d = 1 for a multi-affine plant) and
P(θ) = Σ_b E_b(λ) P_b (E_b the degree-1 Bernstein basis of the sub-box in the
parameters S that P depends on, P_b the values of P at the sub-box's vertices), the
Bernstein coefficient at c of s·d(θ)·(A_clᵀP + P A_cl + Ṗ) is

    Σ_b [N_cbᵀ P_b + P_b N_cb + s_cb(θ̇) P_b],

N_cb the coefficient of E_b·(s d A_cl) and s_cb that of s d Σ_k θ̇_k ∂E_b/∂θ_k (products
by (B2), degree elevation by (B3) of :mod:`lpvtool.lmi.relaxations.bernstein`).  The L2 blocks add
M_cb (of E_b·s d B_w), (s d C_cl)_c, (s d D_w)_c and (s d)_c.

**Subdivision.** The box is cut into cells at breakpoints per axis; every cell gets its
own Bernstein expansion (of the same closed loop and the same global P(θ), whose cell
vertex values are P at those points: linear in the global P_b).  All coefficients ≺ 0 on
every cell proves the condition on the union, the box.  The range enclosure of a
Bernstein form is O(h²) in the cell width h, against O(1/k) for k degree elevations
(Garloff 1986; Prautzsch, Boehm and Paluszny 2002, ch. 6), so a few cells gain more
than many elevations.

:func:`coefficient_lmi` is the one builder of each coefficient's LMI matrix; it runs on
PICOS expressions (the solver) and on :class:`Ball` midpoint-radius enclosures of the
interval data (the verification), so that what is verified is exactly what was solved.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from itertools import product
from typing import Any

import numpy as np

from lpvtool.lmi.families import Family
from lpvtool.lmi.relaxations.bernstein import (
    Arithmetic,
    BernsteinForm,
    BernsteinLoop,
    closed_loop_bernstein,
)
from lpvtool.numerics.intervals import IV, mid_rad
from lpvtool.plant.model import LPVModel
from lpvtool.plant.polytope import Polytope

__all__ = [
    "BALL_OPS",
    "STACK_OPS",
    "stacked",
    "Ball",
    "CoefficientData",
    "Piece",
    "ball_coefficient_data",
    "coefficient_data",
    "coefficient_lmi",
    "bisect",
    "piece",
    "tensor_cells",
    "to_balls",
]

EPS = float(np.finfo(float).eps)
TINY = float(np.finfo(float).tiny)


# ---------------------------------------------------------------------------------------
# Midpoint-radius arithmetic (Rump 1999): fast rigorous enclosures on float arrays.


class Ball:
    """An enclosure {x : |x − mid| ≤ rad} entrywise, with rounding accounted for.

    Every operation rounds to nearest; the radius adds the rounding error of the
    midpoint (≤ k ε |·| for a k-term sum) and is inflated by (1 + 4kε) to cover the
    rounding of the radius computation itself, plus k·tiny for underflow.
    """

    __array_priority__ = 1000

    def __init__(self, mid: Any, rad: Any = 0.0) -> None:
        self.mid = np.asarray(mid, dtype=float)
        self.rad = np.broadcast_to(np.asarray(rad, dtype=float), self.mid.shape).copy()

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the enclosed array."""
        return tuple(self.mid.shape)

    @property
    def T(self) -> Ball:  # noqa: N802 - numpy's name
        """Transpose (of the last two axes: a stack of matrices stays a stack)."""
        return Ball(np.swapaxes(self.mid, -1, -2), np.swapaxes(self.rad, -1, -2))

    @staticmethod
    def _of(x: Any) -> Ball:
        return x if isinstance(x, Ball) else Ball(x, 0.0)

    def __add__(self, other: Any) -> Ball:
        o = Ball._of(other)
        m = self.mid + o.mid
        r = (self.rad + o.rad + EPS * np.abs(m)) * (1 + 4 * EPS) + TINY
        return Ball(m, r)

    __radd__ = __add__

    def __neg__(self) -> Ball:
        return Ball(-self.mid, self.rad)

    def __sub__(self, other: Any) -> Ball:
        return self + (-Ball._of(other))

    def __mul__(self, other: Any) -> Ball:
        o = Ball._of(other)
        m = self.mid * o.mid
        r = np.abs(self.mid) * o.rad + self.rad * np.abs(o.mid) + self.rad * o.rad
        r = (r + EPS * np.abs(m)) * (1 + 8 * EPS) + TINY
        return Ball(m, r)

    __rmul__ = __mul__

    def matmul(self, other: Any) -> Ball:
        """The matrix product, with the rounding of a k-term inner product."""
        o = Ball._of(other)
        k = self.mid.shape[-1]
        m = self.mid @ o.mid
        am, bm = np.abs(self.mid), np.abs(o.mid)
        r = am @ o.rad + self.rad @ bm + self.rad @ o.rad + (k + 2) * EPS * (am @ bm)
        return Ball(m, r * (1 + 4 * (k + 2) * EPS) + (k + 1) * TINY)


class _BallOps:
    """The primitives of :mod:`lpvtool.lmi.families` on :class:`Ball` enclosures."""

    @staticmethod
    def const(x: Any) -> Ball:
        return Ball._of(x)

    @staticmethod
    def mm(a: Any, b: Any) -> Ball:
        return Ball._of(a).matmul(b)

    @staticmethod
    def block(rows: Sequence[Sequence[Any]]) -> Ball:
        balls = [[Ball._of(x) for x in row] for row in rows]
        return Ball(
            np.block([[b.mid for b in row] for row in balls]),
            np.block([[b.rad for b in row] for row in balls]),
        )


BALL_OPS = _BallOps()


class _Stack(np.ndarray):
    """A float array whose ``.T`` transposes the last two axes (a stack of matrices)."""

    @property
    def T(self) -> _Stack:  # noqa: N802
        return np.swapaxes(np.asarray(self), -1, -2).view(_Stack)


class _StackOps:
    """The numpy primitives on stacks of matrices (one LMI per leading index)."""

    @staticmethod
    def const(x: Any) -> _Stack:
        return np.asarray(x, dtype=float).view(_Stack)

    @staticmethod
    def mm(a: Any, b: Any) -> _Stack:
        return np.matmul(np.asarray(a), np.asarray(b)).view(_Stack)

    @staticmethod
    def block(rows: Sequence[Sequence[Any]]) -> _Stack:
        return np.block([[np.asarray(x) for x in row] for row in rows]).view(_Stack)


STACK_OPS = _StackOps()


def stacked(data: CoefficientData) -> CoefficientData:
    """All coefficients of a cell as one stack (index 0), so one builder call gives them all.

    Works for float data (:data:`STACK_OPS`) and for :class:`Ball` data (:data:`BALL_OPS`).
    """
    K = len(data.indices)

    def st(items: Sequence[Any]) -> Any:
        if isinstance(items[0], Ball):
            mids = np.stack([np.broadcast_to(x.mid, np.shape(x.mid)) for x in items])
            rads = np.stack([np.broadcast_to(x.rad, np.shape(x.rad)) for x in items])
            if mids.ndim == 1:
                mids, rads = mids[:, None, None], rads[:, None, None]
            return Ball(mids, rads)
        arr = np.stack([np.asarray(x, dtype=float) for x in items])
        return (arr[:, None, None] if arr.ndim == 1 else arr).view(_Stack)

    n_b = len(data.NA[0])
    return CoefficientData(
        ((0,) * len(data.degree),),
        (tuple(st([data.NA[k][b] for k in range(K)]) for b in range(n_b)),),
        (tuple(st([data.NB[k][b] for k in range(K)]) for b in range(n_b)),),
        (st(list(data.C)),),
        (st(list(data.Dw)),),
        (st(list(data.d)),),
        tuple(
            (tuple(st([data.rate[r][k][b] for k in range(K)]) for b in range(n_b)),)
            for r in range(len(data.rate))
        ),
        data.degree,
    )


def _ball_of_interval(x: Any) -> Ball:
    arr = np.asarray(x, dtype=object)
    if arr.size == 0:
        return Ball(np.zeros(arr.shape))
    mid, rad = mid_rad(arr.reshape(-1))
    return Ball(mid.reshape(arr.shape), rad.reshape(arr.shape))


# ---------------------------------------------------------------------------------------
# Coefficient data.


@dataclass(frozen=True)
class CoefficientData:
    """Per coefficient c: N_cb, M_cb, (s d C_cl)_c, (s d D_w)_c, (s d)_c; per rate r: s_rcb."""

    indices: tuple[tuple[int, ...], ...]
    NA: tuple[tuple[Any, ...], ...]
    NB: tuple[tuple[Any, ...], ...]
    C: tuple[Any, ...]
    Dw: tuple[Any, ...]
    d: tuple[Any, ...]
    rate: tuple[tuple[tuple[Any, ...], ...], ...]
    degree: tuple[int, ...]


def _zero(arith: Arithmetic) -> Any:
    return 0.0 if arith == "float" else IV.mpf(0)


def _one(arith: Arithmetic) -> Any:
    return 1.0 if arith == "float" else IV.mpf(1)


def _empty(shape: tuple[int, ...], arith: Arithmetic) -> np.ndarray:
    if arith == "float":
        return np.zeros(shape)
    out = np.empty(shape, dtype=object)
    out[...] = IV.mpf(0)
    return out


def _form_from(coeffs: Sequence[Any], loop: BernsteinLoop, arith: Arithmetic) -> BernsteinForm:
    shape = np.asarray(coeffs[0]).shape
    arr = _empty((*[d + 1 for d in loop.degree], *shape), arith)
    for c, v in zip(loop.indices, coeffs, strict=True):
        arr[c] = v
    return BernsteinForm(arr, arith)


def _basis_form(
    q: int,
    depends: Sequence[int],
    b: int,
    n: int,
    arith: Arithmetic,
    *,
    drop: int | None = None,
    absolute: bool = False,
) -> BernsteinForm:
    """E_b ⊗ I_n, or (drop = j) ∂E_b/∂λ_{depends[j]} ⊗ I_n (degree 0 along that axis)."""
    deg = [1 if k in depends else 0 for k in range(q)]
    idx = [0] * q
    sign = 1
    for j, k in enumerate(depends):
        bit = (b >> j) & 1
        if drop == j:
            deg[k] = 0
            sign = 1 if bit or absolute else -1
        else:
            idx[k] = bit
    arr = _empty((*[d + 1 for d in deg], n, n), arith)
    one = _one(arith)
    for i in range(n):
        arr[(*idx, i, i)] = one if sign > 0 else -one
    return BernsteinForm(arr, arith)


def coefficient_data(
    loop: BernsteinLoop,
    depends: Sequence[int],
    rate_vertices: np.ndarray,
    widths: np.ndarray,
    *,
    elevate: int,
) -> CoefficientData:
    """Coefficients of every P-linear part, at degree loop.degree + e_S + elevate.

    ``widths`` are the widths of the (sub-)box on which ``loop`` is expanded (∂/∂θ_k =
    ∂/∂λ_k / w_k); ``rate_vertices`` are θ̇ in the units the solver uses.
    """
    arith = loop.arithmetic
    den = list(loop.denominator) if loop.denominator is not None else [_one(arith)] * loop.n_lmis
    sign = 1
    if loop.denominator is not None:
        sign = 1 if loop.denominator_float()[0] > 0 else -1
    dd = [x * sign for x in den]  # s·d_c > 0
    kind = object if arith != "float" else float
    parts = [
        [np.asarray(getattr(x, name)) * s for x, s in zip(loop.data, dd, strict=True)]
        for name in ("A", "Bw", "C", "Dw")
    ]
    parts.append([np.array([[s]], dtype=kind) for s in dd])
    forms = [_form_from(p, loop, arith) for p in parts]
    return _linear_parts(
        forms, loop.degree, depends, rate_vertices, widths, elevate=elevate, arith=arith
    )


def _linear_parts(
    forms: Sequence[BernsteinForm],
    degree: Sequence[int],
    depends: Sequence[int],
    rate_vertices: np.ndarray,
    widths: np.ndarray,
    *,
    elevate: int,
    arith: Arithmetic,
    absolute: bool = False,
) -> CoefficientData:
    """The coefficient data from the forms of s·d·(A_cl, B_w, C_cl, D_w) and s·d.

    A linear map of the forms with nonnegative weights (products, elevation) except the
    signs of ∂E_b and of the rates; ``absolute`` replaces those by their absolute values
    (the map |L| that bounds how an error in the forms propagates).
    """
    fA, fB, fC, fD, fd = forms
    q = len(degree)
    n = fA.shape[0]
    top = [d + (1 if k in depends else 0) + elevate for k, d in enumerate(degree)]
    n_b = 2 ** len(depends)
    basis = [_basis_form(q, depends, b, n, arith) for b in range(n_b)]
    NA = [(E @ fA).elevate_to(top) for E in basis]
    NBw = [(E @ fB).elevate_to(top) for E in basis]
    C, Dw, d = fC.elevate_to(top), fD.elevate_to(top), fd.elevate_to(top)
    # s d ∂E_b/∂θ_k = s d ∂E_b/∂λ_k / w_k, as 1×1 forms
    inv_w = (lambda w: 1.0 / w) if arith == "float" else (lambda w: IV.mpf(1) / IV.mpf(w))
    deriv = [
        [
            (fd @ _basis_form(q, depends, b, 1, arith, drop=j, absolute=absolute))
            .elevate_to(top)
            .scaled(inv_w(float(widths[k])))
            for j, k in enumerate(depends)
        ]
        for b in range(n_b)
    ]
    indices = tuple(np.ndindex(*[t + 1 for t in top]))
    rate = []
    for rv in rate_vertices:
        per_c = []
        for c in indices:
            row = []
            for b in range(n_b):
                acc = _zero(arith)
                for j, k in enumerate(depends):
                    if rv[k] != 0:
                        r = abs(rv[k]) if absolute else rv[k]
                        r = r if arith == "float" else IV.mpf(float(r))
                        acc = acc + deriv[b][j].coefficients[c][0, 0] * r
                row.append(acc)
            per_c.append(tuple(row))
        rate.append(tuple(per_c))
    return CoefficientData(
        indices,
        tuple(tuple(np.asarray(f.coefficients[c]) for f in NA) for c in indices),
        tuple(tuple(np.asarray(f.coefficients[c]) for f in NBw) for c in indices),
        tuple(np.asarray(C.coefficients[c]) for c in indices),
        tuple(np.asarray(Dw.coefficients[c]) for c in indices),
        tuple(d.coefficients[c][0, 0] for c in indices),
        tuple(rate),
        tuple(top),
    )


def ball_coefficient_data(
    loop: BernsteinLoop,
    depends: Sequence[int],
    rate_vertices: np.ndarray,
    widths: np.ndarray,
    *,
    elevate: int,
) -> CoefficientData:
    """:func:`coefficient_data` of an interval loop as :class:`Ball` enclosures, fast.

    The coefficient data are L(X) for the forms X of s·d·(A_cl, B_w, C_cl, D_w) and s·d,
    L linear.  With X ∈ mid ± rad (rigorous Balls of the interval loop, times d_c):
    L(X) ∈ L(mid) ± (|L|(rad) + (k + 4) ε |L|(|mid|)), the last term bounding the
    rounding of L(mid) and of the float weights (k the longest sum).  So the enclosure
    costs three float evaluations of L instead of one in 170-bit intervals.
    """
    if loop.arithmetic != "interval":
        raise ValueError("ball_coefficient_data needs an interval loop")
    den = list(loop.denominator) if loop.denominator is not None else [IV.mpf(1)] * loop.n_lmis
    sign = 1
    if loop.denominator is not None:
        sign = 1 if loop.denominator_float()[0] > 0 else -1
    dball = [_ball_of_interval(np.array([[x * sign]], dtype=object)) for x in den]
    parts: list[list[Ball]] = [
        [_ball_of_interval(getattr(x, name)) * dc for x, dc in zip(loop.data, dball, strict=True)]
        for name in ("A", "Bw", "C", "Dw")
    ]
    parts.append(dball)

    def forms(pick: Any) -> list[BernsteinForm]:
        return [_form_from([pick(x) for x in p], loop, "float") for p in parts]

    mid = _linear_parts(
        forms(lambda x: x.mid),
        loop.degree,
        depends,
        rate_vertices,
        widths,
        elevate=elevate,
        arith="float",
    )
    kw: dict[str, Any] = dict(elevate=elevate, arith="float", absolute=True)
    rad = _linear_parts(forms(lambda x: x.rad), loop.degree, depends, rate_vertices, widths, **kw)
    mag = _linear_parts(
        forms(lambda x: np.abs(x.mid)), loop.degree, depends, rate_vertices, widths, **kw
    )
    k = 4 * int(np.prod([t + 1 for t in mid.degree])) * (len(mid.NA[0]) + 2)
    slack = (k + 4) * EPS

    def ball(m: Any, r: Any, a: Any) -> Ball:
        m = np.asarray(m, dtype=float)
        return Ball(m, (np.asarray(r) + slack * np.asarray(a)) * (1 + slack) + TINY)

    def zipped(fm: Any, fr: Any, fa: Any) -> Any:
        return tuple(
            zipped(x, y, z) if isinstance(x, tuple) else ball(x, y, z)
            for x, y, z in zip(fm, fr, fa, strict=True)
        )

    return CoefficientData(
        mid.indices,
        zipped(mid.NA, rad.NA, mag.NA),
        zipped(mid.NB, rad.NB, mag.NB),
        zipped(mid.C, rad.C, mag.C),
        zipped(mid.Dw, rad.Dw, mag.Dw),
        zipped(mid.d, rad.d, mag.d),
        zipped(mid.rate, rad.rate, mag.rate),
        mid.degree,
    )


def to_balls(data: CoefficientData) -> CoefficientData:
    """Interval coefficient data as :class:`Ball` enclosures (for fast rigorous assembly)."""
    return CoefficientData(
        data.indices,
        tuple(tuple(_ball_of_interval(x) for x in row) for row in data.NA),
        tuple(tuple(_ball_of_interval(x) for x in row) for row in data.NB),
        tuple(_ball_of_interval(x) for x in data.C),
        tuple(_ball_of_interval(x) for x in data.Dw),
        tuple(_ball_of_interval(x) for x in data.d),
        tuple(tuple(tuple(_ball_of_interval(x) for x in row) for row in r) for r in data.rate),
        data.degree,
    )


class _CoefficientArith:
    """The :class:`~lpvtool.lmi.families.Arith` of one Bernstein coefficient (weight d_k)."""

    def __init__(self, ops: Any, dk: Any) -> None:
        self.ops, self.dk = ops, dk

    def T(self, x: Any) -> Any:  # noqa: N802 - numpy's name
        return x.T

    def block(self, rows: list[list[Any]]) -> Any:
        return self.ops.block(rows)

    def weighted(self, X11: Any, Pi: Any) -> Any:
        return X11 + self.ops.const(Pi) * self.dk

    def eye_block(self, size: int, weight: Any) -> Any:
        return self.ops.const(np.eye(size)) * self.dk * (-(1.0 if weight is None else weight))


def coefficient_lmi(
    ops: Any,
    data: CoefficientData,
    k: int,
    r: int,
    P: Sequence[Any],
    family: Family,
    *,
    Pi: Any = None,
    g: Any = None,
    symmetric: bool = False,
) -> Any:
    """The LMI matrix of Bernstein coefficient k at rate vertex r; P are the cell's P_b.

    The P-form of the family's equation, X11 = Σ_b (P_b N_A + N_Aᵀ P_b + ṡ P_b) and, with
    γ, X12 = Σ_b P_b N_B, W = C (``Family.tail``); ``g`` is γ² (``symmetric`` False) or γ
    (True: the congruence diag(I/√γ, I/√γ, √γ I) of the γ² form with P̃ = P/γ, which is
    linear in (P̃, γ)).
    """
    X11: Any = None
    X12: Any = None
    for b, Pb in enumerate(P):
        term = ops.mm(Pb, ops.const(data.NA[k][b]))
        term = term + term.T + Pb * data.rate[r][k][b]
        X11 = term if X11 is None else X11 + term
        if family.has_gamma:
            pb = ops.mm(Pb, ops.const(data.NB[k][b]))
            X12 = pb if X12 is None else X12 + pb
    W = D = None
    if family.has_gamma:
        W, D = ops.const(data.C[k]), ops.const(data.Dw[k])
    arith = _CoefficientArith(ops, data.d[k])
    return family.tail(arith, X11, X12, W, D, Pi=Pi, g=g, symmetric=symmetric)


# ---------------------------------------------------------------------------------------
# Subdivision.


@dataclass(frozen=True)
class Piece:
    """One cell of the subdivision: its Bernstein loop and the weights of P at its vertices.

    ``weights[b', b]`` (intervals) give P at the cell's vertex b' (over S, eq. 8 order) as
    Σ_b weights[b', b] P_b from the global vertex values P_b.
    """

    lower: np.ndarray
    upper: np.ndarray
    loop: BernsteinLoop
    weights: np.ndarray

    @property
    def widths(self) -> np.ndarray:
        """Cell widths per parameter."""
        return self.upper - self.lower


def _interval_alpha(
    point: np.ndarray, lower: np.ndarray, upper: np.ndarray, axes: Sequence[int]
) -> list[Any]:
    """Enclosures of α_b(point) of eq. (8) over the parameters ``axes`` of the box."""
    out = []
    for b in range(2 ** len(axes)):
        w = IV.mpf(1)
        for j, k in enumerate(axes):
            lo, hi, x = IV.mpf(float(lower[k])), IV.mpf(float(upper[k])), IV.mpf(float(point[k]))
            w = w * (((x - lo) if (b >> j) & 1 else (hi - x)) / (hi - lo))
        out.append(w)
    return out


def tensor_cells(model: LPVModel, counts: Sequence[int]) -> list[tuple[np.ndarray, np.ndarray]]:
    """The cells of a uniform subdivision: ``counts[k]`` cells along parameter k."""
    p = model.polytope
    cuts = [
        np.linspace(float(lo), float(hi), int(m) + 1)
        for lo, hi, m in zip(p.lower, p.upper, counts, strict=True)
    ]
    cuts = [
        np.concatenate([[float(lo)], c[1:-1], [float(hi)]])
        for c, lo, hi in zip(cuts, p.lower, p.upper, strict=True)
    ]  # the box's own bounds, exactly
    out = []
    for cell in product(*[range(len(c) - 1) for c in cuts]):
        out.append(
            (
                np.array([cuts[k][i] for k, i in enumerate(cell)], dtype=float),
                np.array([cuts[k][i + 1] for k, i in enumerate(cell)], dtype=float),
            )
        )
    return out


def bisect(
    cell: tuple[np.ndarray, np.ndarray], axis: int
) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """The two halves of a cell along ``axis`` (they share the float midpoint exactly)."""
    lo, hi = cell
    mid = 0.5 * (lo[axis] + hi[axis])
    hi1, lo2 = hi.copy(), lo.copy()
    hi1[axis] = mid
    lo2[axis] = mid
    return (lo.copy(), hi1), (lo2, hi.copy())


def piece(
    model: LPVModel,
    K: np.ndarray,
    depends: Sequence[int],
    *,
    matrices: Sequence[str],
    lower: np.ndarray,
    upper: np.ndarray,
) -> Piece:
    """The interval Bernstein loop of one cell, with K(θ) of eq. (9) on the full box.

    K at the cell's vertices is Σ α_i K_i with α of eq. (8) of the full box, enclosed; the
    plant's matrices are enclosed at the cell's vertices (the cell's own LPVModel).
    """
    p = model.polytope
    lo, hi = np.asarray(p.lower, float), np.asarray(p.upper, float)
    q = len(p.names)
    Kiv = np.asarray(K, dtype=float)
    c_lo, c_hi = np.asarray(lower, float), np.asarray(upper, float)
    if np.array_equal(c_lo, lo) and np.array_equal(c_hi, hi):
        sub = model
    else:
        sub = replace(model, polytope=Polytope(p.names, c_lo, c_hi), _enclosures={})
    verts = sub.polytope.vertices
    K_cell = np.empty((len(verts), *Kiv.shape[1:]), dtype=object)
    for v, point in enumerate(verts):
        alpha = _interval_alpha(point, lo, hi, range(q))
        acc = np.empty(Kiv.shape[1:], dtype=object)
        acc[...] = IV.mpf(0)
        for a, Ki in zip(alpha, Kiv, strict=True):
            acc = acc + np.vectorize(lambda x, a=a: a * IV.mpf(float(x)), otypes=[object])(Ki)
        K_cell[v] = acc
    loop = closed_loop_bernstein(sub, K_cell, matrices=matrices, arithmetic="interval")
    # P at the cell's vertices over S: the cell corners in S, other coordinates irrelevant.
    S = list(depends)
    corners = []
    for b in range(2 ** len(S)):
        point = c_lo.copy()
        for j, k in enumerate(S):
            if (b >> j) & 1:
                point[k] = c_hi[k]
        corners.append(_interval_alpha(point, lo, hi, S))
    return Piece(c_lo, c_hi, loop, np.array(corners, dtype=object).reshape(2 ** len(S), -1))


def cell_P(ops: Any, weights: np.ndarray, P: Sequence[Any], *, floats: bool) -> list[Any]:
    """P at a cell's vertices, Σ_b w[b', b] P_b, in ``ops`` (float weights for the solver)."""
    out = []
    for row in weights:
        acc: Any = None
        for w, Pb in zip(row, P, strict=True):
            wv: Any = (
                float(mid_rad(np.array([w], dtype=object))[0][0])
                if floats
                else _ball_of_interval(w)
            )
            term = Pb * wv
            acc = term if acc is None else acc + term
        out.append(acc)
    return out
