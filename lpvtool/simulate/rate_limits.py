"""Where a scenario's θ(t) breaks the spec's declared rate bounds (as box exits are flagged).

A rate-bounded certificate (:mod:`lpvtool.lmi.pdlf.solve`) covers only trajectories with
lo_k ≤ dθ_k/dt ≤ hi_k.  dθ/dt is differentiated symbolically from the scenario's
expressions (sympy's, or the exact values' own chain rule,
:func:`lpvtool.numerics.exact_code.derivative_functions`, when the loader read them on
python-flint); a step (Heaviside) is a jump, an infinite rate.  The derivative is then
evaluated on a scan of the run, so a violation narrower than the scan step can be missed
(the message says how it was found).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from lpvtool.spec.scenarios import ParameterSignals

__all__ = ["rate_warnings"]


def _jumps_and_derivative(signals: ParameterSignals, j: int) -> tuple[bool, Callable[..., Any]]:
    """Whether θ_j jumps (a step of t), and dθ_j/dt compiled for numpy arrays of t."""
    if signals.exact is not None:
        from lpvtool.numerics.exact_code import derivative_functions, step_arguments

        value = signals.exact[j]
        jumps = any(g.depends_on(("t",)) for g in step_arguments(value))
        d = derivative_functions([value], ("t",), 0, module="numpy")
        return jumps, lambda t: d(t)[0]
    import sympy

    from lpvtool.spec.scenarios import T_SYMBOL

    expr = signals.expressions[j]
    jumps = bool(expr.atoms(sympy.Heaviside)) and expr.diff(T_SYMBOL).has(sympy.DiracDelta)
    f = sympy.lambdify([T_SYMBOL], sympy.diff(expr, T_SYMBOL), modules="numpy")
    return jumps, f


def rate_warnings(
    signals: ParameterSignals,
    rates: Sequence[tuple[float, float] | None],
    t: np.ndarray,
) -> list[str]:
    """Warnings for each parameter whose dθ/dt leaves its declared [lo, hi] on ``t``."""
    out = []
    for j, (name, bound) in enumerate(zip(signals.names, rates, strict=True)):
        if bound is None:
            continue
        lo, hi = bound
        jumps, f = _jumps_and_derivative(signals, j)
        if jumps:
            out.append(
                f"{name}(t) jumps (a step), an infinite rate, but the spec "
                f"declares {lo:g} ≤ d{name}/dt ≤ {hi:g}: the rate-bounded certificates do not "
                "cover this run"
            )
            continue
        with np.errstate(all="ignore"):
            vals = np.broadcast_to(np.asarray(f(t), dtype=float), t.shape)
        bad = (vals < lo) | (vals > hi) | ~np.isfinite(vals)
        if bad.any():
            k = int(np.argmax(np.where(np.isfinite(vals), np.abs(vals), np.inf)))
            out.append(
                f"d{name}/dt reaches {vals[k]:.4g}/s at t = {t[k]:.6g} s, outside the declared "
                f"[{lo:g}, {hi:g}] (found on a {len(t)}-point scan, on "
                f"{100 * bad.mean():.3g} % of it): the rate-bounded certificates do not cover "
                "this run"
            )
    return out
