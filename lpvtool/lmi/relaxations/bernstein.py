"""Tensor Bernstein forms of matrix polynomials on the parameter box.

With λ_k = (θ_k − θ_k,lower)/(θ̄_k − θ_k,lower) ∈ [0, 1] the normalised coordinates, a
matrix polynomial of degree ≤ d_k in each θ_k is written

    F(θ) = Σ_c B^d_c(λ) F_c,    B^d_c(λ) = Π_k C(d_k, c_k) λ_k^{c_k} (1 − λ_k)^{d_k − c_k},

with one matrix coefficient F_c per multi-index 0 ≤ c ≤ d (an array of shape
(d_1+1, …, d_q+1, r, c)).  The basis is ≥ 0 on the box and sums to 1, so

    F_c ≺ 0 for every c   ⟹   F(θ) ≺ 0 on the whole box            (B1)

(Garloff 1986; the matrix version is the "Bernstein relaxation" of
Sanchez-Peña and Sznaier 1998, ch. 9; Scherer 2006 surveys the relaxations of
parameter-dependent LMIs and why refining them converges).  The identities used:

- **Degree 1 = vertices.** The interpolation weights of eq. (8) are
  α_i(θ) = Π_k b_{i_k}(λ_k) with b_0 = 1 − λ, b_1 = λ: the degree-(1, …, 1) basis.
  A multi-affine matrix (eq. 7) has its vertex values as coefficients, vertex i at
  the multi-index of its bits (θ_1 ↔ the first axis).
- **Products.** B^m_a B^n_b = [C(m, a) C(n, b) / C(m+n, a+b)] B^{m+n}_{a+b} per axis, so
  (F G)_c = Σ_{a+b=c} Π_k [C(m_k, a_k) C(n_k, b_k)/C(m_k+n_k, c_k)] F_a G_b.      (B2)
- **Degree elevation** by k along an axis of degree d:
  F'_i = Σ_j [C(d, j) C(k, i−j) / C(d+k, i)] F_j,                                (B3)
  a convex combination; the polynomial is unchanged and the coefficients' hull shrinks
  towards the range of F (Prautzsch, Boehm and Paluszny 2002, ch. 6).
- **Power basis.** λ^j = Σ_{i ≥ j} [C(i, j)/C(d, j)] B^d_i.                        (B4)

For the closed loop of Lemma 3.1 and Theorem 3.2 (see :func:`closed_loop_bernstein`):

- multi-affine plant, B (or D) depending on θ: A_cl(θ) = A(θ) − B(θ)K(θ) has degree ≤ 2
  per coordinate; by (B2) its coefficient at c ∈ {0, 1, 2}^q is the mean of the
  G_ij = A_i − B_i K_j over the 2^{m(c)} ordered pairs with i + j = c (m(c) = number of
  ones in c).  That is G_ii when c = 2i, and otherwise a mean of sums G_ij + G_ji, so
  the Tanaka–Ikeda–Wang pairwise conditions imply (B1): the relaxation is never more
  conservative, with 3^q LMIs instead of 2^{q−1}(2^q + 1).
- rational plant with one common denominator d(θ) of one sign (Remark 2.1.1): d·A_cl,
  d·B_w, d·(C − D K), d·D_w are polynomials of degree ≤ 2; every LMI of lpvtool is
  affine in the data, F(Q; X) = L(Q; X) + F_0, so d F(Q; X(θ)) = Σ_c B_c(λ) d_c F(Q; X_c)
  with X_c = (d X)_c / d_c.  All d_c have the sign of d (they are convex combinations of
  its vertex values), so F(Q; X_c) ≺ 0 for every c proves F ≺ 0 on the box, and X_c is
  a convex combination of the G_ij with weights ∝ d_i: the all-pairs conditions imply it.

- polynomial plant (``PlantCoordinates.kind == "polynomial"``: rational coefficients,
  degree d_k in θ_k, as the zoh discretisation's interpolants): the exact Bernstein
  coefficients of each matrix at degree d come from its power form in λ by (B4)
  (:func:`from_exact`), and A_cl = A − B K(θ) (degree d_k + 1) by (B2), (B3); the same
  theorem (B1) applies.  On a cell the controller is the box's K(θ) restricted exactly
  to the cell by de Casteljau (:mod:`lpvtool.lmi.relaxations.subdivide`).

Coefficients are computed in one of three arithmetics: ``float`` (float64, for the
solver), ``exact`` (:class:`fractions.Fraction`, from the model's exact reading) and ``interval``
(:mod:`lpvtool.numerics.intervals`, for rigorous verification: every weight of (B2)–(B4) is an
enclosed rational, so the interval coefficients contain the exact ones).

References: J. Garloff, "Convergent bounds for the range of multivariate polynomials",
Interval Mathematics 1985, LNCS 212 (1986); R. S. Sánchez-Peña and M. Sznaier, *Robust
Systems Theory and Applications*, Wiley (1998); C. W. Scherer, "LMI relaxations in robust
control", European J. Control 12 (2006); K. Tanaka, T. Ikeda and H. O. Wang, IEEE TFS 6 (1998).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from math import comb
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from lpvtool.errors import ModelError
from lpvtool.lmi.data import EnclosedPairs, remainder_widening, widen
from lpvtool.lmi.families import LoopData
from lpvtool.lmi.relaxations.conditions import ConditionChoice, n_coefficients, polynomial_degree
from lpvtool.numerics.intervals import IV, IV_OPS, enclose, is_interval, mid_rad
from lpvtool.plant.model import LPVModel, common_coordinates

if TYPE_CHECKING:
    import sympy

__all__ = [
    "Arithmetic",
    "BernsteinForm",
    "BernsteinLoop",
    "ClosedLoopForms",
    "bernstein_basis",
    "bernstein_data",
    "closed_loop_bernstein",
    "closed_loop_forms",
    "coefficient_pairs",
    "constant_form",
    "from_power_coefficients",
    "from_exact",
    "from_sympy",
    "from_vertex_values",
    "loop_from_forms",
    "n_coefficients",
    "normalised_coordinates",
]

Arithmetic = Literal["float", "exact", "interval"]


def _scalar(arithmetic: Arithmetic) -> Callable[[Fraction], Any]:
    """The exact rational p/q as a scalar of ``arithmetic`` (enclosed for intervals)."""
    if arithmetic == "float":
        return lambda f: f.numerator / f.denominator
    if arithmetic == "exact":
        return lambda f: f
    return lambda f: IV.mpf(f.numerator) / IV.mpf(f.denominator)


def _convert(values: Any, arithmetic: Arithmetic) -> np.ndarray:
    """An array of data in ``arithmetic``: floats are exact binary numbers in every one."""
    arr = np.asarray(values)
    if arithmetic == "float":
        if arr.dtype == object:
            raise ValueError("float arithmetic needs float data; use to_float() first")
        return np.asarray(arr, dtype=float)
    if arr.dtype != object:
        if arithmetic == "interval":
            return np.asarray(IV_OPS.const(np.asarray(arr, dtype=float)), dtype=object)
        flat = [Fraction(float(x)) for x in np.asarray(arr, dtype=float).ravel()]
        return np.array(flat, dtype=object).reshape(arr.shape)
    return arr


def _elevation_matrix(d: int, k: int) -> list[list[Fraction]]:
    """(B3): E[i][j] = C(d, j) C(k, i − j) / C(d + k, i)."""
    return [
        [
            Fraction(comb(d, j) * comb(k, i - j), comb(d + k, i))
            if 0 <= i - j <= k
            else Fraction(0)
            for j in range(d + 1)
        ]
        for i in range(d + k + 1)
    ]


def _apply_along_axis(
    coeffs: np.ndarray, axis: int, M: list[list[Fraction]], arith: Arithmetic
) -> np.ndarray:
    """Σ_j M[i][j] coeffs[..., j, ...] along ``axis`` (a linear map on one coordinate)."""
    to = _scalar(arith)
    moved = np.moveaxis(coeffs, axis, 0)
    rows = []
    for row in M:
        acc: Any = None
        for w, slab in zip(row, moved, strict=True):
            if w == 0:
                continue
            term = slab * to(w) if w != 1 else slab
            acc = term if acc is None else acc + term
        rows.append(acc if acc is not None else moved[0] * to(Fraction(0)))
    return np.moveaxis(np.stack(rows), 0, axis)


@dataclass(frozen=True)
class BernsteinForm:
    """A matrix polynomial on the box in the tensor Bernstein basis.

    ``coefficients`` has shape (d_1+1, …, d_q+1, rows, cols): F_c at index c.  Its dtype
    is float for ``arithmetic == "float"``, else object (Fractions, or intervals).
    """

    coefficients: np.ndarray
    arithmetic: Arithmetic = "float"

    def __post_init__(self) -> None:
        if self.coefficients.ndim < 2:
            raise ValueError("Bernstein coefficients need at least the two matrix axes")
        if self.arithmetic == "float" and self.coefficients.dtype == object:
            raise ValueError("float arithmetic needs a float coefficient array")

    @property
    def q(self) -> int:
        """Number of coordinates."""
        return self.coefficients.ndim - 2

    @property
    def degree(self) -> tuple[int, ...]:
        """Degree d_k per coordinate."""
        return tuple(s - 1 for s in self.coefficients.shape[:-2])

    @property
    def shape(self) -> tuple[int, int]:
        """Shape of the matrix."""
        return (self.coefficients.shape[-2], self.coefficients.shape[-1])

    def indices(self) -> Iterator[tuple[int, ...]]:
        """Multi-indices c in C order (the last coordinate fastest)."""
        return iter(np.ndindex(*self.coefficients.shape[:-2]))

    def coefficient(self, c: Sequence[int]) -> np.ndarray:
        """F_c."""
        return np.asarray(self.coefficients[tuple(c)])

    def elevate(self, by: int | Sequence[int]) -> BernsteinForm:
        """The same polynomial at degree d_k + by_k, by (B3)."""
        ks = [by] * self.q if isinstance(by, int) else list(by)
        if len(ks) != self.q or any(k < 0 for k in ks):
            raise ValueError(f"elevation {by} does not fit degree {self.degree}")
        out = self.coefficients
        for axis, (d, k) in enumerate(zip(self.degree, ks, strict=True)):
            if k:
                out = _apply_along_axis(out, axis, _elevation_matrix(d, k), self.arithmetic)
        return BernsteinForm(out, self.arithmetic)

    def elevate_to(self, degree: Sequence[int]) -> BernsteinForm:
        """The same polynomial at a higher ``degree`` (each d_k ≤ degree_k)."""
        by = [t - d for t, d in zip(degree, self.degree, strict=True)]
        if any(k < 0 for k in by):
            raise ValueError(f"cannot lower degree {self.degree} to {tuple(degree)}")
        return self.elevate(by)

    def _common(self, other: BernsteinForm) -> tuple[BernsteinForm, BernsteinForm]:
        if other.q != self.q or other.arithmetic != self.arithmetic:
            raise ValueError("forms on different boxes or in different arithmetics")
        top = [max(a, b) for a, b in zip(self.degree, other.degree, strict=True)]
        return self.elevate_to(top), other.elevate_to(top)

    def __add__(self, other: BernsteinForm) -> BernsteinForm:
        a, b = self._common(other)
        return BernsteinForm(a.coefficients + b.coefficients, self.arithmetic)

    def __sub__(self, other: BernsteinForm) -> BernsteinForm:
        a, b = self._common(other)
        return BernsteinForm(a.coefficients - b.coefficients, self.arithmetic)

    def __matmul__(self, other: BernsteinForm) -> BernsteinForm:
        """The matrix product F G, by (B2); degrees add."""
        if other.q != self.q or other.arithmetic != self.arithmetic:
            raise ValueError("forms on different boxes or in different arithmetics")
        m, n = self.degree, other.degree
        top = tuple(a + b for a, b in zip(m, n, strict=True))
        to = _scalar(self.arithmetic)
        rows, cols = self.shape[0], other.shape[1]
        out: dict[tuple[int, ...], Any] = {}
        for a in self.indices():
            Fa = self.coefficients[a]
            for b in other.indices():
                c = tuple(x + y for x, y in zip(a, b, strict=True))
                w = Fraction(1)
                for mk, nk, ak, bk in zip(m, n, a, b, strict=True):
                    w *= Fraction(comb(mk, ak) * comb(nk, bk), comb(mk + nk, ak + bk))
                term = np.dot(Fa, other.coefficients[b])
                term = term * to(w) if w != 1 else term
                out[c] = term if c not in out else out[c] + term
        dtype = float if self.arithmetic == "float" else object
        coeffs = np.empty((*[d + 1 for d in top], rows, cols), dtype=dtype)
        for c, v in out.items():
            coeffs[c] = v
        return BernsteinForm(coeffs, self.arithmetic)

    def scaled(self, factor: Any) -> BernsteinForm:
        """Multiply by a scalar: factor · F, for a scalar of the same arithmetic."""
        return BernsteinForm(self.coefficients * factor, self.arithmetic)

    def to_float(self) -> BernsteinForm:
        """Float coefficients: the midpoints of intervals, or the nearest floats of rationals."""
        if self.arithmetic == "float":
            return self
        if self.arithmetic == "interval":
            return BernsteinForm(mid_rad(self.coefficients)[0], "float")
        vals = np.vectorize(float, otypes=[float])(self.coefficients)
        return BernsteinForm(np.asarray(vals, dtype=float), "float")

    def hull(self) -> tuple[np.ndarray, np.ndarray]:
        """Entrywise min and max of the (float) coefficients: they enclose F on the box."""
        flat = self.to_float().coefficients.reshape(-1, *self.shape)
        return flat.min(axis=0), flat.max(axis=0)

    def evaluate(self, lam: Sequence[float] | np.ndarray) -> np.ndarray:
        """Σ_c B_c(λ) F_c in float64 at λ ∈ [0, 1]^q (from the float coefficients)."""
        lam = np.asarray(lam, dtype=float).reshape(self.q)
        out = self.to_float().coefficients
        for d, x in zip(self.degree, lam, strict=True):
            basis = np.array([comb(d, i) * x**i * (1 - x) ** (d - i) for i in range(d + 1)])
            out = np.tensordot(basis, out, axes=(0, 0))
        return np.asarray(out)


def bernstein_basis(degree: Sequence[int], lam: Sequence[float] | np.ndarray) -> np.ndarray:
    """The tensor Bernstein basis B^d_c(λ) for every c, shape (d_1+1, …, d_q+1)."""
    out = np.ones(())
    for d, x in zip(degree, np.asarray(lam, dtype=float).ravel(), strict=True):
        b = np.array([comb(d, i) * x**i * (1 - x) ** (d - i) for i in range(d + 1)])
        out = np.multiply.outer(out, b)
    return out


def normalised_coordinates(lower: np.ndarray, upper: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """λ = (θ − lower)/(upper − lower), the coordinates of the basis (shape of θ)."""
    lo, hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    return (np.asarray(theta, dtype=float) - lo) / (hi - lo)


def _bits(i: int, q: int) -> tuple[int, ...]:
    """The multi-index of vertex i (0-based, eq. (8) order: bit k is coordinate k)."""
    return tuple((i >> k) & 1 for k in range(q))


def from_vertex_values(values: Any, *, arithmetic: Arithmetic = "float") -> BernsteinForm:
    """The multi-affine matrix function with these vertex values (shape (2^q, r, c)).

    Its degree-(1, …, 1) Bernstein coefficients are the vertex values (eq. 8).
    """
    vals = _convert(values, arithmetic)
    N = vals.shape[0]
    q = N.bit_length() - 1
    if N != 2**q or vals.ndim != 3:
        raise ValueError(f"vertex values need shape (2^q, r, c), got {vals.shape}")
    coeffs = np.empty((*([2] * q), *vals.shape[1:]), dtype=vals.dtype)
    for i in range(N):
        coeffs[_bits(i, q)] = vals[i]
    return BernsteinForm(coeffs, arithmetic)


def constant_form(matrix: Any, q: int, *, arithmetic: Arithmetic = "float") -> BernsteinForm:
    """A constant matrix as a degree-0 form in q coordinates (it elevates to itself)."""
    m = _convert(
        np.atleast_2d(np.asarray(matrix, dtype=object if arithmetic != "float" else float)),
        arithmetic,
    )
    return BernsteinForm(m.reshape((1,) * q + m.shape), arithmetic)


def from_power_coefficients(coeffs: Any, *, arithmetic: Arithmetic = "float") -> BernsteinForm:
    """From power-basis coefficients a_j of Σ_j a_j λ^j (shape (d+1…, r, c)), by (B4)."""
    out = _convert(coeffs, arithmetic)
    for axis, size in enumerate(out.shape[:-2]):
        d = size - 1
        M = [
            [Fraction(comb(i, j), comb(d, j)) if j <= i else Fraction(0) for j in range(d + 1)]
            for i in range(d + 1)
        ]
        out = _apply_along_axis(out, axis, M, arithmetic)
    return BernsteinForm(out, arithmetic)


def from_sympy(
    matrix: sympy.MatrixBase,
    symbols: Sequence[sympy.Symbol],
    lower: Sequence[float],
    upper: Sequence[float],
    *,
    degree: Sequence[int] | None = None,
) -> BernsteinForm:
    """Exact Bernstein form of a polynomial sympy matrix on the box (rational coefficients).

    θ_k = lower_k + (upper_k − lower_k) λ_k is substituted exactly (the bounds are read as
    their exact binary values).  ``degree`` defaults to the largest degree of each θ_k.
    """
    import sympy

    lam = sympy.symbols(f"lam0:{len(symbols)}")
    sub = {
        s: sympy.Rational(float(lo)) + (sympy.Rational(float(hi)) - sympy.Rational(float(lo))) * x
        for s, lo, hi, x in zip(symbols, lower, upper, lam, strict=True)
    }
    polys = []
    for e in matrix:
        expr = sympy.expand(sympy.Expr.xreplace(e, sub))
        if not expr.is_polynomial(*lam):
            raise ModelError(f"{e} is not a polynomial in {', '.join(map(str, symbols))}")
        polys.append(sympy.Poly(expr, *lam))
    if degree is None:
        degree = [max((p.degree(x) for p in polys), default=0) for x in lam]
    rows, cols = matrix.shape
    power = np.empty((*[d + 1 for d in degree], rows, cols), dtype=object)
    power[...] = Fraction(0)
    for k, p in enumerate(polys):
        for monom, coef in p.terms():
            if any(e > d for e, d in zip(monom, degree, strict=True)):
                raise ModelError(f"{matrix[k]} has a degree above {tuple(degree)}")
            if not coef.is_Rational:
                raise ModelError(f"{matrix[k]} has the irrational coefficient {coef}")
            power[(*monom, k // cols, k % cols)] = Fraction(int(coef.p), int(coef.q))
    return from_power_coefficients(power, arithmetic="exact")


def from_exact(
    entries: Sequence[Any],
    shape: tuple[int, int],
    lower: Sequence[float],
    upper: Sequence[float],
    *,
    degree: Sequence[int] | None = None,
) -> BernsteinForm:
    """Exact Bernstein form of a polynomial matrix read exactly (python-flint) on the box.

    ``entries`` are :class:`lpvtool.numerics.exact.Exact` values, row-major. As
    :func:`from_sympy`: θ_k = lower_k + (upper_k − lower_k) λ_k is substituted exactly
    (the bounds read as their exact binary values), by flint's polynomial composition.
    """
    import flint

    q = len(lower)
    polys = []
    for e in entries:
        if e.used() - set(e.parameters) or not e.den.is_constant():
            raise ModelError(f"{e} is not a polynomial in {', '.join(e.parameters)}")
        gens = e.num.context().gens()
        sub = [
            flint.fmpq(*Fraction(float(lo)).as_integer_ratio())
            + flint.fmpq(*(Fraction(float(hi)) - Fraction(float(lo))).as_integer_ratio()) * g
            for g, lo, hi in zip(gens[:q], lower, upper, strict=True)
        ]
        polys.append(e.num.compose(*sub, *gens[q:]) / e.den.leading_coefficient())
    if degree is None:
        degree = [
            max((max((m[k] for m in p.monoms()), default=0) for p in polys), default=0)
            for k in range(q)
        ]
    rows, cols = shape
    power = np.empty((*[d + 1 for d in degree], rows, cols), dtype=object)
    power[...] = Fraction(0)
    for k, p in enumerate(polys):
        for monom, coef in zip(p.monoms(), p.coeffs(), strict=True):
            if any(x > d for x, d in zip(monom[:q], degree, strict=True)):
                raise ModelError(f"{entries[k]} has a degree above {tuple(degree)}")
            power[(*monom[:q], k // cols, k % cols)] = Fraction(int(coef.p), int(coef.q))
    return from_power_coefficients(power, arithmetic="exact")


@dataclass(frozen=True)
class BernsteinLoop:
    """Closed-loop data per Bernstein multi-index: the LMI at c is F(Q; data[c]) ≺ 0.

    ``data[k]`` belongs to ``indices[k]``; ``denominator`` holds the coefficients d_c of
    the common positive (or negative) denominator in the rational case (None otherwise),
    by which the data were divided.
    """

    degree: tuple[int, ...]
    elevation: tuple[int, ...]
    indices: tuple[tuple[int, ...], ...]
    data: tuple[LoopData, ...]
    arithmetic: Arithmetic
    denominator: tuple[Any, ...] | None = None

    @property
    def n_lmis(self) -> int:
        """Number of coefficient LMIs, Π_k (d_k + 1)."""
        return len(self.indices)

    def as_mapping(self) -> dict[tuple[int, int], LoopData]:
        """Data keyed (k, k) for :func:`~lpvtool.lmi.conic.solve.solve_lmi`, one term each."""
        return {(k, k): d for k, d in enumerate(self.data)}

    def terms(self) -> tuple[tuple[tuple[int, int], ...], ...]:
        """One LMI per coefficient."""
        return tuple(((k, k),) for k in range(self.n_lmis))

    def denominator_float(self) -> np.ndarray:
        """The d_c as floats (midpoints of intervals); ones when there is no denominator."""
        if self.denominator is None:
            return np.ones(self.n_lmis)
        return np.array([_to_float_scalar(d) for d in self.denominator])

    def to_float(self) -> BernsteinLoop:
        """Float data (interval midpoints), what the solver sees."""
        if self.arithmetic == "float":
            return self

        def f(x: np.ndarray) -> np.ndarray:
            if not x.size:
                return np.zeros(x.shape)
            if self.arithmetic == "interval":  # the midpoints, one precision context
                return mid_rad(x)[0]
            return np.asarray(np.vectorize(_to_float_scalar, otypes=[float])(x), dtype=float)

        data = tuple(LoopData(f(d.A), f(d.Bw), f(d.C), f(d.Dw)) for d in self.data)
        den = (
            tuple(float(x) for x in self.denominator_float())
            if self.denominator is not None
            else None
        )
        return BernsteinLoop(self.degree, self.elevation, self.indices, data, "float", den)


def _to_float_scalar(x: Any) -> float:
    """A float near x: the midpoint of an interval, the nearest float of a rational."""
    if is_interval(x):
        return float(mid_rad(np.array([x], dtype=object))[0][0])
    return float(x)


def _vertex_values(model: LPVModel, name: str, arithmetic: Arithmetic) -> np.ndarray:
    """Matrix ``name`` at every vertex, (N, r, c), in ``arithmetic``."""
    if arithmetic == "float":
        return model.at_vertices(name)
    if arithmetic == "interval":
        return np.stack(model.enclose_at_vertices(name)).astype(object)
    shape = model.shape(name)
    out = np.empty((model.polytope.n_vertices, *shape), dtype=object)
    if model.exact is not None:  # the exact reading: d(θ_i) as Fractions
        entries = np.array(model.exact[name], dtype=object).reshape(shape)
        for i, v in enumerate(model.polytope.vertices):
            for (r, c), e in np.ndenumerate(entries):
                try:
                    out[i, r, c] = e.value_at(v)
                except ValueError:
                    raise ModelError(
                        f"{name}[{r}][{c}] = {e} is not rational at vertex {i + 1}: use intervals"
                    ) from None
        return out
    import sympy

    mat = model.matrices[name]
    for i, v in enumerate(model.polytope.vertices):
        sub = {s: sympy.Rational(float(x)) for s, x in zip(model.symbols, v, strict=True)}
        for (r, c), e in np.ndenumerate(np.array(mat.tolist(), dtype=object)):
            val = e.xreplace(sub)
            if not val.is_Rational:
                raise ModelError(
                    f"{name}[{r}][{c}] = {e} is not rational at vertex {i + 1}: use intervals"
                )
            out[i, r, c] = Fraction(int(val.p), int(val.q))
    return out


def _denominator_values(model: LPVModel, d: Any, arithmetic: Arithmetic) -> np.ndarray:
    """d(θ_i) at every vertex, as (N, 1, 1); d is sympy, or the model's exact reading."""
    vals: list[Any] = []
    if hasattr(d, "value_at"):  # lpvtool.numerics.exact.Exact: d(θ_i) is rational
        to = _scalar(arithmetic)
        vals = [to(d.value_at(v)) for v in model.polytope.vertices]
        return np.array(vals, dtype=float if arithmetic == "float" else object).reshape(-1, 1, 1)
    for v in model.polytope.vertices:
        if arithmetic == "interval":
            vals.append(
                enclose(d, {s: IV.mpf(float(x)) for s, x in zip(model.symbols, v, strict=True)})
            )
        else:
            import sympy

            exact = d.xreplace(
                {s: sympy.Rational(float(x)) for s, x in zip(model.symbols, v, strict=True)}
            )
            vals.append(
                float(exact) if arithmetic == "float" else Fraction(int(exact.p), int(exact.q))
            )
    return np.array(vals, dtype=float if arithmetic == "float" else object).reshape(-1, 1, 1)


def _divide(x: np.ndarray, d: Any) -> np.ndarray:
    return np.asarray(x / d) if x.size else x


@dataclass(frozen=True)
class ClosedLoopForms:
    """The closed-loop data of Lemma 3.1 / Theorem 3.2 as Bernstein forms on the whole box.

    ``parts`` maps "A", "Bw", "C", "Dw" to the form of A_cl = A − B K(θ), B_w,
    C_cl = C − D K(θ), D_w (multiplied by the common denominator d in the rational
    case; None for the matrices the test does not use); ``denominator`` is the form of
    d (None for a multi-affine plant).  All share one degree, ``degree``.  ``widening``
    is the model's remainder as entrywise bounds on the closed-loop data
    (:func:`lpvtool.lmi.data.remainder_widening`), added to every interval coefficient of
    the parts used: the weights B_c(λ) d_c / d(θ) are ≥ 0 and sum to 1 on every cell.
    """

    parts: Mapping[str, BernsteinForm | None]
    denominator: BernsteinForm | None
    shapes: Mapping[str, tuple[int, int]]
    degree: tuple[int, ...]
    arithmetic: Arithmetic
    widening: LoopData | None = None


def _exact_to(form: BernsteinForm, arithmetic: Arithmetic) -> BernsteinForm:
    """An exact form in ``arithmetic`` (each rational enclosed, for intervals)."""
    if arithmetic == "exact":
        return form
    to = _scalar(arithmetic)
    flat = [to(x) for x in form.coefficients.ravel()]
    dtype = float if arithmetic == "float" else object
    return BernsteinForm(np.array(flat, dtype=dtype).reshape(form.coefficients.shape), arithmetic)


def _polynomial_forms(
    model: LPVModel,
    K: np.ndarray | None,
    matrices: Sequence[str],
    arithmetic: Arithmetic,
    gain: BernsteinForm | None,
) -> ClosedLoopForms:
    """:func:`closed_loop_forms` of a polynomial plant: exact coefficients at its degree."""
    degree = polynomial_degree(model, matrices)
    if degree is None or model.exact is None:
        raise ModelError("no Bernstein form: the matrices are not polynomial with rational entries")
    n = len(model.states)
    shapes = {
        "A": (n, n),
        "B": (n, len(model.inputs)),
        "Bw": (n, len(model.disturbances)),
        "C": (len(model.outputs), n),
        "D": (len(model.outputs), len(model.inputs)),
        "Dw": (len(model.outputs), len(model.disturbances)),
    }
    lo = [float(x) for x in model.polytope.lower]
    hi = [float(x) for x in model.polytope.upper]

    def form(name: str) -> BernsteinForm | None:
        if name not in matrices:
            return None
        assert model.exact is not None
        exact = from_exact(model.exact[name], shapes[name], lo, hi, degree=degree)
        return _exact_to(exact, arithmetic)

    K_form = gain
    if K is not None and K_form is None:
        K_form = from_vertex_values(K, arithmetic=arithmetic)
    top = [d + (1 if K is not None else 0) for d in degree]

    def closed(plant: BernsteinForm | None, g: BernsteinForm | None) -> BernsteinForm | None:
        if plant is None:
            return None
        if g is None or K_form is None:
            return plant.elevate_to(top)
        return plant.elevate_to(top) - (g @ K_form).elevate_to(top)

    parts = {
        "A": closed(form("A"), form("B")),
        "Bw": closed(form("Bw"), None),
        "C": closed(form("C"), form("D")),
        "Dw": closed(form("Dw"), None),
    }
    out_shapes = {k: shapes[k] for k in ("A", "Bw", "C", "Dw")}
    widening = remainder_widening(model, K) if arithmetic == "interval" else None
    return ClosedLoopForms(parts, None, out_shapes, tuple(top), arithmetic, widening)


def closed_loop_forms(
    model: LPVModel,
    K: np.ndarray | None,
    *,
    matrices: Sequence[str] = ("A", "B"),
    arithmetic: Arithmetic = "interval",
    gain: BernsteinForm | None = None,
) -> ClosedLoopForms:
    """The numerators (and denominator) of :func:`closed_loop_bernstein`, not elevated.

    ``gain`` (polynomial plants only) is the form of K(θ) on the model's box when it is
    not the multi-affine interpolation of ``K`` there (a cell of a larger box); ``K``
    still bounds |K(θ)| for the remainder's widening.

    Raises
    ------
    ModelError
        If the named matrices are neither multi-affine, nor rational with one common
        denominator of one sign, nor polynomial with rational coefficients.
    """
    q = len(model.symbols)
    coords = common_coordinates(model, matrices)
    if coords.kind == "polynomial":
        return _polynomial_forms(model, K, matrices, arithmetic, gain)
    if coords.kind == "none":
        raise ModelError(f"no Bernstein form: {coords.reason}")
    n = len(model.states)
    d_vert = (
        _denominator_values(model, coords.dependence.denominator, arithmetic)
        if coords.kind == "beta"
        else None
    )

    def form(name: str) -> BernsteinForm | None:
        if name not in matrices:
            return None
        vals = _vertex_values(model, name, arithmetic)
        if d_vert is not None:
            vals = vals * d_vert  # the numerator N(θ_i) = d(θ_i) M(θ_i), multi-affine
        return from_vertex_values(vals, arithmetic=arithmetic)

    K_form = from_vertex_values(K, arithmetic=arithmetic) if K is not None else None
    top = [2 if K is not None else 1] * q

    def closed(plant: BernsteinForm | None, gain: BernsteinForm | None) -> BernsteinForm | None:
        if plant is None:
            return None
        if gain is None or K_form is None:
            return plant.elevate_to(top)
        return plant.elevate_to(top) - (gain @ K_form).elevate_to(top)

    parts = {
        "A": closed(form("A"), form("B")),
        "Bw": closed(form("Bw"), None),
        "C": closed(form("C"), form("D")),
        "Dw": closed(form("Dw"), None),
    }
    den = (
        from_vertex_values(d_vert, arithmetic=arithmetic).elevate_to(top)
        if d_vert is not None
        else None
    )
    shapes = {
        "A": (n, n),
        "Bw": (n, len(model.disturbances)),
        "C": (len(model.outputs), n),
        "Dw": (len(model.outputs), len(model.disturbances)),
    }
    widening = remainder_widening(model, K) if arithmetic == "interval" else None
    return ClosedLoopForms(parts, den, shapes, tuple(top), arithmetic, widening)


def loop_from_forms(forms: ClosedLoopForms, elevation: Sequence[int]) -> BernsteinLoop:
    """The coefficient LMIs' data of ``forms`` elevated by ``elevation``, by (B3).

    The data at c are the coefficients, divided by the denominator's d_c in the rational
    case (each d_c checked to have one strict sign in interval arithmetic).
    """
    ks = tuple(int(k) for k in elevation)
    arithmetic = forms.arithmetic
    parts = {k: (v.elevate(ks) if v is not None else None) for k, v in forms.parts.items()}
    den = forms.denominator.elevate(ks) if forms.denominator is not None else None
    degree = tuple(t + k for t, k in zip(forms.degree, ks, strict=True))
    indices = tuple(np.ndindex(*[d + 1 for d in degree]))
    zero = 0.0 if arithmetic == "float" else (Fraction(0) if arithmetic == "exact" else IV.mpf(0))
    fields = ("A", "Bw", "C", "Dw")
    dens: list[Any] = []
    data = []
    for c in indices:
        dc = den.coefficients[c][0, 0] if den is not None else None
        if dc is not None:
            if arithmetic == "interval" and not (dc > 0 or dc < 0):
                raise ModelError(f"the denominator's Bernstein coefficient at {c} may be 0")
            dens.append(dc)
        values = []
        for key in fields:
            f = parts[key]
            if f is None:
                arr = np.empty(forms.shapes[key], dtype=float if arithmetic == "float" else object)
                arr[...] = zero
                values.append(arr)
                continue
            v = np.asarray(f.coefficients[c])
            values.append(_divide(v, dc) if dc is not None else v)
        data.append(LoopData(*values))
    if arithmetic == "interval" and forms.widening is not None:
        used = tuple(f for f in fields if parts[f] is not None)
        data = [widen(d, forms.widening, used) for d in data]
    return BernsteinLoop(
        degree, ks, indices, tuple(data), arithmetic, tuple(dens) if den is not None else None
    )


def closed_loop_bernstein(
    model: LPVModel,
    K: np.ndarray | None,
    *,
    matrices: Sequence[str] = ("A", "B"),
    elevate: int | Sequence[int] = 0,
    arithmetic: Arithmetic = "interval",
) -> BernsteinLoop:
    """Bernstein coefficients of the closed-loop data of Lemma 3.1 / Theorem 3.2.

    A_cl = A − B K(θ), B_w, C_cl = C − D K(θ), D_w with K(θ) = Σ α_i K_i (eq. 9), each of
    degree ≤ 2 per coordinate (1 for the open loop, ``K`` None), elevated by ``elevate``.
    ``matrices`` are the plant matrices the test uses: (A, B) for QS and the LQ bound, all
    six for the L2 gain.  They must be multi-affine, or rational with one common
    denominator of one sign (Remark 2.1.1), in which case the data at c are (d X)_c / d_c;
    the fields of the matrices not named are zero.

    Raises
    ------
    ModelError
        If the named matrices are neither (no finite Bernstein relaxation applies).
    """
    q = len(model.symbols)
    ks = (elevate,) * q if isinstance(elevate, int) else tuple(int(k) for k in elevate)
    if len(ks) != q or any(k < 0 for k in ks):
        raise ValueError(f"the elevation must be ≥ 0, one per parameter ({q}), got {elevate}")
    forms = closed_loop_forms(model, K, matrices=matrices, arithmetic=arithmetic)
    return loop_from_forms(forms, ks)


LoopPairs = Mapping[tuple[int, int], LoopData]


def bernstein_data(
    model: LPVModel, K: np.ndarray | None, choices: Sequence[ConditionChoice]
) -> dict[tuple[str, ...], tuple[LoopPairs, LoopPairs]]:
    """(float data, interval enclosures) of the Bernstein coefficients the choices use.

    On the model's whole box: a model with cells (``model.cells``) goes through
    :func:`lpvtool.lmi.relaxations.cells.coefficient_data` instead.

    Keyed by the choice's plant matrices (each computed once), and by (k, k) inside, for
    the terms ((k, k),) of a ``bernstein`` choice.  The enclosures come from the interval
    enclosures of the vertex data with every weight enclosed too; the solver sees their
    midpoints.
    """
    out: dict[tuple[str, ...], tuple[LoopPairs, LoopPairs]] = {}
    for c in choices:
        if c.kind == "bernstein" and c.coordinates.matrices not in out:
            loop = closed_loop_bernstein(
                model,
                K,
                matrices=c.coordinates.matrices,
                elevate=c.elevation,
                arithmetic="interval",
            )
            enclosed = EnclosedPairs(loop.as_mapping())  # float64 intervals converted once
            out[c.coordinates.matrices] = (loop.to_float().as_mapping(), enclosed)
    return out


def coefficient_pairs(
    vertices: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[tuple[tuple[int, int], ...], ...]:
    """The vertex pairs of each degree-2 coefficient of Σ_ij α_i(θ) α_j(θ) X_ij, by (B2).

    With α_i = Π_k b_{i_k}(λ_k) (degree 1, vertex i at the multi-index of its bits),
    α_i α_j = Π_k [C(1, i_k) C(1, j_k) / C(2, c_k)] B²_c with c = i + j: the weight is
    2^{−m(c)} for every ordered pair with i + j = c (m(c) = the number of ones in c),
    and those pairs are 2^{m(c)}.  So the coefficient at c is the mean of X_ij over
    them, and for X_ij affine in its data, "the sum over each group ≺ 0" is the
    Bernstein condition (B1) for the quadratic form in α: one LMI per c ∈ {0, 1, 2}^q,
    each a positive combination of the pairwise (Tanaka–Ikeda–Wang) terms X_ii and
    X_ij + X_ji, so never more conservative than they are.

    Parameters
    ----------
    vertices
        Vertex coordinates in eq. (8) order, shape (2^q, q); each coordinate is its
        axis's lower or upper bound.
    lower, upper
        The box bounds, shape (q,).

    Returns
    -------
    tuple
        One group of ordered pairs (i, j) per coefficient c, sorted by c.
    """
    at_upper = np.asarray(vertices) == np.asarray(upper)
    at_lower = np.asarray(vertices) == np.asarray(lower)
    if not np.all(at_upper ^ at_lower):
        raise ValueError("coefficient_pairs: every vertex coordinate must be a box bound")
    bits = at_upper.astype(int)
    groups: dict[tuple[int, ...], list[tuple[int, int]]] = {}
    for i in range(bits.shape[0]):
        for j in range(bits.shape[0]):
            groups.setdefault(tuple(int(b) for b in bits[i] + bits[j]), []).append((i, j))
    return tuple(tuple(groups[c]) for c in sorted(groups))
