"""θ(t) of a scenario: the parameter signals, evaluated at one time or on arrays.

Split from :mod:`lpvtool.spec.scenarios` (which reads them) to keep each module under the
size limit; :class:`ParameterSignals` is re-exported there.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from lpvtool.spec.signal_eval import sympy_table as _sympy_table

if TYPE_CHECKING:
    import sympy

__all__ = ["ParameterSignals", "sign_change_roots"]


def _heaviside_scalar(x: float, h0: float = 1.0) -> float:
    return 1.0 if x > 0 else (float(h0) if x == 0 else 0.0)


@dataclass(frozen=True)
class ParameterSignals:
    """θ(t): one expression of ``t`` per parameter, compiled once.

    Attributes
    ----------
    names
        Parameter names, in spec order.
    texts
        The expression texts as written in the spec.
    expressions
        The parsed sympy expressions in :data:`T_SYMBOL` (constants substituted); lazy
        (parsed on first use) when the loader read the spec on python-flint.
    exact
        The signals as exact values over ``("t",)`` (the loader's flint pass), or None
        (read by sympy). With them θ(t), its steps and its derivative are compiled from
        the exact coefficients (:mod:`lpvtool.numerics.exact_code`), without sympy.
    """

    names: tuple[str, ...]
    texts: tuple[str, ...]
    expressions: tuple[sympy.Expr, ...]
    exact: tuple[Any, ...] | None = field(default=None, repr=False, compare=False)

    @cached_property
    def scalar(self) -> Callable[..., Any]:
        """θ(t) compiled for one float t (math module): a list of q floats."""
        if self.exact is not None:
            from lpvtool.numerics.exact_code import entry_functions

            return entry_functions(self.exact, ("t",), module="math")
        # t is the only free symbol (constants are numbers by now), so no spec name can
        # collide here; numeric.lambdify_safe would print 40*pi*t as 40*t*pi and move the
        # recorded trajectories in their last bits.
        import sympy

        return cast(
            Callable[..., Any],
            sympy.lambdify(
                [_sympy_table("T_SYMBOL")],
                list(self.expressions),
                modules=[{"Heaviside": _heaviside_scalar}, "math"],
            ),
        )

    @cached_property
    def _vector(self) -> Callable[..., Any]:
        if self.exact is not None:
            from lpvtool.numerics.exact_code import entry_functions

            return entry_functions(self.exact, ("t",), module="numpy")
        from sympy import lambdify

        t = _sympy_table("T_SYMBOL")
        return cast(Callable[..., Any], lambdify([t], list(self.expressions), modules="numpy"))

    def first_nonfinite(self, times: Sequence[float]) -> tuple[float, int] | None:
        """The first (t, parameter index) where θ(t) is not a finite number, or None.

        Evaluated with the scalar (math) code, so that loading a spec does not wait for
        the numpy code of :meth:`on` to compile; a math domain or overflow error counts
        as not finite, as numpy's nan and inf do.
        """
        for t in times:
            try:
                values = self.scalar(float(t))
            except (ArithmeticError, ValueError):
                values = None
            for j in range(len(self.names)):
                try:
                    ok = values is not None and math.isfinite(float(values[j]))
                except (TypeError, ValueError, OverflowError):
                    ok = False
                if not ok:
                    return float(t), j
        return None

    def at(self, t: float) -> np.ndarray:
        """θ(t) at one time, shape (q,)."""
        return np.array(self.scalar(float(t)), dtype=float)

    def on(self, t: np.ndarray) -> np.ndarray:
        """θ(t) on many times, shape (M, q)."""
        tt = np.asarray(t, dtype=float)
        with np.errstate(all="ignore"):
            values = self._vector(tt)
        return np.stack(
            [np.broadcast_to(np.asarray(v, dtype=float), tt.shape) for v in values], axis=-1
        )

    @cached_property
    def switch_arguments(self) -> tuple[Any, ...]:
        """The arguments g(t) of every ``step(g(t))``: θ jumps where they cross 0.

        sympy expressions, or exact values when the signals are (:attr:`exact`).
        """
        if self.exact is not None:
            from lpvtool.numerics.exact_code import step_arguments

            seen: dict[str, Any] = {}
            for value in self.exact:
                for g in step_arguments(value):
                    if g.depends_on(("t",)):
                        seen.setdefault(str(g), g)
            return tuple(seen.values())
        import sympy

        found: dict[str, sympy.Expr] = {}
        for e in self.expressions:
            for h in e.atoms(sympy.Heaviside):
                found.setdefault(str(h.args[0]), h.args[0])
        return tuple(found.values())

    def _switch_functions(self, g: Any) -> tuple[Callable[[float], float], Callable[..., Any]]:
        """g(t) compiled for one float t, and for arrays."""
        if self.exact is not None:
            from lpvtool.numerics.exact_code import entry_functions

            one = entry_functions([g], ("t",), module="math")
            many = entry_functions([g], ("t",), module="numpy")
            return (lambda t: float(one(t)[0])), (lambda tt: many(tt)[0])
        import sympy

        t = _sympy_table("T_SYMBOL")
        scalar = cast(Callable[[float], float], sympy.lambdify([t], g, modules="math"))
        return scalar, sympy.lambdify([t], g, modules="numpy")

    def switch_times(self, t_final: float, *, grid: int = 20001) -> tuple[float, ...]:
        """Times in (0, t_final) where a ``step`` argument crosses 0 (θ may jump there)."""
        times: set[float] = set()
        tt = np.linspace(0.0, t_final, grid)
        for g in self.switch_arguments:
            scalar, vector = self._switch_functions(g)
            with np.errstate(all="ignore"):
                values = np.broadcast_to(np.asarray(vector(tt), dtype=float), tt.shape)
            times.update(sign_change_roots(scalar, tt, values))
        return tuple(sorted(t for t in times if 0.0 < t < t_final))


def sign_change_roots(
    f: Callable[[float], float], tt: np.ndarray, values: np.ndarray
) -> list[float]:
    """Roots of f between grid samples where it changes sign or is exactly 0."""
    import scipy.optimize  # only when a scenario runs: the loader does not need it

    roots: list[float] = []
    finite = np.isfinite(values)
    zero = np.flatnonzero(finite & (values == 0.0))
    roots.extend(float(tt[i]) for i in zero)
    sign = np.sign(values)
    change = np.flatnonzero(finite[:-1] & finite[1:] & (sign[:-1] * sign[1:] < 0))
    for i in change:
        roots.append(float(scipy.optimize.brentq(f, tt[i], tt[i + 1], xtol=1e-15)))
    return roots
