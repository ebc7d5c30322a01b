"""Fictitious parameters: a convex polytopic covering of a non-multi-affine plant (Remark 2.1.1).

A plant whose matrices are not multi-affine in θ (1/R, E/R, θ², sin θ, …) is
rewritten over an extended parameter vector ξ: each offending sub-expression
s_k(θ) becomes a new parameter ρ_k, so that the matrices are multi-affine in ξ.
The controller is then scheduled on ξ: α(ξ) of eq. (8) over the extended box.

Soundness rests on two facts, both checked here:

1. **Rigorous bounds.** Each ρ_k ∈ [lo_k, hi_k] for every θ in the original box,
   with lo_k, hi_k from interval arithmetic (exact rationals and arb for a model read
   on python-flint, :mod:`lpvtool.plant.exact_cover`; mpmath's ``iv`` for one read by
   sympy; outward rounded, then widened by one ulp to float64).  A sampled minimum is
   not a bound.
2. **Exact rewriting.** Substituting ρ_k = s_k(θ) back gives the original
   matrices, so along every true trajectory ξ(t) = (θ(t), s(θ(t))) lies in the
   extended box and the plant is the multi-affine one evaluated at ξ(t).

The extended box contains more than the true set {(θ, s(θ))}: certificates over
it are conservative, and the number of vertices grows to 2^(dim ξ). So factors
that are affine images of each other (s_j = c·s_k + d with constants c ≠ 0, d,
decided exactly with ``sympy.cancel``, or on the exact entries) share one ρ_k: the
plant is then written with c·ρ_k + d in place of s_j, which is still multi-affine in
ξ unless both occur in one product (they are then kept apart). The bounds of s_j
follow from those of ρ_k, and the controller is scheduled on ρ_k alone.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from lpvtool.errors import ModelError, SpecError
from lpvtool.numerics.boxes import IV, enclose
from lpvtool.numerics.evaluate import entry_evaluator
from lpvtool.plant.model import LPVModel
from lpvtool.plant.polytope import Polytope

if TYPE_CHECKING:
    import sympy

    from lpvtool.numerics.exact import Exact
    from lpvtool.plant.exact_cover import ExactCovering

__all__ = [
    "Covering",
    "FictitiousParameter",
    "affine_image",
    "auto_cover",
    "interval_bounds",
    "nonmultiaffine_factors",
    "schedule_model",
]


@dataclass(frozen=True)
class FictitiousParameter:
    """ρ = expression(θ) ∈ [lower, upper] (rigorous bounds)."""

    name: str
    expression: sympy.Expr
    lower: float
    upper: float
    declared: bool

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {
            "name": self.name,
            "expression": _text(self.expression),
            "min": self.lower,
            "max": self.upper,
            "declared": self.declared,
        }


@dataclass(frozen=True)
class Covering:
    """How the plant was rewritten over the scheduling coordinates ξ."""

    fictitious: tuple[FictitiousParameter, ...]
    kept: tuple[str, ...]  # original parameters that stay scheduling coordinates
    dropped: tuple[str, ...]  # original parameters that no longer appear
    coordinates: tuple[str, ...]  # ξ, in order
    n_vertices: int
    original_vertices: int
    #: Factors written as affine images of a fictitious parameter: (factor, c·ρ_k + d).
    merged: tuple[tuple[str, str], ...] = ()

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form, with the conservatism stated."""
        out: dict[str, object] = {
            "fictitious_parameters": [f.as_dict() for f in self.fictitious],
            "coordinates": list(self.coordinates),
            "kept": list(self.kept),
            "dropped": list(self.dropped),
            "n_vertices": self.n_vertices,
            "original_vertices": self.original_vertices,
            "conservative": (
                "the extended box covers more than the true set {(θ, s(θ))}: certificates "
                "over it hold for the plant, but may be conservative"
            ),
            "bounds": _BOUNDS_EXACT if self._exact else _BOUNDS_SYMPY,
        }
        if self.merged:
            out["merged_factors"] = [
                {"factor": factor, "written_as": image} for factor, image in self.merged
            ]
        return out

    @property
    def _exact(self) -> bool:
        """Whether ξ(θ) are exact values (none is sympy's): always, from a spec file."""
        return all(_is_exact(f.expression) for f in self.fictitious)

    def schedule(self, model_theta_names: Sequence[str]) -> Callable[[np.ndarray], np.ndarray]:
        """θ (M, q) → ξ (M, dim ξ): what the controller computes from measured θ."""
        if self._exact:
            return _exact_schedule(self, tuple(model_theta_names))
        import sympy

        syms = [sympy.Symbol(n, real=True) for n in model_theta_names]
        exprs: list[sympy.Expr] = [sympy.Symbol(n, real=True) for n in self.kept]
        exprs += [f.expression for f in self.fictitious]
        return entry_evaluator(syms, exprs)


_BOUNDS_SYMPY = "interval arithmetic (mpmath iv at 170 bits, outward rounded), not sampling"
_BOUNDS_EXACT = (
    "interval arithmetic (exact rationals; arb at 170 bits for functions; outward rounded), "
    "not sampling"
)


def _covering_of(done: ExactCovering) -> tuple[LPVModel, Covering]:
    """The model and the :class:`Covering` of the exact path's result."""
    fict = tuple(
        FictitiousParameter(name, value, lo, hi, done.declared)
        for name, value, lo, hi in done.fictitious
    )
    n = len(done.coordinates)
    covering = Covering(
        fict, done.kept, done.dropped, done.coordinates, 2**n, done.original_vertices, done.merged
    )
    return done.model, covering


def _is_exact(expr: object) -> bool:
    from lpvtool.numerics.exact import Exact

    return isinstance(expr, Exact)


def _text(expr: object) -> str:
    """Sympy's ``str`` of an expression, or of an exact value (:func:`exact_cover.factor_text`)."""
    if _is_exact(expr):
        from lpvtool.numerics.exact_text import factor_text

        return factor_text(expr)  # type: ignore[arg-type]
    return str(expr)


def _exact_schedule(
    covering: Covering, names: tuple[str, ...]
) -> Callable[[np.ndarray], np.ndarray]:
    """ξ(θ) of exact expressions, by :func:`lpvtool.numerics.exact_code.entry_functions`."""
    from lpvtool.numerics.exact import exact_symbol
    from lpvtool.numerics.exact_code import entry_functions

    values = [exact_symbol(k, names) for k in covering.kept]
    values += [f.expression for f in covering.fictitious]
    f = entry_functions(values, names, module="numpy")

    def schedule(theta: np.ndarray) -> np.ndarray:
        th = np.atleast_2d(np.asarray(theta, dtype=float))
        with np.errstate(all="ignore"):
            columns = f(*th.T)
        return np.stack(
            [np.broadcast_to(np.asarray(c, dtype=float), th.shape[:1]) for c in columns], axis=-1
        )

    return schedule


def interval_bounds(
    expr: sympy.Expr, polytope: Polytope, symbols: Sequence[sympy.Symbol]
) -> tuple[float, float]:
    """Rigorous float64 bounds of expr(θ) over the box (outward by one ulp).

    An exact value (python-flint) is bounded without sympy or mpmath
    (:func:`lpvtool.plant.exact_cover.exact_interval_bounds`); ``symbols`` is then unused.

    Raises
    ------
    ModelError
        If the expression is unbounded (or undefined) somewhere on the box; the
        message names the expression and the parameters with their ranges.
    """
    if _is_exact(expr):
        from lpvtool.plant.exact_cover import exact_interval_bounds

        return exact_interval_bounds(expr, polytope)
    box = {
        s: IV.mpf([float(lo), float(hi)])
        for s, lo, hi in zip(symbols, polytope.lower, polytope.upper, strict=True)
    }
    used = [s for s in symbols if s in expr.free_symbols]
    ranges = ", ".join(
        f"{s} ∈ [{polytope.lower[list(symbols).index(s)]:.12g}, "
        f"{polytope.upper[list(symbols).index(s)]:.12g}]"
        for s in used
    )
    try:
        enc = enclose(expr, box)
        lo, hi = float(enc.a), float(enc.b)
    except (ValueError, ZeroDivisionError, ArithmeticError) as exc:
        raise ModelError(f"{expr} is not defined everywhere on the box ({ranges}): {exc}") from None
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise ModelError(
            f"{expr} is unbounded on the box ({ranges}): interval arithmetic gives "
            f"[{lo:g}, {hi:g}], so no fictitious parameter can cover it; shrink the range of "
            f"{', '.join(str(s) for s in used)} away from the singularity"
        )
    return float(np.nextafter(lo, -np.inf)), float(np.nextafter(hi, np.inf))


def _offending(factor: sympy.Expr, params: set[sympy.Symbol]) -> bool:
    """A factor of an expanded term that is not a bare parameter (or a constant)."""
    if not (factor.free_symbols & params):
        return False
    return factor not in params


def nonmultiaffine_factors(model: LPVModel) -> list[sympy.Expr]:
    """The factors that keep the matrices from being multi-affine, in first-seen order.

    Each entry is expanded into a sum of products; a factor is offending when it
    depends on θ and is not a bare parameter: 1/R, θ², sin θ, 1/(E + R), ….
    """
    import sympy

    params = set(model.symbols)
    found: list[sympy.Expr] = []
    for mat in model.matrices.values():
        for entry in mat:
            for term in sympy.Add.make_args(sympy.expand(entry)):
                for factor in sympy.Mul.make_args(term):
                    if _offending(factor, params) and factor not in found:
                        found.append(factor)
    return found


def _fresh_name(base: str, taken: set[str]) -> str:
    k = 1
    while f"{base}_{k}" in taken:
        k += 1
    return f"{base}_{k}"


def _where_used(model: LPVModel, expr: sympy.Expr, declared: str | None) -> str:
    """``file:line:col: key.path: `` of a declared variable, or of the first entry using expr."""
    import sympy

    origin = model.origin
    if origin is None:
        return ""
    if declared is not None:
        path = f"scheduling.{declared}"
        line, column = origin.locations.get(path, (None, None))
        located = SpecError("-", file=origin.file, path=path, line=line, column=column)
        return located.format()[: -len("-")]
    for name, matrix in model.matrices.items():
        for row in range(matrix.shape[0]):
            for col in range(matrix.shape[1]):
                entry = sympy.expand(matrix[row, col])
                if entry.has(expr):
                    text = origin.text(name, row, col)
                    shown = f"{text!r}: " if text is not None else ""
                    return f"{origin.where(name, row, col)}: {shown}"
    return ""


def _symbolic_fallback(exc: Exception) -> None:
    """Go on with the sympy covering if sympy is installed (the ``symbolic`` extra), else refuse.

    The exact covering rewrites every shipped spec and the forms of the module note; sympy
    is no longer a runtime dependency (issue 22), so a form beyond it is refused plainly.
    """
    try:
        import sympy  # noqa: F401
    except ImportError:
        raise ModelError(
            f"the covering does not rewrite this plant on its exact entries ({exc}); the "
            "symbolic covering needs sympy: pip install 'lpvtool[symbolic]'"
        ) from None


def schedule_model(
    model: LPVModel,
    definitions: Mapping[str, sympy.Expr],
    *,
    declared: bool,
    images: Mapping[sympy.Expr, tuple[str, sympy.Expr, sympy.Expr]] | None = None,
    exact: Mapping[str, Exact] | None = None,
) -> tuple[LPVModel, Covering]:
    """Rewrite the model over ξ = (kept θ, ρ_1, …): ρ_k = definitions[k](θ).

    ``images`` (automatic covering only) maps further factors s to (k, c, d) with
    s = c·definitions[k] + d exactly: s is written c·ρ_k + d.

    ``exact``: the declared definitions read on python-flint; with the model's exact
    entries, the rewriting is :func:`lpvtool.plant.exact_cover.exact_schedule_model`
    (no sympy), unless it meets a form it does not rewrite.
    """
    if declared and exact is not None and model.exact is not None:
        from lpvtool.plant.exact_cover import NotCovered, exact_schedule_model

        try:
            return _covering_of(exact_schedule_model(model, exact))
        except NotCovered as exc:
            _symbolic_fallback(exc)
    import sympy

    images = dict(images or {})
    fict: list[FictitiousParameter] = []
    new_syms: dict[str, sympy.Symbol] = {}
    for name, expr in definitions.items():
        try:
            lo, hi = interval_bounds(expr, model.polytope, model.symbols)
        except ModelError as exc:
            where = _where_used(model, expr, name if declared else None)
            raise ModelError(f"{where}{exc}") from None
        if not lo < hi:
            raise ModelError(f"scheduling variable {name} = {expr} is constant on the box")
        fict.append(FictitiousParameter(name, expr, lo, hi, declared))
        new_syms[name] = sympy.Symbol(name, real=True)

    def rewrite(entry: sympy.Expr) -> sympy.Expr:
        if declared:
            out = entry
            for name, expr in definitions.items():
                out = out.subs(expr, new_syms[name])
            return sympy.expand(out)
        mapping: dict[sympy.Expr, sympy.Expr] = {
            expr: new_syms[name] for name, expr in definitions.items()
        }
        for factor, (name, c, d) in images.items():
            mapping[factor] = c * new_syms[name] + d
        rewritten = sympy.expand(entry).xreplace(mapping)
        return sympy.expand(rewritten) if images else rewritten

    matrices = {
        n: sympy.ImmutableMatrix(m.shape[0], m.shape[1], [rewrite(e) for e in m])
        for n, m in model.matrices.items()
    }
    used = set().union(*(m.free_symbols for m in matrices.values()))
    kept = tuple(s for s in model.symbols if s in used)
    dropped = tuple(str(s) for s in model.symbols if s not in used)
    p = model.polytope
    idx = {s: i for i, s in enumerate(model.symbols)}
    names = tuple(str(s) for s in kept) + tuple(f.name for f in fict)
    lower = np.array([p.lower[idx[s]] for s in kept] + [f.lower for f in fict], dtype=float)
    upper = np.array([p.upper[idx[s]] for s in kept] + [f.upper for f in fict], dtype=float)
    symbols = tuple(kept) + tuple(new_syms[f.name] for f in fict)
    new = LPVModel(
        name=model.name,
        polytope=Polytope(names, lower, upper),
        symbols=symbols,
        matrices=matrices,
        states=model.states,
        inputs=model.inputs,
        outputs=model.outputs,
        disturbances=model.disturbances,
        origin=model.origin,
        domain=model.domain,
    )
    covering = Covering(
        tuple(fict),
        tuple(str(s) for s in kept),
        dropped,
        names,
        2 ** len(names),
        model.polytope.n_vertices,
        tuple(
            (str(factor), str(c * new_syms[name] + d)) for factor, (name, c, d) in images.items()
        ),
    )
    return new, covering


def affine_image(
    factor: sympy.Expr, base: sympy.Expr, symbols: Sequence[sympy.Symbol]
) -> tuple[sympy.Expr, sympy.Expr] | None:
    """Constants (c, d), c ≠ 0, with factor = c·base + d identically, or None.

    Decided exactly: c = ∂factor/∂θ_k / ∂base/∂θ_k must cancel to a constant, and
    so must factor − c·base. When cancellation cannot show it, the answer is None
    (the factors then simply keep their own fictitious parameters).
    """
    import sympy

    for s in symbols:
        slope = sympy.diff(base, s)
        if slope != 0:
            break
    else:
        return None
    c = sympy.cancel(sympy.diff(factor, s) / slope)
    if c.free_symbols or c == 0 or not (c.is_real and c.is_finite):
        return None
    d = sympy.cancel(factor - c * base)
    if d.free_symbols or not (d.is_real and d.is_finite):
        return None
    return c, d


def _merge_affine_images(
    model: LPVModel, factors: Sequence[sympy.Expr]
) -> tuple[list[sympy.Expr], dict[sympy.Expr, tuple[int, sympy.Expr, sympy.Expr]]]:
    """Group the factors into classes of affine images: representatives and the others."""
    import sympy

    reps: list[sympy.Expr] = []
    images: dict[sympy.Expr, tuple[int, sympy.Expr, sympy.Expr]] = {}
    for f in factors:
        for k, rep in enumerate(reps):
            found = affine_image(f, rep, model.symbols)
            if found is not None:
                images[f] = (k, *found)
                break
        else:
            reps.append(f)
    if not images:
        return reps, images
    # Two members of one class in one product would give ρ_k², not multi-affine: keep
    # such a class apart.
    klass = {rep: k for k, rep in enumerate(reps)} | {f: k for f, (k, _, _) in images.items()}
    split: set[int] = set()
    for mat in model.matrices.values():
        for entry in mat:
            for term in sympy.Add.make_args(sympy.expand(entry)):
                seen = [klass[f] for f in sympy.Mul.make_args(term) if f in klass]
                split |= {k for k in seen if seen.count(k) > 1}
    for f, (k, _, _) in list(images.items()):
        if k in split:
            del images[f]
            reps.append(f)
    return reps, images


def auto_cover(model: LPVModel) -> tuple[LPVModel, Covering]:
    """Introduce one fictitious parameter per class of non-multi-affine factors (``lpvtool cover``).

    Factors that are affine images of each other share one parameter (see the module
    docstring), so that the number of vertices stays as small as the plant allows.
    With the model's exact entries (python-flint) the covering is built without sympy
    (:func:`lpvtool.plant.exact_cover.exact_auto_cover`), unless it meets a form it does
    not rewrite.
    """
    if model.exact is not None:
        from lpvtool.plant.exact_cover import NotCovered, exact_auto_cover

        try:
            return _covering_of(exact_auto_cover(model))
        except NotCovered as exc:
            _symbolic_fallback(exc)
    factors = nonmultiaffine_factors(model)
    reps, images = _merge_affine_images(model, factors)
    taken = {str(s) for s in model.symbols} | set(model.states) | set(model.inputs)
    definitions: dict[str, sympy.Expr] = {}
    names: list[str] = []
    for f in reps:
        name = _fresh_name("rho", taken)
        taken.add(name)
        definitions[name] = f
        names.append(name)
    named = {f: (names[k], c, d) for f, (k, c, d) in images.items()}
    return schedule_model(model, definitions, declared=False, images=named)
