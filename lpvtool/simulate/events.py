"""Where a run must stop or be flagged: poles of the symbolic plant and box exits of θ(t).

Where θ(t) leaves the box is found with ``solve_ivp`` events and checked against a scan
of θ(t); where the symbolic plant is singular (a denominator of A or B vanishes along
θ(t)), the integration stops just before that time and the partial trajectory carries
the reason.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lpvtool.plant.model import LPVModel
from lpvtool.plant.polytope import BOX_TOLERANCE
from lpvtool.spec.scenarios import ParameterSignals, Scenario, sign_change_roots

__all__ = [
    "Denominator",
    "box_crossings",
    "denominators",
    "describe_intervals",
    "fmt_theta",
    "intervals_outside",
    "singular_time",
    "true_intervals",
]


@dataclass(frozen=True)
class Denominator:
    """A θ-dependent denominator of A or B, the entries it divides, compiled once.

    ``scalar`` takes q floats (math module), ``vector`` q arrays (numpy). ``expr`` is
    the factor as sympy prints it: a sympy expression, or (when the model's entries are
    exact) its text.
    """

    expr: Any
    entries: tuple[str, ...]
    scalar: Callable[..., Any] = field(repr=False, compare=False, default=None)  # type: ignore[assignment]
    vector: Callable[..., Any] = field(repr=False, compare=False, default=None)  # type: ignore[assignment]


def denominators(
    model: LPVModel, entry_texts: Mapping[str, Sequence[Sequence[str]]]
) -> list[Denominator]:
    """The θ-dependent denominators of A and B, with the entries they divide.

    ``entry_texts`` gives the entries as written in the spec (``entry_texts["A"][r][c]``),
    for the messages; an entry without a text is shown as sympy prints it.
    """
    if model.exact is not None:
        return _exact_denominators(model, entry_texts)
    import sympy

    from lpvtool.numerics.evaluate import lambdify_safe

    found: dict[str, tuple[sympy.Expr, list[str]]] = {}
    for name in ("A", "B"):
        mat = model.matrices[name]
        for r in range(mat.rows):
            for c in range(mat.cols):
                e = mat[r, c]
                if not e.free_symbols:
                    continue
                den = sympy.fraction(sympy.together(e))[1]
                if not den.free_symbols:
                    continue
                text = str(e)
                try:
                    text = str(entry_texts[name][r][c])
                except (KeyError, IndexError, TypeError):
                    pass
                for factor in sympy.factor_list(den)[1]:
                    base = factor[0]
                    if base.free_symbols:
                        key = str(base)
                        found.setdefault(key, (base, []))[1].append(f"{name}[{r}][{c}] = {text}")
    syms = list(model.symbols)
    return [
        Denominator(
            e,
            tuple(entries),
            lambdify_safe(syms, e, modules="math"),
            lambdify_safe(syms, e, modules="numpy"),
        )
        for e, entries in found.values()
    ]


def _entry_text(
    entry_texts: Mapping[str, Sequence[Sequence[str]]], name: str, r: int, c: int, shown: str
) -> str:
    try:
        return str(entry_texts[name][r][c])
    except (KeyError, IndexError, TypeError):
        return shown


def _exact_denominators(
    model: LPVModel, entry_texts: Mapping[str, Sequence[Sequence[str]]]
) -> list[Denominator]:
    """:func:`denominators` from the exact entries.

    The irreducible factors (flint) of each reduced denominator that vary with θ,
    compiled from their coefficients.
    """
    from lpvtool.numerics.exact import Exact, sympy_text
    from lpvtool.numerics.exact_code import entry_functions

    assert model.exact is not None
    names = model.parameter_names
    found: dict[str, tuple[Exact, list[str]]] = {}
    for name in ("A", "B"):
        rows, cols = model.shape(name)
        for k, e in enumerate(model.exact[name]):
            r, c = divmod(k, cols)
            if not e.free_parameters() or e.den.is_constant():
                continue
            one = e.den.context().from_dict({}) + 1
            text = _entry_text(entry_texts, name, r, c, sympy_text(e) or str(e))
            for base, _ in e.den.factor()[1]:
                factor = Exact(base, one, e.parameters, e.atoms)
                if factor.free_parameters():
                    key = str(factor)
                    found.setdefault(key, (factor, []))[1].append(f"{name}[{r}][{c}] = {text}")
    out = []
    for factor, entries in found.values():
        scalar = entry_functions([factor], names, module="math")
        vector = entry_functions([factor], names, module="numpy")
        out.append(
            Denominator(
                sympy_text(factor) or str(factor),
                tuple(entries),
                lambda *th, f=scalar: f(*th)[0],
                lambda *th, f=vector: f(*th)[0],
            )
        )
    return out


def fmt_theta(names: Sequence[str], theta: np.ndarray, width: np.ndarray) -> str:
    """``E = 20, R = 0.1`` (values below 1e-12 of the box width shown as 0)."""
    parts = []
    for nm, v, w in zip(names, theta, width, strict=True):
        v = 0.0 if abs(v) < 1e-12 * w else float(v)
        parts.append(f"{nm} = {v:.6g}")
    return ", ".join(parts)


def singular_time(
    model: LPVModel,
    scenario: Scenario,
    dens: Sequence[Denominator],
    grid: np.ndarray,
    theta_grid: np.ndarray,
) -> tuple[float, Denominator] | None:
    """The first t in [0, t_final] where a denominator of A or B vanishes along θ(t)."""
    best: tuple[float, Denominator] | None = None
    sig = scenario.signals
    for den in dens:
        fv, fs = den.vector, den.scalar
        with np.errstate(all="ignore"):
            values = np.broadcast_to(np.asarray(fv(*theta_grid.T), dtype=float), grid.shape).copy()

        def f(t: float, fs: Callable[..., Any] = fs) -> float:
            return float(fs(*sig.at(t)))

        # a switch time between grid points can flip the sign without a root: brentq
        # would then converge to the jump, which is still where the plant stops being valid.
        roots = sign_change_roots(f, grid, values)
        if roots:
            t0 = min(roots)
            if best is None or t0 < best[0]:
                best = (t0, den)
    return best


def box_crossings(
    sig: ParameterSignals,
    lower: np.ndarray,
    upper: np.ndarray,
    grid: np.ndarray,
    theta: np.ndarray | None = None,
) -> list[float]:
    """Where θ_j(t) crosses a bound (widened by the box tolerance), from a θ(t) scan.

    ``theta`` is θ on ``grid`` when the caller has it already.
    """
    tol = BOX_TOLERANCE * (upper - lower)
    theta = sig.on(grid) if theta is None else theta
    out: list[float] = []
    for j in range(lower.size):
        for bound, sign in ((lower[j] - tol[j], 1.0), (upper[j] + tol[j], -1.0)):

            def f(t: float, j: int = j, bound: float = bound, sign: float = sign) -> float:
                return sign * (float(sig.at(t)[j]) - bound)

            out.extend(sign_change_roots(f, grid, sign * (theta[:, j] - bound)))
    return out


def intervals_outside(
    sig: ParameterSignals,
    lower: np.ndarray,
    upper: np.ndarray,
    cuts: Sequence[float],
    t_end: float,
) -> tuple[tuple[float, float], ...]:
    """Partition [0, t_end] at the cuts; keep (merged) pieces whose midpoint is outside."""
    tol = BOX_TOLERANCE * (upper - lower)
    points = sorted({0.0, t_end, *(c for c in cuts if 0.0 < c < t_end)})
    if len(points) < 2:
        theta = sig.at(0.0)
        outside = bool(np.any((theta < lower - tol) | (theta > upper + tol)))
        return ((0.0, 0.0),) if outside else ()
    mids = np.array([(a + b) / 2 for a, b in zip(points[:-1], points[1:], strict=True)])
    theta = sig.on(mids)
    outside = np.any((theta < lower - tol) | (theta > upper + tol), axis=1)
    intervals: list[list[float]] = []
    for (a, b), out in zip(zip(points[:-1], points[1:], strict=True), outside, strict=True):
        if not out:
            continue
        if intervals and intervals[-1][1] == a:
            intervals[-1][1] = b
        else:
            intervals.append([a, b])
    return tuple((float(a), float(b)) for a, b in intervals)


def describe_intervals(intervals: Sequence[tuple[float, float]], limit: int = 6) -> str:
    """``[a, b], [c, d] and 3 more``."""
    parts = [f"[{a:.6g}, {b:.6g}]" for a, b in intervals[:limit]]
    more = f" and {len(intervals) - limit} more" if len(intervals) > limit else ""
    return ", ".join(parts) + more


def true_intervals(t: np.ndarray, flags: np.ndarray) -> list[tuple[float, float]]:
    """The time intervals where ``flags`` holds."""
    out: list[tuple[float, float]] = []
    start: float | None = None
    for ti, f in zip(t, flags, strict=True):
        if f and start is None:
            start = float(ti)
        if not f and start is not None:
            out.append((start, float(ti)))
            start = None
    if start is not None:
        out.append((start, float(t[-1])))
    return out
