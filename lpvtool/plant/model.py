"""The LPV model: symbolic matrices, how they depend on θ, fast numeric evaluation.

Dependence classes (reported per matrix):

- ``constant``: no θ at all;
- ``affine``: polynomial of total degree ≤ 1;
- ``multi_affine``: polynomial of degree ≤ 1 in each parameter (Theorem 2.1 i);
- ``rational_multi_affine``: N(θ)/d(θ) with N multi-affine and one scalar
  multi-affine d (Remark 2.1.1), reported with the sign of d at every vertex;
- ``other``: anything else (θ², sin θ, 1/(θ_1 θ_2 + θ_1²) …).

When the spec's entries were also read exactly on python-flint (``exact``, see
:mod:`lpvtool.spec.exact_read`), classification (:mod:`lpvtool.plant.exact_classify`),
float evaluation (numpy coefficient arrays, :func:`lpvtool.numerics.exact.compile_entries`)
and the vertex enclosures (arb) use that reading. Otherwise (a model built from sympy
matrices alone, or an entry the exact layer does not hold yet) they use sympy: one
collision-free lambdify per matrix (:func:`lpvtool.numerics.evaluate.entry_evaluator`),
and arb enclosures of the sympy expressions.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from lpvtool.errors import ModelError, SpecError
from lpvtool.plant.polytope import Polytope
from lpvtool.plant.remainder import ModelRemainder
from lpvtool.plant.time import CONTINUOUS, TimeDomain, discrete
from lpvtool.spec.lazy import LazyMatrices, LazySymbols, shape_of
from lpvtool.spec.types import MATRIX_NAMES, Spec

if TYPE_CHECKING:
    import sympy

    from lpvtool.numerics.exact import Exact

__all__ = [
    "Dependence",
    "LPVModel",
    "ModelOrigin",
    "PlantCoordinates",
    "admissible_point",
    "build_model",
    "classify_matrix",
    "common_coordinates",
]

DependenceKind = Literal[
    "constant", "affine", "multi_affine", "rational_multi_affine", "polynomial", "other"
]


@dataclass(frozen=True)
class Dependence:
    """How one matrix (or a set of matrices) depends on θ.

    ``denominator`` is the common scalar d(θ) (``1`` unless rational) and
    ``denominator_at_vertices`` its values d(θ_i), whose signs decide whether
    Remark 2.1.1 applies.  ``reason`` explains an ``other`` classification.
    """

    kind: DependenceKind
    parameters: tuple[str, ...]  # the parameters the matrix actually depends on
    denominator: Any = 1  # sympy.Expr, or Exact from the exact reading (1: none)
    denominator_at_vertices: tuple[float, ...] = ()
    reason: str | None = None
    exact_sign: int = 1  # sign of d at every vertex, decided in exact arithmetic (0: mixed)
    #: ``polynomial`` (exact reading only: a polynomial with rational coefficients, of
    #: degree > 1 in some parameter): the degree in each parameter of the model, jointly.
    degrees: tuple[int, ...] = ()

    @property
    def is_rational(self) -> bool:
        """True for ``rational_multi_affine``."""
        return self.kind == "rational_multi_affine"

    @property
    def denominator_sign(self) -> int:
        """+1 or −1 when d has one strict sign at every vertex (exactly), else 0."""
        return self.exact_sign

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        out: dict[str, object] = {"kind": self.kind, "parameters": list(self.parameters)}
        if self.is_rational:
            out["denominator"] = str(self.denominator)
            out["denominator_at_vertices"] = [float(v) for v in self.denominator_at_vertices]
            out["denominator_sign"] = {1: "positive", -1: "negative", 0: "changes sign"}[
                self.denominator_sign
            ]
        if self.degrees:
            out["degrees"] = list(self.degrees)
        if self.reason:
            out["reason"] = self.reason
        return out


def _is_multi_affine_poly(expr: sympy.Expr, symbols: Sequence[sympy.Symbol]) -> tuple[bool, int]:
    """(multi-affine?, total degree) of a polynomial expression; raises if not polynomial."""
    import sympy

    if not symbols:
        return True, 0
    poly = sympy.Poly(expr, *symbols)
    degrees = [poly.degree(s) for s in symbols]
    return all(d <= 1 for d in degrees), max(0, poly.total_degree())


def _polynomial_parts(
    entries: Sequence[sympy.Expr], symbols: Sequence[sympy.Symbol]
) -> tuple[list[sympy.Expr], list[sympy.Expr]] | None:
    """Numerators and denominators of entries, or None if some entry is not rational."""
    import sympy

    nums, dens = [], []
    for e in entries:
        num, den = sympy.fraction(sympy.cancel(sympy.together(e)))
        for part in (num, den):
            if symbols and not part.is_polynomial(*symbols):
                return None
        nums.append(sympy.expand(num))
        dens.append(sympy.expand(den))
    return nums, dens


def _normalise(d: sympy.Expr, symbols: Sequence[sympy.Symbol]) -> sympy.Expr:
    """Scale a polynomial so that its leading coefficient is 1 (sign and size are arbitrary)."""
    import sympy

    if not symbols or not d.free_symbols:
        return sympy.Integer(1)
    poly = sympy.Poly(d, *symbols)
    return sympy.expand(d / poly.LC())


def classify_entries(
    entries: Sequence[sympy.Expr],
    symbols: Sequence[sympy.Symbol],
    vertices: np.ndarray,
) -> Dependence:
    """Classify a collection of scalar expressions jointly (one common denominator)."""
    import sympy

    used = sorted(
        {s for e in entries for s in e.free_symbols if s in set(symbols)},
        key=lambda s: list(symbols).index(s),
    )
    names = tuple(str(s) for s in used)
    if not used:
        return Dependence("constant", names)
    parts = _polynomial_parts(entries, symbols)
    if parts is None:
        return Dependence("other", names, reason="an entry is not a rational function of θ")
    nums, dens = parts
    if all(not d.free_symbols for d in dens):
        # the cancelled forms: (p0 + 5)/(2 p0 + 10) is a polynomial that Poly cannot read
        degrees = [_is_multi_affine_poly(n / d, symbols) for n, d in zip(nums, dens, strict=True)]
        if all(ok for ok, _ in degrees):
            total = max(deg for _, deg in degrees)
            return Dependence("affine" if total <= 1 else "multi_affine", names)
        bad = next(str(e) for e, (ok, _) in zip(entries, degrees, strict=True) if not ok)
        return Dependence("other", names, reason=f"{bad} has degree > 1 in a parameter")
    d = _normalise(sympy.lcm_list(dens), symbols)
    d_ok, _ = _is_multi_affine_poly(d, symbols)
    if not d_ok:
        return Dependence("other", names, reason=f"the common denominator {d} is not multi-affine")
    for e in entries:
        n_e = sympy.expand(sympy.cancel(e * d))
        if not n_e.is_polynomial(*symbols) or not _is_multi_affine_poly(n_e, symbols)[0]:
            return Dependence(
                "other",
                names,
                reason=f"{e} · ({d}) = {n_e} is not multi-affine, so no single "
                "multi-affine denominator works (Remark 2.1.1)",
            )
    # The sign of d decides whether Remark 2.1.1 applies, so it is decided exactly:
    # the vertices are floats, so d(θ_i) is a rational number, computed as such.
    exact = [
        d.xreplace({s: sympy.Rational(float(v)) for s, v in zip(symbols, vert, strict=True)})
        for vert in vertices
    ]
    signs = [int(sympy.sign(e)) for e in exact]
    sign = 1 if all(x > 0 for x in signs) else -1 if all(x < 0 for x in signs) else 0
    at_vertices = tuple(float(e) for e in exact)
    return Dependence("rational_multi_affine", names, d, at_vertices, exact_sign=sign)


def _classify_exact(model: LPVModel, names: Sequence[str]) -> Dependence | None:
    """The exact reading's classification of matrices ``names`` jointly (None: not held)."""
    if model.exact is None:
        return None
    from lpvtool.plant.exact_classify import classify_exact

    entries = [e for n in names for e in model.exact[n]]
    try:
        dep = classify_exact(entries, model.parameter_names, model.polytope.vertices)
    except NotImplementedError:
        return None
    if dep.kind != "rational_multi_affine":
        return Dependence(
            dep.kind,  # type: ignore[arg-type]
            dep.parameters,
            reason=dep.reason,
            degrees=dep.degrees,
        )
    return Dependence(
        "rational_multi_affine",
        dep.parameters,
        dep.denominator,
        tuple(float(v) for v in dep.denominator_at_vertices),
        exact_sign=dep.exact_sign,
    )


def classify_matrix(
    matrix: sympy.MatrixBase, symbols: Sequence[sympy.Symbol], vertices: np.ndarray
) -> Dependence:
    """Classify how one matrix depends on θ (one common denominator per matrix)."""
    return classify_entries(list(matrix), symbols, vertices)


@dataclass(frozen=True)
class PlantCoordinates:
    """Exact convex coordinates of a set of plant matrices over the vertices.

    ``kind == "alpha"``: the matrices are multi-affine, so M(θ) = Σ α_i(θ) M_i
    with the controller's own α of eq. (8).  ``kind == "beta"``: they share one
    multi-affine denominator d of one sign on the box (Remark 2.1.1), so
    M(θ) = Σ β_i(θ) M_i with β_i = α_i d_i / Σ_j α_j d_j, which differ from α.
    ``kind == "polynomial"``: they are polynomials of degree d_k in θ_k (some d_k > 1)
    with rational coefficients: no convex coordinates over the vertices, but exact
    Bernstein coefficients on the box (``dependence.degrees``).
    ``kind == "none"``: none holds; ``reason`` says why.
    """

    kind: Literal["alpha", "beta", "polynomial", "none"]
    matrices: tuple[str, ...]
    dependence: Dependence
    reason: str | None = None

    def hypothesis(self) -> str:
        """One sentence for reports."""
        mats = ", ".join(self.matrices)
        if self.kind == "alpha":
            return (
                f"{mats} are multi-affine in θ, so they are the α-convex combination "
                "of their vertex values (eq. 7, Theorem 2.1 i)"
            )
        if self.kind == "beta":
            sign = "positive" if self.dependence.denominator_sign > 0 else "negative"
            return (
                f"{mats} are N(θ)/d(θ) with d = {self.dependence.denominator} multi-affine and "
                f"{sign} at every vertex (Remark 2.1.1): exact coordinates are "
                "β_i = α_i d_i / Σ α_j d_j, not α"
            )
        if self.kind == "polynomial":
            return (
                f"{mats} are polynomials in θ with rational coefficients ({self.reason}): "
                "their exact Bernstein coefficients on the box enclose them"
            )
        return f"{mats}: {self.reason}"


def common_coordinates(model: LPVModel, names: Sequence[str]) -> PlantCoordinates:
    """Find the exact convex coordinates shared by the matrices ``names`` (cached per model)."""
    names_t = tuple(names)
    cached = model._coordinates.get(names_t)
    if cached is None:
        cached = model._coordinates[names_t] = _common_coordinates(model, names_t)
    return cached


def _common_coordinates(model: LPVModel, names_t: tuple[str, ...]) -> PlantCoordinates:
    if len(names_t) == 1:
        dep = model.dependence[names_t[0]]  # the same classification, computed once
    else:
        exact = _classify_exact(model, names_t)
        dep = exact or classify_entries(
            [e for n in names_t for e in model.matrices[n]], model.symbols, model.polytope.vertices
        )
    if dep.kind in ("constant", "affine", "multi_affine"):
        return PlantCoordinates("alpha", names_t, dep)
    if dep.kind == "polynomial":
        return PlantCoordinates("polynomial", names_t, dep, reason=dep.reason)
    if dep.kind == "rational_multi_affine":
        if dep.denominator_sign != 0:
            return PlantCoordinates("beta", names_t, dep)
        return PlantCoordinates(
            "none",
            names_t,
            dep,
            reason=f"the common denominator {dep.denominator} does not keep one sign over the "
            f"vertices (values {[f'{v:g}' for v in dep.denominator_at_vertices]}), so the "
            "matrices are unbounded inside the box",
        )
    return PlantCoordinates(
        "none",
        names_t,
        dep,
        reason=f"not multi-affine or rational multi-affine in θ ({dep.reason}); "
        "fictitious parameters (Remark 2.1.1) are needed",
    )


@dataclass(frozen=True)
class ModelOrigin:
    """Where the matrix entries of a model were written: for located error messages.

    ``locations`` maps key paths such as ``model.A[1][0]`` to 1-based (line,
    column), and ``texts`` to the entry as written in the spec.
    """

    file: str
    locations: Mapping[str, tuple[int, int]] = field(default_factory=dict)
    texts: Mapping[str, str] = field(default_factory=dict)

    def where(self, matrix: str, row: int, col: int) -> str:
        """``file:line:column: model.A[1][0]``, as far as it is known."""
        path = f"model.{matrix}[{row}][{col}]"
        line, column = self.locations.get(path, (None, None))
        located = SpecError("-", file=self.file, path=path, line=line, column=column)
        return located.format()[: -len(": -")]

    def text(self, matrix: str, row: int, col: int) -> str | None:
        """The entry as written in the spec, when it was written (not a default)."""
        return self.texts.get(f"model.{matrix}[{row}][{col}]")


@dataclass(frozen=True)
class LPVModel:
    """Symbolic plant matrices over the parameter box, with compiled evaluators.

    ``domain`` is the plant's time domain (:mod:`lpvtool.plant.time`): ẋ = A x + B u
    in continuous time (the default, and the only one a spec declares today), or
    x[k+1] = A x[k] + B u[k] with a sample time. Every model derived from this one
    (a covering, the eq. (35) augmentation) keeps it.
    """

    name: str
    polytope: Polytope
    symbols: tuple[sympy.Symbol, ...]
    matrices: Mapping[str, sympy.ImmutableMatrix]
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    disturbances: tuple[str, ...]
    origin: ModelOrigin | None = field(default=None, repr=False, compare=False)
    #: The float box inside the declared bounds, per parameter (lower, upper), where a
    #: refutation's witness must lie (:func:`admissible_point`); None: the polytope's bounds
    #: are the declared ones.
    declared: tuple[tuple[float, float], ...] | None = field(default=None, compare=False)
    #: The time domain: continuous (ẋ = A x + B u), or discrete with a sample time.
    domain: TimeDomain = CONTINUOUS
    _compiled: dict[str, Callable[[np.ndarray], np.ndarray]] = field(
        default_factory=dict, repr=False, compare=False
    )
    _enclosures: dict[str, list[np.ndarray]] = field(
        default_factory=dict, repr=False, compare=False
    )
    _coordinates: dict[tuple[str, ...], PlantCoordinates] = field(
        default_factory=dict, repr=False, compare=False
    )
    #: The entries of each matrix (row-major) read exactly on python-flint, or None.
    exact: Mapping[str, tuple[Exact, ...]] | None = field(default=None, repr=False, compare=False)
    #: A rigorous entrywise remainder (:mod:`lpvtool.plant.remainder`): the true plant lies
    #: within it of these matrices. None: the matrices are the plant. A proof that cannot
    #: account for it must refuse the model.
    remainder: ModelRemainder | None = field(default=None, compare=False)
    #: A cover of the box by sub-boxes, each with its own model (its own polynomial and
    #: remainder, the same parameters): a proof made on every cell with one common Q, for
    #: the controller of this box restricted to each cell, proves it on the box (the zoh
    #: cells of :mod:`lpvtool.plant.discretize`). Each cell's model is at least as
    #: accurate as this one's on the cell (the box's remainder covers it there too), so
    #: :meth:`evaluate` takes each point on its cell's model. Empty: no cells.
    cells: tuple[LPVModel, ...] = field(default=(), repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.domain, TimeDomain):
            raise ModelError(
                f"LPVModel {self.name}: expected a TimeDomain as domain, found {self.domain!r}"
            )
        if len(self.symbols) != len(self.polytope.names):
            raise ModelError(
                f"LPVModel {self.name}: expected one symbol per parameter "
                f"({', '.join(self.polytope.names)}), found {len(self.symbols)}"
            )
        missing = [n for n in MATRIX_NAMES if n not in self.matrices]
        if missing:
            raise ModelError(f"LPVModel {self.name}: missing matrices {', '.join(missing)}")
        n, m = len(self.states), len(self.inputs)
        p, nw = len(self.outputs), len(self.disturbances)
        expected = {
            "A": (n, n),
            "B": (n, m),
            "C": (p, n),
            "D": (p, m),
            "Bw": (n, nw),
            "Dw": (p, nw),
        }
        for name, shape in expected.items():
            found = self.shape(name)
            if found != shape:
                raise ModelError(
                    f"LPVModel {self.name}: expected {name} of shape {shape} (n = {n} states, "
                    f"m = {m} inputs, p = {p} outputs, {nw} disturbances), found {found}"
                )

    def shape(self, name: str) -> tuple[int, int]:
        """The shape of matrix ``name`` (without building lazy sympy matrices)."""
        return shape_of(self.matrices, name)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Parameter names in spec order."""
        return self.polytope.names

    @cached_property
    def dependence(self) -> dict[str, Dependence]:
        """Dependence class of each matrix."""
        return {
            n: _classify_exact(self, (n,))
            or classify_matrix(self.matrices[n], self.symbols, self.polytope.vertices)
            for n in self.matrices
        }

    def depends_on_theta(self, name: str) -> bool:
        """Whether matrix ``name`` depends on θ at all."""
        if self.exact is not None:
            return any(e.free_parameters() for e in self.exact[name])
        return bool(self.matrices[name].free_symbols & set(self.symbols))

    def _evaluator(self, name: str) -> Callable[[np.ndarray], np.ndarray]:
        if name not in self._compiled:
            if self.exact is not None:
                from lpvtool.numerics.exact import compile_entries

                # Centred where the box is narrow beside its distance from 0: there the
                # monomials in θ cancel (up to (|c|/width)^degree); elsewhere θ itself.
                lo, hi = self.polytope.lower, self.polytope.upper
                centre = (lo + hi) / 2
                centre = np.where(np.abs(centre) > hi - lo, centre, 0.0)
                self._compiled[name] = compile_entries(self.exact[name], centre)
            else:
                from lpvtool.numerics.evaluate import entry_evaluator

                self._compiled[name] = entry_evaluator(self.symbols, list(self.matrices[name]))
        return self._compiled[name]

    def evaluate(self, name: str, theta: np.ndarray, *, check_box: bool = True) -> np.ndarray:
        """Evaluate matrix ``name`` at θ of shape (q,) or (M, q).

        Returns shape (r, c) or (M, r, c).  θ outside the box is an error unless
        ``check_box`` is false; a non-finite value (a pole of the model) is an
        error that names the matrix and the point.
        """
        th = np.asarray(theta, dtype=float)
        single = th.ndim == 1
        th = np.atleast_2d(th)
        if check_box:
            self.polytope.alpha(th)  # raises outside the box
        rows, cols = self.shape(name)
        out = self._evaluator(name)(th).reshape(th.shape[0], rows, cols)
        if self.cells:  # each point on the (tighter) model of the first cell that holds it
            todo = np.ones(th.shape[0], dtype=bool)
            for cell in self.cells:
                lo, hi = cell.polytope.lower, cell.polytope.upper
                mask = todo & np.all((th >= lo) & (th <= hi), axis=1)
                if np.any(mask):
                    out[mask] = cell._evaluator(name)(th[mask]).reshape(-1, rows, cols)
                    todo &= ~mask
        if not np.all(np.isfinite(out)):
            point, row, col = (int(i) for i in np.argwhere(~np.isfinite(out))[0])
            value = float(out[point, row, col])
            raise ModelError(self._not_finite(name, th[point], row, col, value))
        return out[0] if single else out

    def _not_finite(self, name: str, theta: np.ndarray, row: int, col: int, value: float) -> str:
        """Say which entry is not finite where, and why it may be."""
        point = ", ".join(f"{n}={v:g}" for n, v in zip(self.parameter_names, theta, strict=True))
        text = self.origin.text(name, row, col) if self.origin is not None else None
        where = self.origin.where(name, row, col) + ": " if self.origin is not None else ""
        entry_finite = True
        if self.exact is not None:  # an exact entry is finite (the reader checked it)
            shown = (
                repr(text)
                if text is not None
                else str(self.exact[name][row * self.shape(name)[1] + col])
            )
        else:
            import sympy

            entry = self.matrices[name][row, col]
            shown = repr(text) if text is not None else sympy.sstr(sympy.N(entry, 6))
            entry_finite = not (entry.is_finite is False or entry.has(sympy.zoo, sympy.nan))
        if not entry_finite:
            why = "the entry itself is not finite"
        else:
            why = (
                "the model is singular there (a pole), or the value overflows float64 "
                "(more than about 1.8e308 in magnitude)"
            )
        return (
            f"{where}{name}[{row}][{col}] = {shown} is not finite at ({point}): it evaluates "
            f"to {value} in float64; {why}; shrink the parameter box or rescale the model"
        )

    def at_vertices(self, name: str) -> np.ndarray:
        """Matrix ``name`` at every vertex, shape (N, r, c)."""
        return self.evaluate(name, self.polytope.vertices)

    def enclose_at_vertices(self, name: str) -> list[np.ndarray]:
        """Rigorous interval enclosures of matrix ``name`` at every vertex (object arrays).

        Float64 evaluation of an entry such as ``10**16*s - 10**16 + 1/2`` can even
        get its sign wrong; verification uses these enclosures instead.
        """
        if name not in self._enclosures:
            if self.exact is not None:
                self._enclosures[name] = self._enclose_exact(name)
            else:
                from lpvtool.numerics.intervals import enclose_matrix_at

                self._enclosures[name] = enclose_matrix_at(
                    self.matrices[name], self.symbols, self.polytope.vertices
                )
        return self._enclosures[name]

    def entry_texts(self, name: str) -> list[list[str]]:
        """The entries of matrix ``name`` as sympy's ``str`` prints them, row by row.

        Without sympy when the model has its exact reading and the sympy matrices are not
        built: one term (:func:`lpvtool.numerics.exact.sympy_text`) and a sum written flat
        (:func:`lpvtool.numerics.exact.sympy_sum_text`) as sympy prints them, any other
        entry by :func:`lpvtool.numerics.exact_text.factor_text` (sympy's form where it
        knows it, else the reduced (num)/(den)). A model built from sympy matrices alone
        is printed by sympy.
        """
        rows, cols = self.shape(name)
        lazy = isinstance(self.matrices, LazyMatrices) and not self.matrices.built
        if self.exact is not None and lazy:
            from lpvtool.numerics.exact import sympy_sum_text, sympy_text
            from lpvtool.spec.exact_expr import flat_sum

            texts = [sympy_text(e) for e in self.exact[name]]
            default = {"Bw": "B", "Dw": "D"}.get(name)  # Bw = B, Dw = D when not given
            expanded = getattr(self.matrices, "expanded", False)  # a covering's: sympy expands
            for k, e in enumerate(self.exact[name]):
                if texts[k] is None and expanded:
                    texts[k] = sympy_sum_text(e)
                if texts[k] is not None or self.origin is None or expanded:
                    continue
                written = self.origin.text(name, *divmod(k, cols))
                if written is None and default is not None:
                    written = self.origin.text(default, *divmod(k, cols))
                if written is not None and flat_sum(written):
                    texts[k] = sympy_sum_text(e)  # sympy's form is the expanded sum
            if any(t is None for t in texts):
                from lpvtool.numerics.exact_text import factor_text

                # The rest in the exact layer's own form, reduced (sympy's where
                # factor_text knows it, else flint's (num)/(den)): no sympy at runtime.
                texts = [
                    t if t is not None else factor_text(e)
                    for t, e in zip(texts, self.exact[name], strict=True)
                ]
            return [[str(t) for t in texts[i * cols : (i + 1) * cols]] for i in range(rows)]
        return [[str(e) for e in row] for row in self.matrices[name].tolist()]

    def enclose_at(self, name: str, thetas: np.ndarray) -> list[np.ndarray]:
        """Rigorous interval enclosures of matrix ``name`` at the points θ (rows of ``thetas``).

        The same enclosures as :meth:`enclose_at_vertices` gives at a vertex.
        """
        points = np.atleast_2d(np.asarray(thetas, dtype=float))
        if self.exact is not None:
            return self._enclose_exact(name, points)
        from lpvtool.numerics.intervals import enclose_matrix_at

        return enclose_matrix_at(self.matrices[name], self.symbols, points)

    def _enclose_exact(self, name: str, points: np.ndarray | None = None) -> list[np.ndarray]:
        """The exact reading at every vertex (or at ``points``), enclosed.

        A rational entry is computed exactly, then enclosed once; one with a non-rational
        factor is enclosed by arb (outward rounded).
        """
        from lpvtool.numerics.intervals import from_arb, from_fraction

        assert self.exact is not None
        entries = self.exact[name]
        rational = [not (e.used() - set(e.parameters)) for e in entries]
        # An entry free of θ has one enclosure at every point: computed at the first and
        # shared (a ball is immutable).
        constant = [not e.free_parameters() for e in entries]
        fixed: dict[int, Any] = {}
        shape = self.shape(name)
        exact_coordinate: dict[float, Any] = {}  # a vertex repeats each bound 2^(q-1) times
        out = []
        for vertex in self.polytope.vertices if points is None else points:
            floats = [float(v) for v in vertex]
            point = dict(zip(self.parameter_names, floats, strict=True))
            exact = [_exact_coordinate(v, exact_coordinate) for v in floats]
            values = []
            for k, e in enumerate(entries):
                if k in fixed:
                    values.append(fixed[k])
                    continue
                value = from_fraction(e.value_at_exact(exact)) if rational[k] else None
                value = from_arb(e.enclose(point)) if value is None else value
                if constant[k]:
                    fixed[k] = value
                values.append(value)
            out.append(np.array(values, dtype=object).reshape(shape))
        return out


def _exact_coordinate(value: float, cache: dict[float, Any]) -> Any:
    """The float ``value`` as the flint rational it is, remembered in ``cache``."""
    if value not in cache:
        from lpvtool.numerics.exact import exact_rational

        cache[value] = exact_rational(value)
    return cache[value]


def admissible_point(model: LPVModel, theta: np.ndarray) -> np.ndarray | None:
    """θ moved into the declared parameter box, or None if no float lies in it.

    The polytope's bounds are the declared ones rounded outward (a certificate covers
    the declared box); a vertex or grid point may therefore lie up to one ulp outside
    it, at θ that no trajectory reaches. A refutation holds only at a θ of the declared
    box, so its witness is clipped to :attr:`LPVModel.declared` first (by at most that
    ulp) and evaluated there.
    """
    theta = np.asarray(theta, dtype=float)
    if model.declared is None:
        return np.clip(theta, model.polytope.lower, model.polytope.upper)
    lo = np.array([d[0] for d in model.declared])
    hi = np.array([d[1] for d in model.declared])
    if np.any(lo > hi):
        return None
    return np.clip(theta, lo, hi)


def build_model(spec: Spec, *, domain: TimeDomain | None = None) -> LPVModel:
    """Build the :class:`LPVModel` of a validated spec, in the time domain ``domain``.

    ``domain`` None: the spec's own, from its ``time`` key (:attr:`Spec.sample_time`:
    discrete with that Ts, or continuous); a caller may build the same matrices as
    another domain.
    """
    if domain is None:
        domain = CONTINUOUS if spec.sample_time is None else discrete(spec.sample_time)
    names = tuple(p.name for p in spec.parameters)
    polytope = Polytope(
        names,
        np.array([p.lower for p in spec.parameters], dtype=float),
        np.array([p.upper for p in spec.parameters], dtype=float),
    )
    matrices: Mapping[str, Any]
    if isinstance(spec.matrices, LazyMatrices):  # sympy's reading, only when first used
        matrices = spec.matrices
    else:
        import sympy

        matrices = {n: sympy.ImmutableMatrix(spec.matrices[n]) for n in MATRIX_NAMES}
    return LPVModel(
        name=spec.name,
        polytope=polytope,
        symbols=LazySymbols(names),  # type: ignore[arg-type]
        matrices=matrices,
        states=spec.states,
        inputs=spec.inputs,
        outputs=spec.outputs,
        disturbances=spec.disturbances,
        origin=ModelOrigin(spec.file, dict(spec.locations), dict(spec.texts)),
        declared=tuple(
            p.declared if p.declared is not None else (p.lower, p.upper) for p in spec.parameters
        ),
        domain=domain,
        exact=spec.exact_matrices,
    )
