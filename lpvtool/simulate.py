"""Closed-loop simulation of the paper's Section 4: scenarios → :class:`SimulationResult`.

A scenario (``simulations.NAME`` in the spec) gives θ(t) as expressions of ``t``, the
initial state, the plant (the symbolic model, or its polytopic form), where the
controller's α comes from (the ``scheduling``) and which controller runs:

``regulation``
    u = −K(α)x, K(α) = Σ α_i K_i (eqs. 9–10; Section 4.1, Figs. 5–7).
``tracking1``
    LPV control 1, eq. (33): ξ̇_i = (A_iᵀ − P_iB_iR⁻¹B_iᵀ)ξ_i − Q x̄_d,
    u = −K(α)x − Σ α_i R⁻¹B_iᵀξ_i (the paper has Q = R = I).
``tracking2``
    LPV control 2, Fig. 8: u = u_d − K(α)(x − x_d), with u_d the least-squares
    solution of 0 = A x_d + B u_d (eq. 34 for the buck converter: u_d = v_d/E).
``tracking3``
    LPV control 3, eqs. (35)–(36): an integrator ẋ_o = x_d − x, LQR gains
    [K_o,i K_i] redesigned on the ε-augmented vertex systems, u = −K_o(α)x_o − K(α)x.

Scheduling (where α comes from):

``measured``
    α(θ(t)) of eq. (8), with θ clipped to the box where it leaves it.
``estimated``
    Proposition 3.3, eq. (28): α_i = 1 − ‖x_i − x‖₂, x_i the states of the vertex
    LTI closed loops (the same controller at vertex i) run alongside the plant from
    the same initial state. ``alpha: raw`` uses the formula as written (Σα ≠ 1,
    α may be negative); ``alpha: normalised`` clips at 0 and scales to Σα = 1,
    falling back to the nearest vertex when every α_i clips to 0.
``nearest``
    eq. (29): the one-hot α of the vertex with the smallest 1 − α_i.

Integration uses :func:`scipy.integrate.solve_ivp` (LSODA by default; Radau, BDF) with the
analytic Jacobian of the closed loop. The matrices come from sympy ``lambdify``
compiled once (never ``subs``). θ(t) depends on t only, so everything that depends
on θ is cached per time point; in the measured, unsaturated case the closed loop is
affine in the state and its right-hand side is one matrix-vector product.

Where θ(t) leaves the box is found with ``solve_ivp`` events; where the symbolic
plant is singular (a denominator of A or B vanishes along θ(t)), the integration
stops just before that time and the partial trajectory carries the reason.

This module is pure: it does not print and writes no files (see :func:`trajectory_csv`
and :func:`simulation_report` for text and JSON-ready data).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Literal, cast

import numpy as np
import scipy.integrate
import scipy.optimize
import sympy
import yaml
from yaml.nodes import MappingNode, Node, SequenceNode

from .design import DesignOptions, GainResult, VertexGains, design_at_vertices, lqr_gain
from .errors import DesignError, SpecError
from .model import LPVModel, build_model
from .polytope import BOX_TOLERANCE
from .spec import DEFAULT_FUNCTIONS, ExpressionError, parse_expression
from .spec.expr import did_you_mean
from .spec.types import DesignSpec, Spec

__all__ = [
    "SCENARIO_KEYS",
    "STEP_FUNCTIONS",
    "AugmentedVertices",
    "Metrics",
    "ParameterSignals",
    "Scenario",
    "SimulationResult",
    "SolverSettings",
    "SolverStats",
    "Trajectory",
    "augmented_model_vertices",
    "csv_columns",
    "parse_scenarios",
    "run_simulations",
    "simulate",
    "simulation_report",
    "trajectory_csv",
]

PlantKind = Literal["true", "polytopic"]
Scheduling = Literal["measured", "estimated", "nearest"]
AlphaVariant = Literal["raw", "normalised"]
ControllerKind = Literal["regulation", "tracking1", "tracking2", "tracking3"]
Method = Literal["Radau", "BDF", "LSODA"]

SCHEDULING_MODES: tuple[Scheduling, ...] = ("measured", "estimated", "nearest")
CONTROLLERS: tuple[ControllerKind, ...] = ("regulation", "tracking1", "tracking2", "tracking3")
METHODS: tuple[Method, ...] = ("Radau", "BDF", "LSODA")

#: Keys a scenario may have (see the README's table).
SCENARIO_KEYS: tuple[str, ...] = (
    "description",
    "t_final",
    "x0",
    "parameters",
    "plant",
    "scheduling",
    "compare",
    "alpha",
    "initial_vertex",
    "controller",
    "reference",
    "epsilon",
    "epsilon_in_plant",
    "saturation",
    "units",
    "method",
    "rtol",
    "atol",
    "max_step",
    "samples",
    "steady_state_tol",
)
#: Keys of ``simulations`` that are not scenarios.
_RESERVED_KEYS: tuple[str, ...] = ("units",)

#: Uniform output times added to the solver's steps when a scenario sets no ``samples``.
DENSE_SAMPLES = 1001

#: The time symbol of parameter signals.
T_SYMBOL = sympy.Symbol("t", real=True)


def _step(argument: sympy.Expr) -> sympy.Expr:
    """Heaviside step with step(0) = 1, so ``15 - 2*step(t - 0.005)`` is 13 from t = 0.005 on."""
    return sympy.Heaviside(argument, 1)


#: The functions a parameter signal may call: the spec's functions plus ``step``.
STEP_FUNCTIONS: Mapping[str, Callable[[sympy.Expr], sympy.Expr]] = {
    **DEFAULT_FUNCTIONS,
    "step": _step,
}


def _heaviside_scalar(x: float, h0: float = 1.0) -> float:
    return 1.0 if x > 0 else (float(h0) if x == 0 else 0.0)


def _readonly(array: Any, dtype: Any = np.float64) -> np.ndarray:
    out = np.array(array, dtype=dtype, copy=True)
    out.flags.writeable = False
    return out


# ---------------------------------------------------------------------------
# scenarios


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
        The parsed sympy expressions in :data:`T_SYMBOL` (constants substituted).
    """

    names: tuple[str, ...]
    texts: tuple[str, ...]
    expressions: tuple[sympy.Expr, ...]

    @cached_property
    def scalar(self) -> Callable[..., Any]:
        """θ(t) compiled for one float t (math module): a list of q floats."""
        return cast(
            Callable[..., Any],
            sympy.lambdify(
                [T_SYMBOL],
                list(self.expressions),
                modules=[{"Heaviside": _heaviside_scalar}, "math"],
            ),
        )

    @cached_property
    def _vector(self) -> Callable[..., Any]:
        return cast(
            Callable[..., Any], sympy.lambdify([T_SYMBOL], list(self.expressions), modules="numpy")
        )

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
    def switch_arguments(self) -> tuple[sympy.Expr, ...]:
        """The arguments g(t) of every ``step(g(t))``: θ jumps where they cross 0."""
        found: dict[str, sympy.Expr] = {}
        for e in self.expressions:
            for h in e.atoms(sympy.Heaviside):
                found.setdefault(str(h.args[0]), h.args[0])
        return tuple(found.values())

    def switch_times(self, t_final: float, *, grid: int = 20001) -> tuple[float, ...]:
        """Times in (0, t_final) where a ``step`` argument crosses 0 (θ may jump there)."""
        times: set[float] = set()
        tt = np.linspace(0.0, t_final, grid)
        for g in self.switch_arguments:
            scalar = cast(Callable[[float], float], sympy.lambdify([T_SYMBOL], g, modules="math"))
            vector = sympy.lambdify([T_SYMBOL], g, modules="numpy")
            with np.errstate(all="ignore"):
                values = np.broadcast_to(np.asarray(vector(tt), dtype=float), tt.shape)
            times.update(_sign_change_roots(scalar, tt, values))
        return tuple(sorted(t for t in times if 0.0 < t < t_final))


def _sign_change_roots(
    f: Callable[[float], float], tt: np.ndarray, values: np.ndarray
) -> list[float]:
    """Roots of f between grid samples where it changes sign or is exactly 0."""
    roots: list[float] = []
    finite = np.isfinite(values)
    zero = np.flatnonzero(finite & (values == 0.0))
    roots.extend(float(tt[i]) for i in zero)
    sign = np.sign(values)
    change = np.flatnonzero(finite[:-1] & finite[1:] & (sign[:-1] * sign[1:] < 0))
    for i in change:
        roots.append(float(scipy.optimize.brentq(f, tt[i], tt[i + 1], xtol=1e-15)))
    return roots


@dataclass(frozen=True)
class SolverSettings:
    """How ``solve_ivp`` is called.

    Attributes
    ----------
    method
        ``LSODA`` (default: ODEPACK's stiff/non-stiff switcher, 2–4× faster than
        ``Radau`` on the buck converter at equal tolerances), ``Radau`` or ``BDF``;
        all get the analytic Jacobian.
    rtol, atol
        Tolerances passed to ``solve_ivp``.
    max_step
        Largest step (``inf``: no limit).
    samples
        None: report the solver's own steps; else that many uniform output times.
    """

    method: Method = "LSODA"
    rtol: float = 1e-6
    atol: float = 1e-9
    max_step: float = math.inf
    samples: int | None = None


@dataclass(frozen=True)
class Scenario:
    """One validated scenario of ``simulations``.

    Attributes
    ----------
    name
        The key under ``simulations``.
    t_final
        Simulated time [0, t_final].
    x0
        Initial state, shape (n,).
    signals
        θ(t).
    plant
        ``true``: A(θ(t)), B(θ(t)) from the symbolic model; ``polytopic``:
        Σ α_i(θ(t)) A_i, Σ α_i(θ(t)) B_i (θ clipped to the box for α).
    scheduling
        One or several modes; several (key ``compare``) are overlaid.
    alpha
        The variant of eq. (28) for ``estimated`` (and the fallback of ``nearest``).
    initial_vertex
        0-based vertex that ``nearest`` prefers among vertex loops at the same
        distance (at t = 0 all of them start at x0).
    controller
        ``regulation``, ``tracking1``, ``tracking2`` or ``tracking3``.
    x_d
        The reference (x̄_d of eq. 33 for ``tracking1``, x_d otherwise), shape (n,).
    epsilon
        ε of eq. (35) (``tracking3``).
    epsilon_in_plant
        Whether the simulated dynamics keep the εx_o term of eq. (35).
    saturation
        (lower, upper) bounds of u, each shape (m,), or None.
    units
        Name → unit for the axes (states, inputs, parameters, ``t``).
    solver
        Integration settings.
    steady_state_tol
        Relative residual of 0 = A x_d + B u_d above which u_d is not exact.
    description
        Free text.
    """

    name: str
    t_final: float
    x0: np.ndarray
    signals: ParameterSignals
    plant: PlantKind = "true"
    scheduling: tuple[Scheduling, ...] = ("measured",)
    alpha: AlphaVariant = "normalised"
    initial_vertex: int = 0
    controller: ControllerKind = "regulation"
    x_d: np.ndarray | None = None
    epsilon: float = 1e-3
    epsilon_in_plant: bool = True
    saturation: tuple[np.ndarray, np.ndarray] | None = None
    units: Mapping[str, str] = field(default_factory=dict)
    solver: SolverSettings = field(default_factory=SolverSettings)
    steady_state_tol: float = 1e-8
    description: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "x0", _readonly(self.x0))
        if self.x_d is not None:
            object.__setattr__(self, "x_d", _readonly(self.x_d))
        if self.saturation is not None:
            lo, hi = self.saturation
            object.__setattr__(self, "saturation", (_readonly(lo), _readonly(hi)))
        object.__setattr__(self, "units", dict(self.units))

    def settings(self) -> dict[str, Any]:
        """JSON-ready echo of the settings."""
        sat = None
        if self.saturation is not None:
            sat = [
                [_finite_or_none(a), _finite_or_none(b)]
                for a, b in zip(*self.saturation, strict=True)
            ]
        return {
            "t_final": self.t_final,
            "x0": self.x0.tolist(),
            "parameters": dict(zip(self.signals.names, self.signals.texts, strict=True)),
            "plant": self.plant,
            "scheduling": list(self.scheduling),
            "alpha": self.alpha,
            "initial_vertex": self.initial_vertex + 1,
            "controller": self.controller,
            "x_d": None if self.x_d is None else self.x_d.tolist(),
            "epsilon": self.epsilon if self.controller == "tracking3" else None,
            "epsilon_in_plant": self.epsilon_in_plant if self.controller == "tracking3" else None,
            "saturation": sat,
            "units": dict(self.units),
            "method": self.solver.method,
            "rtol": self.solver.rtol,
            "atol": self.solver.atol,
            "max_step": _finite_or_none(self.solver.max_step),
            "samples": self.solver.samples,
        }


def _finite_or_none(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


class _Where:
    """Line/column of the nodes under ``simulations``, from re-composing the YAML text."""

    def __init__(self, spec: Spec, text: str | None) -> None:
        self.file = spec.file
        self.locations: dict[str, tuple[int, int]] = {
            k: v for k, v in spec.locations.items() if k.startswith("simulations")
        }
        if text is not None:
            try:
                root = yaml.compose(text, Loader=yaml.SafeLoader)
            except yaml.YAMLError:
                root = None
            if isinstance(root, MappingNode):
                for key, value in root.value:
                    if getattr(key, "value", None) == "simulations":
                        self._walk(value, "simulations")

    def _walk(self, node: Node, path: str) -> None:
        self.locations.setdefault(path, (node.start_mark.line + 1, node.start_mark.column + 1))
        if isinstance(node, MappingNode):
            for key, value in node.value:
                self._walk(value, f"{path}.{key.value}")
        elif isinstance(node, SequenceNode):
            for i, item in enumerate(node.value):
                self._walk(item, f"{path}[{i}]")

    def error(self, message: str, path: str) -> SpecError:
        line, column = self.locations.get(path, (None, None))
        if line is None:  # point at the closest enclosing node we know
            parent = path
            while line is None and ("." in parent or "[" in parent):
                parent = parent[: max(parent.rfind("."), parent.rfind("["))]
                line, column = self.locations.get(parent, (None, None))
        return SpecError(message, file=self.file, path=path, line=line, column=column)


class _Reader:
    """Validate one scenario mapping from ``spec.raw``."""

    def __init__(self, spec: Spec, where: _Where) -> None:
        self.spec = spec
        self.where = where
        self.constants: dict[str, sympy.Expr] = dict(spec.constants)

    def fail(self, message: str, path: str) -> SpecError:
        return self.where.error(message, path)

    def number(self, value: object, path: str, what: str) -> float:
        if isinstance(value, bool) or value is None:
            raise self.fail(f"expected {what}, found {value!r}", path)
        if isinstance(value, int | float):
            v = float(value)
        elif isinstance(value, str):
            try:
                expr = parse_expression(value, self.constants)
            except ExpressionError as exc:
                raise self.fail(f"in {value!r}: {exc}", path) from None
            if expr.free_symbols:
                raise self.fail(f"expected {what} (a number), found {value!r}", path)
            v = float(expr)
        else:
            raise self.fail(f"expected {what}, found {type(value).__name__}", path)
        if not math.isfinite(v):
            raise self.fail(f"expected {what}, found the non-finite {value!r}", path)
        return v

    def vector(self, value: object, path: str, names: Sequence[str], what: str) -> np.ndarray:
        if isinstance(value, Mapping):
            unknown = [k for k in value if k not in names]
            if unknown:
                k = str(unknown[0])
                raise self.fail(
                    f"unknown {what} name '{k}'{did_you_mean(k, names)} "
                    f"(expected {', '.join(names)})",
                    f"{path}.{k}",
                )
            missing = [k for k in names if k not in value]
            if missing:
                raise self.fail(f"missing {', '.join(missing)}", path)
            return np.array([self.number(value[k], f"{path}.{k}", "a number") for k in names])
        if not isinstance(value, list):
            raise self.fail(
                f"expected a list of {len(names)} numbers ({', '.join(names)}), "
                f"found {type(value).__name__}",
                path,
            )
        if len(value) != len(names):
            raise self.fail(
                f"expected {len(names)} numbers ({', '.join(names)}), found {len(value)}", path
            )
        return np.array([self.number(v, f"{path}[{i}]", "a number") for i, v in enumerate(value)])

    def choice(self, value: object, path: str, options: Sequence[str]) -> str:
        text = str(value) if isinstance(value, str) else None
        if text == "normalized":
            text = "normalised"
        if text not in options:
            hint = did_you_mean(str(value), options) if isinstance(value, str) else ""
            raise self.fail(f"expected one of {', '.join(options)}, found {value!r}{hint}", path)
        return cast(str, text)

    def signals(self, value: object, path: str, t_final: float) -> ParameterSignals:
        names = tuple(p.name for p in self.spec.parameters)
        if not isinstance(value, Mapping):
            raise self.fail(
                "expected a mapping of each parameter to an expression of t, e.g. "
                f'{{{names[0]}: "1 + sin(t)"}}',
                path,
            )
        for key in value:
            if key not in names:
                raise self.fail(
                    f"unknown parameter '{key}'{did_you_mean(str(key), names)} "
                    f"(parameters: {', '.join(names)})",
                    f"{path}.{key}",
                )
        missing = [n for n in names if n not in value]
        if missing:
            raise self.fail(
                f"every parameter needs a signal θ(t); missing {', '.join(missing)} "
                f'(e.g. {missing[0]}: "1 + 0.5*sin(2*pi*t)"; steps as "15 - 2*step(t - 0.005)")',
                path,
            )
        if "t" in self.constants:
            raise self.fail(
                "the constant 't' clashes with time t in parameter signals; rename it", path
            )
        texts, exprs = [], []
        names_map: dict[str, sympy.Expr] = {**self.constants, "t": T_SYMBOL}
        for n in names:
            raw = value[n]
            p = f"{path}.{n}"
            if isinstance(raw, bool) or not isinstance(raw, int | float | str):
                raise self.fail(f"expected a number or an expression of t, found {raw!r}", p)
            text = str(raw)
            try:
                expr = parse_expression(text, names_map, functions=STEP_FUNCTIONS)
            except ExpressionError as exc:
                raise self.fail(f"in {text!r}: {exc}", p) from None
            texts.append(text)
            exprs.append(expr)
        sig = ParameterSignals(names, tuple(texts), tuple(exprs))
        grid = np.linspace(0.0, t_final, 2001)
        values = sig.on(grid)
        bad = ~np.isfinite(values)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise self.fail(
                f"{names[j]}(t) = {texts[j]!r} is not finite at t = {grid[i]:g}",
                f"{path}.{names[j]}",
            )
        return sig

    def saturation(self, value: object, path: str) -> tuple[np.ndarray, np.ndarray]:
        inputs = self.spec.inputs
        m = len(inputs)

        def pair(v: object, p: str) -> tuple[float, float]:
            if not (isinstance(v, list) and len(v) == 2):
                raise self.fail(f"expected [lower, upper], found {v!r}", p)
            lo = -math.inf if v[0] is None else self.number(v[0], f"{p}[0]", "a lower bound")
            hi = math.inf if v[1] is None else self.number(v[1], f"{p}[1]", "an upper bound")
            if not lo < hi:
                raise self.fail(f"expected lower < upper, found [{lo:g}, {hi:g}]", p)
            return lo, hi

        if isinstance(value, Mapping):
            bounds = {k: pair(v, f"{path}.{k}") for k, v in value.items()}
            for k in bounds:
                if k not in inputs:
                    raise self.fail(
                        f"unknown input '{k}'{did_you_mean(str(k), inputs)}", f"{path}.{k}"
                    )
            los = [bounds.get(k, (-math.inf, math.inf))[0] for k in inputs]
            his = [bounds.get(k, (-math.inf, math.inf))[1] for k in inputs]
        elif isinstance(value, list) and len(value) == 2 and not isinstance(value[0], list):
            lo, hi = pair(value, path)
            los, his = [lo] * m, [hi] * m
        elif isinstance(value, list) and len(value) == m:
            pairs = [pair(v, f"{path}[{i}]") for i, v in enumerate(value)]
            los, his = [p[0] for p in pairs], [p[1] for p in pairs]
        else:
            raise self.fail(
                f"expected [lower, upper] for every input, {m} such pairs, or "
                f"{{input: [lower, upper]}}, found {value!r}",
                path,
            )
        return np.array(los, dtype=float), np.array(his, dtype=float)

    def units(self, value: object, path: str) -> dict[str, str]:
        if value is None:
            return {}
        if not isinstance(value, Mapping):
            raise self.fail("expected a mapping of names to units, e.g. {v_c: V}", path)
        return {str(k): str(v) for k, v in value.items()}

    def scenario(self, name: str, data: object, shared_units: Mapping[str, str]) -> Scenario:
        path = f"simulations.{name}"
        if not isinstance(data, Mapping):
            raise self.fail(
                "expected a scenario mapping (t_final, x0, parameters, controller, ...), "
                f"found {type(data).__name__}",
                path,
            )
        for key in data:
            if key not in SCENARIO_KEYS:
                raise self.fail(
                    f"unknown key '{key}'{did_you_mean(str(key), SCENARIO_KEYS)} "
                    f"(allowed here: {', '.join(SCENARIO_KEYS)})",
                    f"{path}.{key}",
                )
        for key in ("t_final", "parameters"):
            if key not in data:
                raise self.fail(f"missing required key '{key}'", f"{path}.{key}")
        spec = self.spec
        n = spec.n_states
        n_vertices = 2 ** len(spec.parameters)
        t_final = self.number(data["t_final"], f"{path}.t_final", "a positive time")
        if t_final <= 0:
            raise self.fail(f"expected t_final > 0, found {t_final:g}", f"{path}.t_final")
        x0 = (
            self.vector(data["x0"], f"{path}.x0", spec.states, "state")
            if "x0" in data
            else np.zeros(n)
        )
        signals = self.signals(data["parameters"], f"{path}.parameters", t_final)
        plant_raw = data.get("plant", True)
        if plant_raw is True or plant_raw == "true":
            plant: PlantKind = "true"
        elif plant_raw == "polytopic":
            plant = "polytopic"
        else:
            raise self.fail(f"expected true or polytopic, found {plant_raw!r}", f"{path}.plant")
        if "compare" in data:
            if "scheduling" in data:
                raise self.fail(
                    "give either scheduling (one mode) or compare (a list of modes to overlay)",
                    f"{path}.compare",
                )
            modes_raw = data["compare"]
            if not isinstance(modes_raw, list) or not modes_raw:
                raise self.fail(
                    "expected a list of scheduling modes, e.g. [measured, estimated]",
                    f"{path}.compare",
                )
            modes = tuple(
                cast(Scheduling, self.choice(v, f"{path}.compare[{i}]", SCHEDULING_MODES))
                for i, v in enumerate(modes_raw)
            )
            if len(set(modes)) != len(modes):
                raise self.fail(f"a mode is listed twice: {list(modes)}", f"{path}.compare")
        else:
            modes = (
                cast(
                    Scheduling,
                    self.choice(
                        data.get("scheduling", "measured"), f"{path}.scheduling", SCHEDULING_MODES
                    ),
                ),
            )
        alpha = cast(
            AlphaVariant,
            self.choice(data.get("alpha", "normalised"), f"{path}.alpha", ("raw", "normalised")),
        )
        initial_vertex = 0
        if "initial_vertex" in data:
            v = data["initial_vertex"]
            if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= n_vertices:
                raise self.fail(
                    f"expected a vertex number 1..{n_vertices} (eq. 8 order), found {v!r}",
                    f"{path}.initial_vertex",
                )
            initial_vertex = v - 1
        controller = cast(
            ControllerKind,
            self.choice(data.get("controller", "regulation"), f"{path}.controller", CONTROLLERS),
        )
        x_d = None
        if controller != "regulation":
            ref = data.get("reference")
            if not isinstance(ref, Mapping) or "x_d" not in ref:
                raise self.fail(
                    f"controller {controller} needs reference: {{x_d: [...]}} "
                    f"({n} numbers: {', '.join(spec.states)})",
                    f"{path}.reference",
                )
            extra = [k for k in ref if k != "x_d"]
            if extra:
                raise self.fail(
                    f"unknown key '{extra[0]}' (allowed here: x_d)", f"{path}.reference.{extra[0]}"
                )
            x_d = self.vector(ref["x_d"], f"{path}.reference.x_d", spec.states, "state")
        elif "reference" in data:
            raise self.fail(
                "controller regulation takes no reference (it regulates x to 0); "
                "use tracking1, tracking2 or tracking3",
                f"{path}.reference",
            )
        epsilon = 1e-3
        if "epsilon" in data:
            epsilon = self.number(data["epsilon"], f"{path}.epsilon", "a small positive ε")
            if epsilon <= 0:
                raise self.fail(f"expected ε > 0, found {epsilon:g}", f"{path}.epsilon")
        eps_in_plant = data.get("epsilon_in_plant", True)
        if not isinstance(eps_in_plant, bool):
            raise self.fail(
                f"expected true or false, found {eps_in_plant!r}", f"{path}.epsilon_in_plant"
            )
        saturation = (
            self.saturation(data["saturation"], f"{path}.saturation")
            if data.get("saturation") is not None
            else None
        )
        units = {**shared_units, **self.units(data.get("units"), f"{path}.units")}
        method = cast(Method, self.choice(data.get("method", "LSODA"), f"{path}.method", METHODS))
        rtol = self.number(data.get("rtol", 1e-6), f"{path}.rtol", "a relative tolerance")
        atol = self.number(data.get("atol", 1e-9), f"{path}.atol", "an absolute tolerance")
        for key, v in (("rtol", rtol), ("atol", atol)):
            if v <= 0:
                raise self.fail(f"expected {key} > 0, found {v:g}", f"{path}.{key}")
        max_step = math.inf
        if data.get("max_step") is not None:
            max_step = self.number(data["max_step"], f"{path}.max_step", "a positive step")
            if max_step <= 0:
                raise self.fail(f"expected max_step > 0, found {max_step:g}", f"{path}.max_step")
        samples = data.get("samples")
        if samples is not None and (
            isinstance(samples, bool) or not isinstance(samples, int) or samples < 2
        ):
            raise self.fail(f"expected an integer ≥ 2, found {samples!r}", f"{path}.samples")
        ss_tol = self.number(
            data.get("steady_state_tol", 1e-8), f"{path}.steady_state_tol", "a tolerance"
        )
        description = data.get("description", "")
        return Scenario(
            name=name,
            t_final=t_final,
            x0=x0,
            signals=signals,
            plant=plant,
            scheduling=modes,
            alpha=alpha,
            initial_vertex=initial_vertex,
            controller=controller,
            x_d=x_d,
            epsilon=epsilon,
            epsilon_in_plant=eps_in_plant,
            saturation=saturation,
            units=units,
            solver=SolverSettings(method, rtol, atol, max_step, samples),
            steady_state_tol=ss_tol,
            description=str(description) if description is not None else "",
        )


def parse_scenarios(spec: Spec, *, text: str | None = None) -> tuple[Scenario, ...]:
    """Validate ``simulations`` of a spec into :class:`Scenario` objects.

    Parameters
    ----------
    spec
        The loaded spec; its ``raw["simulations"]`` holds the scenarios.
    text
        The spec's YAML text. When given, it is composed again (safe loader) so that
        errors carry the line and column of the offending node.

    Returns
    -------
    tuple of Scenario
        In file order; empty when the spec has no ``simulations``.

    Raises
    ------
    SpecError
        A malformed scenario, with the key path (and line/column when known).
    """
    raw = spec.raw.get("simulations") if isinstance(spec.raw, Mapping) else None
    if raw is None:
        return ()
    where = _Where(spec, text)
    if not isinstance(raw, Mapping):
        raise where.error("expected a mapping of scenario names to scenarios", "simulations")
    reader = _Reader(spec, where)
    shared_units = reader.units(raw.get("units"), "simulations.units")
    top_units = spec.raw.get("units")
    if isinstance(top_units, Mapping):
        shared_units = {**{str(k): str(v) for k, v in top_units.items()}, **shared_units}
    return tuple(
        reader.scenario(str(name), data, shared_units)
        for name, data in raw.items()
        if name not in _RESERVED_KEYS
    )


# ---------------------------------------------------------------------------
# the augmented design of LPV control 3


@dataclass(frozen=True, eq=False)
class AugmentedVertices:
    """The ε-augmented vertex systems of eq. (35) and their LQR gains.

    z = [x_o; x], ż = A_aug,i z + B_aug,i u + B_ref x_d, with
    A_aug,i = [[0, −I], [εI, A_i]], B_aug,i = [[0], [B_i]], B_ref = [[I], [0]].

    Attributes
    ----------
    A, B
        Shapes (N, 2n, 2n) and (N, 2n, m).
    B_ref
        (2n, n), the x_d input of eq. (35).
    gains
        The LQR design on (A_aug,i, B_aug,i) with Q = I_2n and the given R;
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


#: Hurwitz margin (relative to ‖A_cl‖) accepted for augmented designs whose integrator
#: modes are only stabilised by ε (they sit near −ε/|λ(A_i)|, far inside 1e-10‖A‖).
AUGMENTED_HURWITZ_RTOL = 1e-14


def augmented_model_vertices(
    model: LPVModel, epsilon: float, *, R: np.ndarray | None = None
) -> AugmentedVertices:
    """Build eq. (35) at every vertex and redesign the LQR gains on it (LPV control 3).

    Parameters
    ----------
    model
        The LPV model.
    epsilon
        ε > 0 of eq. (35).
    R
        Input weight (m×m); default I. The state weight is Q = I_2n as in the paper.

    Returns
    -------
    AugmentedVertices
        The augmented matrices, the gains [K_o,i K_i] and notes.

    Raises
    ------
    DesignError
        If a vertex cannot be designed even with the relaxed Hurwitz margin.
    """
    if not epsilon > 0:
        raise DesignError(f"augmented design: expected ε > 0, found {epsilon!r}")
    A = model.at_vertices("A")
    B = model.at_vertices("B")
    N, n, _ = A.shape
    m = B.shape[2]
    zero, eye = np.zeros((n, n)), np.eye(n)
    A_aug = np.array([np.block([[zero, -eye], [epsilon * eye, Ai]]) for Ai in A])
    B_aug = np.array([np.vstack([np.zeros((n, m)), Bi]) for Bi in B])
    R_ = np.eye(m) if R is None else np.asarray(R, dtype=float)
    labels = model.polytope.labels
    results: list[GainResult] = []
    notes: list[str] = []
    relaxed = DesignOptions(hurwitz_rtol=AUGMENTED_HURWITZ_RTOL)
    for i in range(N):
        try:
            g = lqr_gain(A_aug[i], B_aug[i], np.eye(2 * n), R_, label=labels[i])
        except DesignError:
            g = lqr_gain(A_aug[i], B_aug[i], np.eye(2 * n), R_, label=labels[i], options=relaxed)
            slow = max(p.real for p in g.poles_achieved)
            notes.append(
                f"{labels[i]}: the augmented closed loop's slowest pole is {slow:.3g} "
                f"(an integrator direction that only ε stabilises); it is Hurwitz with a "
                f"margin of {AUGMENTED_HURWITZ_RTOL:g}·‖A_cl‖, below the design default"
            )
        results.append(g)
    gains = VertexGains(method="lqr", gains=tuple(results), labels=labels)
    K_aug = gains.K
    B_ref = np.vstack([eye, zero])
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


# ---------------------------------------------------------------------------
# results


@dataclass(frozen=True)
class SolverStats:
    """What ``solve_ivp`` reported, summed over the integration segments."""

    method: str
    nfev: int
    njev: int
    nlu: int
    status: int
    message: str
    segments: int
    steps: int

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class Metrics:
    """Performance figures of one trajectory.

    Attributes
    ----------
    peak_abs_u
        max |u_k(t)| per input.
    settling_time
        Per state: the time after which x_j stays within 2 % of |x_j(t_end) − x_j(0)|
        of its final value x_j(t_end) (None if it never moves).
    settling_time_reference
        Per state (tracking only): the same band around x_d,j; None if x_j does not
        end inside it.
    overshoot
        Per state, in percent of |x_j(t_end) − x_j(0)| beyond the final value.
    steady_state_error
        x(t_end) − x_d (tracking) or x(t_end) (regulation).
    time_outside_box
        Total time with θ(t) outside the parameter box.
    """

    peak_abs_u: tuple[float, ...]
    settling_time: tuple[float | None, ...]
    settling_time_reference: tuple[float | None, ...] | None
    overshoot: tuple[float | None, ...]
    steady_state_error: tuple[float, ...]
    time_outside_box: float

    def as_dict(self, states: Sequence[str], inputs: Sequence[str]) -> dict[str, Any]:
        """JSON-ready form keyed by signal names."""
        out: dict[str, Any] = {
            "peak_abs_u": dict(zip(inputs, self.peak_abs_u, strict=True)),
            "settling_time": dict(zip(states, self.settling_time, strict=True)),
            "settling_band": "2 % of |x(t_end) - x(0)| around x(t_end)",
            "overshoot_percent": dict(zip(states, self.overshoot, strict=True)),
            "steady_state_error": dict(zip(states, self.steady_state_error, strict=True)),
            "time_outside_box": self.time_outside_box,
        }
        if self.settling_time_reference is not None:
            out["settling_time_reference"] = dict(
                zip(states, self.settling_time_reference, strict=True)
            )
        return out


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One integrated run (one scheduling mode) of a scenario.

    Attributes
    ----------
    scheduling
        ``measured``, ``estimated`` or ``nearest``.
    alpha_variant
        ``raw`` or ``normalised`` for ``estimated``; None otherwise.
    t
        Output times (M,). A time where θ jumps appears twice (left and right limit).
    x, u
        States (M, n) and applied inputs (M, m), after saturation.
    theta
        θ(t) as given (not clipped), (M, q).
    alpha
        The α the controller used, (M, N).
    alpha_estimate
        eq. (28) as written, 1 − ‖x_i − x‖, (M, N) for ``estimated``/``nearest``; else None.
    controller_states
        ξ_i (tracking1), x_o (tracking3) and the vertex loops (estimated/nearest), (M, n_z).
    box_intervals
        Intervals [a, b] where θ(t) is outside the parameter box.
    crossing_times
        The times where θ(t) crosses a box bound (solve_ivp events and, if the
        integrator stepped over a short excursion, the θ(t) scan).
    stopped
        None when the run reached t_final; else why it stopped early.
    stats
        The solver's statistics.
    metrics
        :class:`Metrics`.
    notes, warnings
        What the reader should know; warnings are also shown by the CLI.
    """

    scheduling: Scheduling
    alpha_variant: AlphaVariant | None
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    theta: np.ndarray
    alpha: np.ndarray
    alpha_estimate: np.ndarray | None
    controller_states: np.ndarray
    box_intervals: tuple[tuple[float, float], ...]
    crossing_times: tuple[float, ...]
    stopped: str | None
    stats: SolverStats
    metrics: Metrics
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()

    @property
    def t_end(self) -> float:
        """The last time reached."""
        return float(self.t[-1])

    @property
    def label(self) -> str:
        """Legend label of this run."""
        if self.scheduling == "measured":
            return "measured α(θ), eq. (8)"
        if self.scheduling == "estimated":
            return f"estimated α, eq. (28) ({self.alpha_variant})"
        return "nearest vertex, eq. (29)"


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """A scenario and its runs (one per scheduling mode).

    Attributes
    ----------
    scenario
        The scenario.
    model_name
        The plant's name.
    states, inputs, parameters
        Signal names from the spec.
    vertex_labels
        Eq. (8) vertex labels, e.g. ``vertex 2 (E=40, R=0.1)``.
    bounds
        (lower, upper) of the parameter box, each (q,).
    runs
        One :class:`Trajectory` per scheduling mode, in ``scheduling`` order.
    notes, warnings
        Scenario-wide notes (controller design, conventions) and warnings.
    """

    scenario: Scenario
    model_name: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    parameters: tuple[str, ...]
    vertex_labels: tuple[str, ...]
    bounds: tuple[np.ndarray, np.ndarray]
    runs: tuple[Trajectory, ...]
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()

    @property
    def all_warnings(self) -> tuple[str, ...]:
        """Scenario warnings, then the runs', labelled by mode unless every run has it."""
        modes: dict[str, list[str]] = {}
        for run in self.runs:
            for w in run.warnings:
                modes.setdefault(w, []).append(run.scheduling)
        out = list(self.warnings)
        for w, which in modes.items():
            shared = len(which) == len(self.runs)
            out.append(w if shared else f"[{', '.join(which)}] {w}")
        return tuple(out)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready form (numbers only; no time series)."""
        sc = self.scenario
        return {
            "name": sc.name,
            "description": sc.description,
            "settings": sc.settings(),
            "notes": list(self.notes),
            "warnings": list(self.warnings),
            "runs": [
                {
                    "scheduling": r.scheduling,
                    "alpha": r.alpha_variant,
                    "t_end": r.t_end,
                    "completed": r.stopped is None,
                    "stopped": r.stopped,
                    "box": {
                        "left_box": bool(r.box_intervals),
                        "intervals": [list(iv) for iv in r.box_intervals],
                        "crossing_times": list(r.crossing_times),
                        "time_outside": r.metrics.time_outside_box,
                        "covered_by_certificate": not r.box_intervals,
                    },
                    "metrics": r.metrics.as_dict(self.states, self.inputs),
                    "solver": r.stats.as_dict(),
                    "samples": int(r.t.size),
                    "notes": list(r.notes),
                    "warnings": list(r.warnings),
                }
                for r in self.runs
            ],
        }


# ---------------------------------------------------------------------------
# the closed loop


class _Singular(Exception):
    """The symbolic plant cannot be evaluated at a time (a pole of the model)."""

    def __init__(self, t: float, theta: np.ndarray, detail: str) -> None:
        super().__init__(detail)
        self.t = t
        self.theta = theta
        self.detail = detail


@dataclass(frozen=True, eq=False)
class _System:
    """The closed loop of one (scenario, mode), as vertex data and linear parts.

    s = [x; z]; ż = F z + G x + h; ẋ = A_p x + B_p sat(u) + E_pz z;
    u = Σ α_k (−K_k x + L_k z + d_k) + u_d.
    """

    K: np.ndarray  # (N, m, n)
    L: np.ndarray  # (N, m, nz)
    d: np.ndarray  # (N, m)
    F: np.ndarray  # (nz, nz)
    G: np.ndarray  # (nz, n)
    h: np.ndarray  # (nz,)
    E_pz: np.ndarray  # (n, nz)
    z0: np.ndarray  # (nz,)
    estimate_index: np.ndarray | None  # (N, n) positions of x_k in s
    u_d: Literal["none", "model", "polytopic"]
    notes: tuple[str, ...]


def _least_squares_ud(A: np.ndarray, B: np.ndarray, x_d: np.ndarray) -> tuple[np.ndarray, float]:
    """u_d minimising ‖A x_d + B u_d‖ and the residual relative to ‖A x_d‖."""
    ax = A @ x_d
    u_d = np.linalg.lstsq(B, -ax, rcond=None)[0]
    r = float(np.linalg.norm(ax + B @ u_d))
    scale = float(np.linalg.norm(ax))
    return u_d, (r / scale if scale > 0 else 0.0)


def _assemble(
    model: LPVModel,
    gains: VertexGains,
    design: DesignSpec,
    scenario: Scenario,
    mode: Scheduling,
) -> _System:
    Av = model.at_vertices("A")
    Bv = model.at_vertices("B")
    N, n, _ = Av.shape
    m = Bv.shape[2]
    Q = design.Q if design.Q is not None else np.eye(n)
    R = design.R if design.R is not None else np.eye(m)
    R_inv = np.linalg.inv(R)
    x_d = scenario.x_d if scenario.x_d is not None else np.zeros(n)
    kind = scenario.controller
    notes: list[str] = []
    K = gains.K
    K_o = np.zeros((N, m, n))
    if kind == "tracking3":
        aug = augmented_model_vertices(model, scenario.epsilon, R=R)
        K, K_o = np.array(aug.K), np.array(aug.K_o)
        notes.extend(aug.notes)
    A_cl = Av - Bv @ K

    # controller states c: ξ_1..ξ_N (tracking1) or x_o (tracking3)
    nc = {"tracking1": N * n, "tracking3": n}.get(kind, 0)
    blocks: list[tuple[str, int, int]] = []  # (kind, vertex, size) of vertex loops
    if mode != "measured":
        blocks = [("loop", i, 2 * n if kind == "tracking3" else n) for i in range(N)]
    nz = nc + sum(b[2] for b in blocks)
    F = np.zeros((nz, nz))
    G = np.zeros((nz, n))
    h = np.zeros(nz)
    E_pz = np.zeros((n, nz))
    L = np.zeros((N, m, nz))
    d = np.zeros((N, m))
    z0 = np.zeros(nz)
    eps_term = scenario.epsilon if (kind == "tracking3" and scenario.epsilon_in_plant) else 0.0

    if kind == "tracking1":
        for i in range(N):
            P = gains.gains[i].P
            if P is None:  # pragma: no cover - checked by the caller
                raise DesignError("tracking1 needs the Riccati solutions P_i")
            sl = slice(i * n, (i + 1) * n)
            F[sl, sl] = Av[i].T - P @ Bv[i] @ R_inv @ Bv[i].T
            h[sl] = -Q @ x_d
            L[i][:, sl] = -R_inv @ Bv[i].T
    elif kind == "tracking3":
        G[:n] = -np.eye(n)
        h[:n] = x_d
        for i in range(N):
            L[i][:, :n] = -K_o[i]
        E_pz[:, :n] = eps_term * np.eye(n)
    elif kind == "tracking2":
        d = np.einsum("imn,n->im", K, x_d)

    index_rows = []
    offset = nc
    for _, i, size in blocks:
        if kind == "tracking3":
            xo, xs = slice(offset, offset + n), slice(offset + n, offset + 2 * n)
            F[xo, xs] = -np.eye(n)
            h[xo] = x_d
            F[xs, xo] = -Bv[i] @ K_o[i] + eps_term * np.eye(n)
            F[xs, xs] = A_cl[i]
            z0[xs] = scenario.x0
            index_rows.append(np.arange(n, n + n) + offset + n)
        else:
            xs = slice(offset, offset + n)
            F[xs, xs] = A_cl[i]
            z0[xs] = scenario.x0
            if kind == "tracking1":
                F[xs, i * n : (i + 1) * n] = -Bv[i] @ R_inv @ Bv[i].T
            elif kind == "tracking2":
                ud_i, _ = _least_squares_ud(Av[i], Bv[i], x_d)
                h[xs] = Bv[i] @ (ud_i + K[i] @ x_d)
            index_rows.append(np.arange(n) + offset + n)
        offset += size
    estimate_index = np.array(index_rows, dtype=int) if blocks else None
    u_d: Literal["none", "model", "polytopic"] = "none"
    if kind == "tracking2":
        u_d = "model" if mode == "measured" else "polytopic"
    return _System(
        K=K,
        L=L,
        d=d,
        F=F,
        G=G,
        h=h,
        E_pz=E_pz,
        z0=z0,
        estimate_index=estimate_index,
        u_d=u_d,
        notes=tuple(notes),
    )


@dataclass
class _AtTime:
    """Everything that depends on t only (cached per time point)."""

    theta: np.ndarray
    alpha: np.ndarray  # eq. (8) at θ clipped to the box
    A: np.ndarray | None  # the simulated plant; None where the model is singular
    B: np.ndarray | None
    singular: _Singular | None
    K: np.ndarray | None = None  # measured scheduling: K(α), L(α), Σα d + u_d
    L: np.ndarray | None = None
    c: np.ndarray | None = None
    M: np.ndarray | None = None  # affine closed loop ds = M s + b (measured, no saturation)
    b: np.ndarray | None = None


class _Dynamics:
    """Right-hand side, analytic Jacobian and output signals of one run."""

    def __init__(
        self,
        model: LPVModel,
        system: _System,
        scenario: Scenario,
        mode: Scheduling,
        plant_fns: tuple[Callable[..., Any], Callable[..., Any]],
    ) -> None:
        self.sys = system
        self.scenario = scenario
        self.mode = mode
        self.variant: AlphaVariant | None = scenario.alpha if mode == "estimated" else None
        poly = model.polytope
        self.lower = np.asarray(poly.lower, dtype=float)
        self.upper = np.asarray(poly.upper, dtype=float)
        self.width = self.upper - self.lower
        self.N = poly.n_vertices
        self.Av = model.at_vertices("A")
        self.Bv = model.at_vertices("B")
        self.n = self.Av.shape[1]
        self.m = self.Bv.shape[2]
        self.nz = system.F.shape[0]
        self.A_fn, self.B_fn = plant_fns
        self.theta_fn = scenario.signals.scalar
        self.x_d = scenario.x_d if scenario.x_d is not None else np.zeros(self.n)
        self.sat = scenario.saturation
        self.bottom = np.hstack([system.G, system.F])
        self.M_template = np.vstack([np.zeros((self.n, self.n + self.nz)), self.bottom])
        self.b_template = np.concatenate([np.zeros(self.n), system.h])
        self.model = model
        self.top_z = system.E_pz
        self.K_flat = system.K.reshape(self.N, -1)
        self.L_flat = system.L.reshape(self.N, -1)
        self.clamp = math.inf
        self.cache: dict[float, _AtTime] = {}
        self.progress: Callable[[float], None] | None = None
        self.progress_next = 0.0
        self.progress_span = (0.0, 1.0)
        self.preferred = scenario.initial_vertex

    # -- time-only quantities ------------------------------------------------

    def theta(self, t: float) -> np.ndarray:
        return np.array(self.theta_fn(min(t, self.clamp)), dtype=float)

    def eq8(self, theta_c: np.ndarray) -> np.ndarray:
        """α of eq. (8) at one θ inside the box (θ_1 fastest), in plain floats: q is small."""
        weights = [1.0]
        for s in ((theta_c - self.lower) / self.width).tolist():
            weights = [w * (1.0 - s) for w in weights] + [w * s for w in weights]
        return np.array(weights)

    def plant_at(self, t: float, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n, m = self.n, self.m
        try:
            a_values = self.A_fn(*theta)
            b_values = self.B_fn(*theta)
        except (ZeroDivisionError, ValueError, OverflowError) as exc:
            raise _Singular(t, theta, f"{type(exc).__name__}: {exc}") from None
        A = np.array(a_values, dtype=float).reshape(n, n)
        B = np.array(b_values, dtype=float).reshape(n, m)
        if not math.isfinite(float(A.sum()) + float(B.sum())) and not (
            np.all(np.isfinite(A)) and np.all(np.isfinite(B))
        ):
            raise _Singular(t, theta, "a matrix entry is not finite")
        return A, B

    def at(self, t: float) -> _AtTime:
        hit = self.cache.get(t)
        if hit is not None:
            return hit
        if len(self.cache) > 64:
            self.cache.clear()
        theta = self.theta(t)
        theta_c = np.clip(theta, self.lower, self.upper)
        alpha = self.eq8(theta_c)
        A: np.ndarray | None
        B: np.ndarray | None
        singular = None
        if self.scenario.plant == "true":
            try:
                A, B = self.plant_at(t, theta)
            except _Singular as exc:
                A, B, singular = None, None, exc
        else:
            A = np.tensordot(alpha, self.Av, axes=1)
            B = np.tensordot(alpha, self.Bv, axes=1)
        entry = _AtTime(theta, alpha, A, B, singular)
        if self.mode == "measured":
            sys = self.sys
            entry.K = (alpha @ self.K_flat).reshape(self.m, self.n)
            entry.L = (alpha @ self.L_flat).reshape(self.m, self.nz)
            c = alpha @ sys.d
            if sys.u_d == "model":
                if (
                    self.scenario.plant == "true"
                    and np.array_equal(theta, theta_c)
                    and A is not None
                ):
                    A_c, B_c = A, B
                else:
                    A_c, B_c = self.plant_at(t, theta_c)
                assert B_c is not None
                u_d, _ = _least_squares_ud(A_c, B_c, self.x_d)
                c = c + u_d
            entry.c = c
            if self.sat is None and A is not None and B is not None:
                n = self.n
                M = self.M_template.copy()
                M[:n, :n] = A - B @ entry.K
                if self.nz:
                    M[:n, n:] = B @ entry.L + self.top_z
                entry.M = M
                b = self.b_template.copy()
                b[:n] = B @ c
                entry.b = b
        self.cache[t] = entry
        return entry

    # -- the scheduling estimate ----------------------------------------------

    def nearest(self, dist: np.ndarray, x: np.ndarray) -> np.ndarray:
        """One-hot α of eq. (29) for each row of ``dist`` (M, N); ties go to ``preferred``."""
        scale = 1e-12 * (1.0 + np.max(np.abs(x), axis=-1, keepdims=True))
        tie = dist <= dist.min(axis=-1, keepdims=True) + scale
        pick = np.where(tie[..., self.preferred], self.preferred, np.argmax(tie, axis=-1))
        return (np.arange(self.N) == pick[..., None]).astype(float)

    def alpha_rule(self, raw: np.ndarray, dist: np.ndarray, x: np.ndarray) -> np.ndarray:
        """α of the mode and variant from eq. (28)'s raw values, rows (M, N)."""
        if self.mode == "nearest":
            return self.nearest(dist, x)
        if self.variant == "raw":
            return raw
        a = np.maximum(raw, 0.0)
        total = a.sum(axis=-1, keepdims=True)
        fallback = total[..., 0] <= 0.0
        alpha = np.divide(a, total, out=np.zeros_like(a), where=total > 0)
        if np.any(fallback):
            alpha[fallback] = self.nearest(dist[fallback], x[fallback])
        return alpha

    def signals(self, t: np.ndarray, S: np.ndarray) -> dict[str, Any]:
        """u, α, eq. (28), θ and the u_d residual at many samples (M, ·), vectorised.

        The same control law as :meth:`general`, evaluated on whole output arrays.
        """
        sys, n, m, M = self.sys, self.n, self.m, t.size
        theta = self.scenario.signals.on(np.minimum(t, self.clamp))
        theta_c = np.clip(theta, self.lower, self.upper)
        x, z = S[:, :n], S[:, n:]
        raw = None
        ud_res = np.zeros(M)
        if self.mode == "measured":
            alpha = self.model.polytope.alpha(theta_c)
        else:
            idx = self.sys.estimate_index
            assert idx is not None
            e = S[:, idx] - x[:, None, :]
            dist = np.sqrt(np.einsum("Mij,Mij->Mi", e, e))
            raw = 1.0 - dist
            alpha = self.alpha_rule(raw, dist, x)
        c = alpha @ sys.d
        if sys.u_d != "none":
            if sys.u_d == "model":
                A = self.model.evaluate("A", theta_c, check_box=False)
                B = self.model.evaluate("B", theta_c, check_box=False)
            else:
                A = np.einsum("Mi,ijk->Mjk", alpha, self.Av)
                B = np.einsum("Mi,ijk->Mjk", alpha, self.Bv)
            ax = A @ self.x_d
            u_d = -np.einsum("Mkn,Mn->Mk", np.linalg.pinv(B), ax)
            r = np.linalg.norm(ax + np.einsum("Mnk,Mk->Mn", B, u_d), axis=1)
            scale = np.linalg.norm(ax, axis=1)
            ud_res = np.divide(r, scale, out=np.zeros(M), where=scale > 0)
            c = c + u_d
        K = (alpha @ self.K_flat).reshape(M, m, n)
        L = (alpha @ self.L_flat).reshape(M, m, self.nz)
        u = c - np.einsum("Mkn,Mn->Mk", K, x) + np.einsum("Mkj,Mj->Mk", L, z)
        if self.sat is not None:
            u = np.clip(u, self.sat[0], self.sat[1])
        return {"u": u, "alpha": alpha, "raw": raw, "theta": theta, "ud_residual": ud_res}

    def estimate(
        self, s: np.ndarray, want_jac: bool
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """α from eq. (28)/(29), its derivative w.r.t. s (or None), and the raw eq. (28)."""
        idx = self.sys.estimate_index
        assert idx is not None
        n = self.n
        x = s[:n]
        e = s[idx] - x  # (N, n)
        dist = np.sqrt(np.einsum("ij,ij->i", e, e))
        raw = 1.0 - dist
        D: np.ndarray | None = None
        alpha = self.alpha_rule(raw[None, :], dist[None, :], x[None, :])[0]
        if self.mode == "nearest":
            return alpha, None, raw
        if want_jac:
            g = np.divide(e, dist[:, None], out=np.zeros_like(e), where=dist[:, None] > 0)
            D = np.zeros((self.N, s.size))
            D[:, :n] = g
            D[np.arange(self.N)[:, None], idx] = -g
        if self.variant == "raw":
            return raw, D, raw
        a = np.maximum(raw, 0.0)
        total = float(a.sum())
        if total <= 0.0:  # the nearest-vertex fallback: locally constant
            return alpha, None, raw
        if D is not None:
            Da = D * (raw > 0)[:, None]
            D = (Da - alpha[:, None] * Da.sum(axis=0)[None, :]) / total
        return alpha, D, raw

    def ud_polytopic(
        self, alpha: np.ndarray, want_jac: bool
    ) -> tuple[np.ndarray, np.ndarray | None, float]:
        """u_d of the controller's model Σα A_i, Σα B_i, and ∂u_d/∂α_k (N, m)."""
        A = np.tensordot(alpha, self.Av, axes=1)
        B = np.tensordot(alpha, self.Bv, axes=1)
        u_d, rel = _least_squares_ud(A, B, self.x_d)
        if not want_jac:
            return u_d, None, rel
        r = A @ self.x_d + B @ u_d
        gram_pinv = np.linalg.pinv(B.T @ B)
        rhs = np.einsum("inm,n->im", self.Bv, r) + (
            (self.Av @ self.x_d + self.Bv @ u_d) @ B
        )  # (N, m)
        return u_d, -(rhs @ gram_pinv.T), rel

    # -- right-hand side -------------------------------------------------------

    def general(
        self, T: _AtTime, s: np.ndarray, want_jac: bool
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """ds/dt and (if ``want_jac``) its analytic Jacobian at one state."""
        sys, n = self.sys, self.n
        x, z = s[:n], s[n:]
        D = None
        dud = None
        if self.mode == "measured":
            alpha = T.alpha
            assert T.K is not None and T.L is not None and T.c is not None
            Ka, La, c = T.K, T.L, T.c
        else:
            alpha, D, _ = self.estimate(s, want_jac)
            Ka = (alpha @ self.K_flat).reshape(self.m, n)
            La = (alpha @ self.L_flat).reshape(self.m, self.nz)
            c = alpha @ sys.d
            if sys.u_d == "polytopic":
                u_d, dud, _ = self.ud_polytopic(alpha, want_jac)
                c = c + u_d
        u_raw = c - Ka @ x + La @ z
        if self.sat is not None:
            u = np.clip(u_raw, self.sat[0], self.sat[1])
        else:
            u = u_raw
        if T.A is None or T.B is None:
            assert T.singular is not None
            raise T.singular
        dx = T.A @ x + T.B @ u + sys.E_pz @ z
        ds = np.concatenate([dx, sys.F @ z + sys.G @ x + sys.h])
        if not want_jac:
            return ds, None
        Du = np.hstack([-Ka, La])
        if D is not None:
            W = -(sys.K @ x) + sys.L @ z + sys.d  # (N, m)
            if dud is not None:
                W = W + dud
            Du = Du + W.T @ D
        if self.sat is not None:
            active = (u_raw > self.sat[0]) & (u_raw < self.sat[1])
            Du = Du * active[:, None]
        top = np.hstack([T.A, sys.E_pz]) + T.B @ Du
        return ds, np.vstack([top, self.bottom])

    def report_progress(self, t: float) -> None:
        if self.progress is None or t < self.progress_next:
            return
        a, b = self.progress_span
        frac = min(1.0, max(0.0, t / self.scenario.t_final))
        self.progress(a + (b - a) * frac)
        self.progress_next = t + self.scenario.t_final / 200.0

    def fun(self, t: float, s: np.ndarray) -> np.ndarray:
        self.report_progress(t)
        T = self.at(t)
        if T.M is not None and T.b is not None:
            return T.M @ s + T.b
        return self.general(T, s, False)[0]

    def jac(self, t: float, s: np.ndarray) -> np.ndarray:
        T = self.at(t)
        if T.M is not None:
            return T.M
        _, J = self.general(T, s, True)
        assert J is not None
        return J


# ---------------------------------------------------------------------------
# integration


def _plant_functions(model: LPVModel) -> tuple[Callable[..., Any], Callable[..., Any]]:
    """Scalar (math-module) lambdify of A(θ) and B(θ): cheap per call in the RHS."""
    syms = list(model.symbols)
    return (
        cast(Callable[..., Any], sympy.lambdify(syms, list(model.matrices["A"]), modules="math")),
        cast(Callable[..., Any], sympy.lambdify(syms, list(model.matrices["B"]), modules="math")),
    )


@dataclass(frozen=True)
class _Denominator:
    expr: sympy.Expr
    entries: tuple[str, ...]


def _denominators(model: LPVModel, spec_raw: Mapping[str, Any]) -> list[_Denominator]:
    """The θ-dependent denominators of A and B, with the entries they divide."""
    found: dict[str, tuple[sympy.Expr, list[str]]] = {}
    raw_model = spec_raw.get("model") if isinstance(spec_raw, Mapping) else None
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
                    text = str(cast(Any, raw_model)[name][r][c])
                except (KeyError, IndexError, TypeError):
                    pass
                for factor in sympy.factor_list(den)[1]:
                    base = factor[0]
                    if base.free_symbols:
                        key = str(base)
                        found.setdefault(key, (base, []))[1].append(f"{name}[{r}][{c}] = {text}")
    return [_Denominator(e, tuple(entries)) for e, entries in found.values()]


def _fmt_theta(names: Sequence[str], theta: np.ndarray, width: np.ndarray) -> str:
    parts = []
    for nm, v, w in zip(names, theta, width, strict=True):
        v = 0.0 if abs(v) < 1e-12 * w else float(v)
        parts.append(f"{nm} = {v:.6g}")
    return ", ".join(parts)


def _singular_time(
    model: LPVModel,
    scenario: Scenario,
    dens: Sequence[_Denominator],
    grid: np.ndarray,
    theta_grid: np.ndarray,
) -> tuple[float, _Denominator] | None:
    """The first t in [0, t_final] where a denominator of A or B vanishes along θ(t)."""
    best: tuple[float, _Denominator] | None = None
    syms = list(model.symbols)
    sig = scenario.signals
    for den in dens:
        fv = sympy.lambdify(syms, den.expr, modules="numpy")
        fs = sympy.lambdify(syms, den.expr, modules="math")
        with np.errstate(all="ignore"):
            values = np.broadcast_to(np.asarray(fv(*theta_grid.T), dtype=float), grid.shape).copy()

        def f(t: float, fs: Callable[..., Any] = fs) -> float:
            return float(fs(*sig.at(t)))

        # a switch time between grid points can flip the sign without a root: brentq
        # would then converge to the jump, which is still where the plant stops being valid.
        roots = _sign_change_roots(f, grid, values)
        if roots:
            t0 = min(roots)
            if best is None or t0 < best[0]:
                best = (t0, den)
    return best


def _box_crossings(
    sig: ParameterSignals, lower: np.ndarray, upper: np.ndarray, grid: np.ndarray
) -> list[float]:
    """Where θ_j(t) crosses a bound (widened by the box tolerance), from a θ(t) scan."""
    tol = BOX_TOLERANCE * (upper - lower)
    theta = sig.on(grid)
    out: list[float] = []
    for j in range(lower.size):
        for bound, sign in ((lower[j] - tol[j], 1.0), (upper[j] + tol[j], -1.0)):

            def f(t: float, j: int = j, bound: float = bound, sign: float = sign) -> float:
                return sign * (float(sig.at(t)[j]) - bound)

            out.extend(_sign_change_roots(f, grid, sign * (theta[:, j] - bound)))
    return out


def _intervals_outside(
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


def _metrics(
    t: np.ndarray,
    x: np.ndarray,
    u: np.ndarray,
    x_d: np.ndarray | None,
    intervals: Sequence[tuple[float, float]],
) -> Metrics:
    n = x.shape[1]
    peak = tuple(float(np.max(np.abs(u[:, k]))) for k in range(u.shape[1]))

    def settle(y: np.ndarray, target: float, band: float) -> float | None:
        outside = np.flatnonzero(np.abs(y - target) > band)
        if outside.size == 0:
            return float(t[0])
        last = int(outside[-1])
        if last == y.size - 1:
            return None
        return float(t[last + 1])

    settling: list[float | None] = []
    settling_ref: list[float | None] = []
    overshoot: list[float | None] = []
    for j in range(n):
        y = x[:, j]
        final, start = float(y[-1]), float(y[0])
        span = abs(final - start)
        if span == 0.0:
            settling.append(None if np.any(y != final) else float(t[0]))
            overshoot.append(None)
        else:
            settling.append(settle(y, final, 0.02 * span))
            beyond = (y - final) * np.sign(final - start)
            overshoot.append(float(max(0.0, float(beyond.max())) / span * 100.0))
        if x_d is not None:
            ref_span = abs(float(x_d[j]) - start) or abs(float(x_d[j]))
            settling_ref.append(settle(y, float(x_d[j]), 0.02 * ref_span) if ref_span else None)
    sse = x[-1] - (x_d if x_d is not None else 0.0)
    outside = float(sum(b - a for a, b in intervals))
    return Metrics(
        peak_abs_u=peak,
        settling_time=tuple(settling),
        settling_time_reference=tuple(settling_ref) if x_d is not None else None,
        overshoot=tuple(overshoot),
        steady_state_error=tuple(float(v) for v in sse),
        time_outside_box=outside,
    )


def _describe_intervals(intervals: Sequence[tuple[float, float]], limit: int = 6) -> str:
    parts = [f"[{a:.6g}, {b:.6g}]" for a, b in intervals[:limit]]
    more = f" and {len(intervals) - limit} more" if len(intervals) > limit else ""
    return ", ".join(parts) + more


def _true_intervals(t: np.ndarray, flags: np.ndarray) -> list[tuple[float, float]]:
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


def _segments(points: Sequence[float]) -> Iterator[tuple[float, float]]:
    for a, b in zip(points[:-1], points[1:], strict=True):
        if b > a:
            yield a, b


def _run(
    model: LPVModel,
    system: _System,
    scenario: Scenario,
    mode: Scheduling,
    *,
    spec_raw: Mapping[str, Any],
    plant_fns: tuple[Callable[..., Any], Callable[..., Any]],
    progress: Callable[[float], None] | None,
    span: tuple[float, float],
) -> Trajectory:
    dyn = _Dynamics(model, system, scenario, mode, plant_fns)
    dyn.progress = progress
    dyn.progress_span = span
    sig = scenario.signals
    T = scenario.t_final
    n = dyn.n
    names = model.parameter_names
    notes: list[str] = []
    warnings: list[str] = []
    grid = np.linspace(0.0, T, 20001)
    theta_grid = sig.on(grid)

    # where the symbolic plant is singular along θ(t): stop just before
    t_end = T
    stopped: str | None = None
    dens = _denominators(model, spec_raw) if scenario.plant == "true" else []
    if dens:
        hit = _singular_time(model, scenario, dens, grid, theta_grid)
        if hit is not None:
            t_sing, den = hit
            theta_s = sig.at(t_sing)
            t_end = max(0.0, t_sing - 1e-9 * T) if t_sing > 0 else 0.0
            stopped = (
                f"plant: true is singular at t = {t_sing:.9g} "
                f"({_fmt_theta(names, theta_s, dyn.width)}): the denominator {den.expr} of "
                f"{'; '.join(den.entries)} is 0 there, so that entry is not finite. The "
                f"integration stopped just before, at t = {t_end:.12g}; the trajectory is partial. "
                "Try plant: polytopic, or signals that keep θ inside the box."
            )

    switches = [s for s in sig.switch_times(T) if s < t_end]
    points = [0.0, *switches, t_end]
    tol = BOX_TOLERANCE * dyn.width
    events: list[Callable[[float, np.ndarray], float]] = []
    for j in range(dyn.lower.size):

        def below(t: float, s: np.ndarray, j: int = j) -> float:
            return float(dyn.theta(t)[j] - (dyn.lower[j] - tol[j]))

        def above(t: float, s: np.ndarray, j: int = j) -> float:
            return float((dyn.upper[j] + tol[j]) - dyn.theta(t)[j])

        events.extend([below, above])
    scale = 1e12 * max(1.0, float(np.max(np.abs(scenario.x0))), float(np.max(np.abs(dyn.x_d))))

    def diverged(t: float, s: np.ndarray) -> float:
        return scale - float(np.max(np.abs(s)))

    diverged.terminal = True  # type: ignore[attr-defined]
    n_box_events = len(events)
    events.append(diverged)
    # a denominator of A or B vanishing between the scan's grid points: terminal events
    singular_events: list[Callable[[float, np.ndarray], float]] = []
    for den in dens:
        d_fn = sympy.lambdify(list(model.symbols), den.expr, modules="math")

        def vanishes(t: float, s: np.ndarray, d_fn: Callable[..., Any] = d_fn) -> float:
            return float(d_fn(*dyn.theta(t)))

        vanishes.terminal = True  # type: ignore[attr-defined]
        singular_events.append(vanishes)

    settings = scenario.solver
    s0 = np.concatenate([scenario.x0, system.z0])
    ts: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    seg_of: list[np.ndarray] = []
    crossings: list[float] = []
    nfev = njev = nlu = 0
    status, message = 0, "no integration was needed" if t_end == 0 else ""
    n_segments = 0
    clamps: list[float] = []
    # samples: the uniform grid only; else the solver's steps plus a uniform grid of
    # DENSE_SAMPLES points from the dense output (θ, α and u vary between long steps)
    out_grid = np.linspace(0.0, T, settings.samples or DENSE_SAMPLES)
    for a, b in _segments(points):
        dyn.clamp = float(np.nextafter(b, -np.inf)) if b in switches else math.inf
        dyn.cache.clear()
        clamps.append(dyn.clamp)
        t_eval = None
        if settings.samples:
            t_eval = np.unique(
                np.concatenate([[a], out_grid[(out_grid > a) & (out_grid < b)], [b]])
            )

        def solve(
            stop: float,
            with_singular: bool,
            a: float = a,
            s0: np.ndarray = s0,
            t_eval: np.ndarray | None = t_eval,
        ) -> Any:
            return scipy.integrate.solve_ivp(
                dyn.fun,
                (a, stop),
                s0,
                method=settings.method,
                jac=dyn.jac,
                rtol=settings.rtol,
                atol=settings.atol,
                max_step=settings.max_step,
                events=events + singular_events if with_singular else events,
                t_eval=None if t_eval is None else t_eval[t_eval <= stop],
                dense_output=t_eval is None,
            )

        sol = None
        halted = False
        try:
            sol = solve(b, True)
            hits = [float(v[0]) for v in sol.t_events[n_box_events + 1 :] if v.size]
            if hits:  # the step crossed a pole of the plant: redo the segment up to it
                t_hit = min(hits)
                halted = True
                stopped = (
                    f"plant: true is singular at t = {t_hit:.9g} "
                    f"({_fmt_theta(names, sig.at(t_hit), dyn.width)}): a denominator of A or "
                    f"B vanishes there ({'; '.join(e for d in dens for e in d.entries)}). The "
                    "integration stopped just before; the trajectory is partial."
                )
                stop = t_hit - 1e-9 * T
                sol = solve(stop, False) if stop > a else None
        except _Singular as exc:  # the model could not be evaluated (e.g. log of a negative)
            halted = True
            stopped = (
                f"plant: true could not be evaluated at t = {exc.t:.9g} "
                f"({_fmt_theta(names, exc.theta, dyn.width)}): {exc.detail}. The integration "
                "stopped just before; the trajectory is partial."
            )
            stop = exc.t - 1e-9 * T
            try:
                sol = solve(stop, False) if stop > a else None
            except _Singular:
                sol = None
        if sol is None:
            break
        n_segments += 1
        nfev += int(sol.nfev)
        njev += int(sol.njev)
        nlu += int(sol.nlu)
        status, message = int(sol.status), str(sol.message)
        t_seg, y_seg = sol.t, sol.y
        if t_eval is None and sol.sol is not None and t_seg.size > 1:
            extra = out_grid[(out_grid > t_seg[0]) & (out_grid < t_seg[-1])]
            extra = extra[~np.isin(extra, t_seg)]
            t_all = np.concatenate([t_seg, extra])
            order = np.argsort(t_all, kind="stable")
            t_seg = t_all[order]
            y_seg = np.concatenate([y_seg, sol.sol(extra)], axis=1)[:, order]
        good = np.all(np.isfinite(y_seg), axis=0)
        ts.append(t_seg[good])
        ys.append(y_seg[:, good])
        seg_of.append(np.full(int(good.sum()), len(clamps) - 1))
        for e in range(n_box_events):
            crossings.extend(float(v) for v in sol.t_events[e])
        if sol.t_events[n_box_events].size:
            t_end = float(sol.t_events[n_box_events][0])
            stopped = (
                f"the state grew beyond {scale:.3g} at t = {t_end:.6g}: the closed loop "
                "diverged; the integration stopped there."
            )
            break
        if sol.status < 0:
            t_end = float(sol.t[good][-1]) if good.any() else a
            stopped = f"the solver failed at t = {t_end:.6g}: {sol.message}"
            break
        if halted:
            break
        s0 = sol.y[:, -1]
    if not ts:  # nothing integrated (singular at t = 0): the initial point only
        ts, ys, seg_of = [np.array([0.0])], [s0[:, None]], [np.array([0])]
        clamps = clamps or [math.inf]
    t = np.concatenate(ts)
    Y = np.concatenate(ys, axis=1).T
    seg = np.concatenate(seg_of)
    t_end = float(t[-1]) if stopped is not None else T

    # outputs at every sample, with the segment's own left/right limit of θ
    M = t.size
    U = np.zeros((M, dyn.m))
    ALPHA = np.zeros((M, dyn.N))
    RAW = np.zeros((M, dyn.N)) if mode != "measured" else None
    THETA = np.zeros((M, dyn.lower.size))
    UD_RES = np.zeros(M)
    for k in np.unique(seg):
        rows = seg == k
        dyn.clamp = clamps[int(k)]
        info = dyn.signals(t[rows], Y[rows])
        U[rows] = info["u"]
        ALPHA[rows] = info["alpha"]
        if RAW is not None:
            RAW[rows] = info["raw"]
        THETA[rows] = info["theta"]
        UD_RES[rows] = info["ud_residual"]

    # where θ(t) left the box: the integrator's events, checked against a θ(t) scan
    cuts = sorted({*crossings, *switches})
    scan = [c for c in _box_crossings(sig, dyn.lower, dyn.upper, grid) if c <= t_end]

    def near(c: float, times: Sequence[float]) -> bool:
        return any(abs(c - e) <= 1e-9 * T for e in times)

    jumps = [c for c in scan if near(c, switches)]
    missed = [c for c in scan if not near(c, crossings) and not near(c, switches)]
    if missed:
        notes.append(
            f"{len(missed)} box crossing(s) between integrator steps were found by scanning "
            "θ(t) on a 20001-point grid"
        )
    crossing_times = tuple(sorted({*crossings, *missed, *jumps}))
    intervals = _intervals_outside(sig, dyn.lower, dyn.upper, [*cuts, *missed], t_end)
    if intervals:
        which = sorted(
            {
                f"{nm} {'<' if lo_hit else '>'} {bound:g}"
                for j, nm in enumerate(names)
                for lo_hit, bound in ((True, dyn.lower[j]), (False, dyn.upper[j]))
                if np.any(
                    (theta_grid[grid <= t_end, j] < bound - tol[j])
                    if lo_hit
                    else (theta_grid[grid <= t_end, j] > bound + tol[j])
                )
            }
        )
        total = sum(b - a for a, b in intervals)
        there = (
            "the symbolic plant is evaluated at θ as given, α of eq. (8) (measured "
            "scheduling) at θ clipped to the box"
            if scenario.plant == "true"
            else "the polytopic plant and α of eq. (8) (measured scheduling) use θ clipped "
            "to the box"
        )
        warnings.append(
            f"θ(t) leaves the parameter box ({', '.join(which)}) on "
            f"{_describe_intervals(intervals)}, {total:.6g} s in all ({100 * total / T:.3g} % "
            f"of t_final): the LMI certificate does not cover these intervals. There, {there}."
        )
    if stopped is not None:
        warnings.append(stopped)
    if status < 0 and stopped is None:
        warnings.append(f"the solver reported: {message}")

    if system.u_d != "none":
        bad = UD_RES > scenario.steady_state_tol
        if bad.any():
            spans = _true_intervals(t, bad)
            model_kind = "A(θ), B(θ)" if system.u_d == "model" else "Σα_i A_i, Σα_i B_i"
            warnings.append(
                f"no exact u_d: 0 = A x_d + B u_d (with {model_kind}) has no solution on "
                f"{_describe_intervals(spans)} (relative residual up to {UD_RES.max():.3g} > "
                f"{scenario.steady_state_tol:g}): x_d = {dyn.x_d.tolist()} is not an "
                "admissible steady state there, so the least-squares u_d is used and x "
                "cannot settle at x_d."
            )
    if RAW is not None:
        sums = RAW.sum(axis=1)
        notes.append(
            f"eq. (28) as written gave Σα_i in [{sums.min():.3g}, {sums.max():.3g}] and "
            f"α_i in [{RAW.min():.3g}, {RAW.max():.3g}]"
        )
        if mode == "estimated":
            if scenario.alpha == "raw":
                notes.append("alpha: raw: the controller used eq. (28) as written")
            else:
                fallback = np.all(RAW <= 0, axis=1)
                text = "alpha: normalised: α_i = max(0, 1 − ‖x_i − x‖) / Σ_j max(0, 1 − ‖x_j − x‖)"
                if fallback.any():
                    spans = _true_intervals(t, fallback)
                    text += (
                        f"; every α_i clipped to 0 on {_describe_intervals(spans)}, where the "
                        "nearest vertex (eq. 29) was used"
                    )
                notes.append(text)
        else:
            changes = int(np.count_nonzero(np.any(np.diff(ALPHA, axis=0) != 0, axis=1)))
            used = sorted({int(np.argmax(a)) + 1 for a in ALPHA})
            notes.append(
                f"nearest (eq. 29) used vertices {used} with {changes} switch(es); ties "
                f"(at t = 0 every vertex loop starts at x0) go to vertex "
                f"{scenario.initial_vertex + 1} (initial_vertex)"
            )
    x_d_for_metrics = scenario.x_d if scenario.controller != "regulation" else None
    metrics = _metrics(t, Y[:, :n], U, x_d_for_metrics, intervals)
    stats = SolverStats(
        method=settings.method,
        nfev=nfev,
        njev=njev,
        nlu=nlu,
        status=status,
        message=message,
        segments=n_segments,
        steps=int(t.size),
    )
    return Trajectory(
        scheduling=mode,
        alpha_variant=scenario.alpha if mode == "estimated" else None,
        t=_readonly(t),
        x=_readonly(Y[:, :n]),
        u=_readonly(U),
        theta=_readonly(THETA),
        alpha=_readonly(ALPHA),
        alpha_estimate=None if RAW is None else _readonly(RAW),
        controller_states=_readonly(Y[:, n:]),
        box_intervals=intervals,
        crossing_times=crossing_times,
        stopped=stopped,
        stats=stats,
        metrics=metrics,
        notes=tuple(notes),
        warnings=tuple(warnings),
    )


def _controller_notes(
    model: LPVModel, gains: VertexGains, design: DesignSpec, scenario: Scenario
) -> list[str]:
    """Scenario-wide notes: which form of each controller ran, and why."""
    notes: list[str] = []
    n, m = len(model.states), len(model.inputs)
    Q = design.Q if design.Q is not None else np.eye(n)
    R = design.R if design.R is not None else np.eye(m)
    kind = scenario.controller
    if kind == "tracking1":
        general = not (np.allclose(Q, np.eye(n)) and np.allclose(R, np.eye(m)))
        if general:
            notes.append(
                "design Q or R is not I: eq. (33) is used in its general form "
                "ξ̇_i = (A_iᵀ − P_iB_iR⁻¹B_iᵀ)ξ_i − Q x̄_d, u = −K(θ)x − Σα_i R⁻¹B_iᵀξ_i"
            )
        Av, Bv = model.at_vertices("A"), model.at_vertices("B")
        unstable = []
        for i, g in enumerate(gains.gains):
            assert g.P is not None
            lam = np.linalg.eigvals(Av[i].T - g.P @ Bv[i] @ np.linalg.inv(R) @ Bv[i].T)
            if lam.real.max() >= 0:
                unstable.append(f"{gains.labels[i]} (max Re λ = {lam.real.max():.3g})")
        if unstable:
            notes.append(
                "eq. (33): A_iᵀ − P_iB_iR⁻¹B_iᵀ is not Hurwitz at "
                + ", ".join(unstable)
                + ": ξ_i grows forward in time (it is the backward-time costate of the LQ "
                "tracking problem); simulated as written"
            )
        else:
            notes.append(
                "eq. (33): A_iᵀ − P_iB_iR⁻¹B_iᵀ = (A_i − B_iK_i)ᵀ is Hurwitz at every vertex, "
                "so ξ_i is stable forward in time. The textbook costate runs backward, "
                "ġ = −A_clᵀg − Q r; eq. (33) is its forward-stable mirror with the same steady "
                "state ξ_i = A_cl,i⁻ᵀ x̄_d. The reference key x_d is read as x̄_d of eq. (33)"
            )
    elif kind == "tracking2":
        notes.append(
            "tracking2: u = u_d − K(α)(x − x_d); u_d solves 0 = A x_d + B u_d by least squares, "
            "with A(θ), B(θ) at θ clipped to the box (measured) or Σα_i A_i, Σα_i B_i "
            "(estimated/nearest, θ unknown)"
        )
    elif kind == "tracking3":
        notes.append(
            f"tracking3: LQR redesigned on eq. (35) with ε = {scenario.epsilon:g}, Q = I, "
            f"R = {'I' if np.allclose(R, np.eye(m)) else 'design.R'}; "
            + (
                "the simulated dynamics keep the εx_o term of eq. (35) (what its LMI test "
                "certifies)"
                if scenario.epsilon_in_plant
                else "the simulated plant is eq. (31) without the εx_o term"
            )
        )
        if m < n:
            notes.append(
                f"tracking3: n = {n} integrators but m = {m} input(s): x = x_d at steady state "
                "needs x_d to be an admissible steady state; otherwise x_o drifts"
            )
    if scenario.saturation is not None:
        notes.append(
            "u is saturated to "
            + ", ".join(
                f"{nm} ∈ [{lo:g}, {hi:g}]"
                for nm, lo, hi in zip(model.inputs, *scenario.saturation, strict=True)
            )
        )
    if scenario.plant == "polytopic":
        notes.append(
            "plant: polytopic: A = Σα_i(θ)A_i, B = Σα_i(θ)B_i with α of eq. (8); for a "
            "rational model (e.g. 1/R) this is not the symbolic plant inside the box"
        )
    if any(mode != "measured" for mode in scenario.scheduling):
        notes.append(
            "estimated/nearest: x_i are the vertex LTI closed loops of the same controller "
            "(A_i, B_i, K_i and the controller's own states), unsaturated, from x_i(0) = x0"
        )
    return notes


def simulate(
    spec: Spec,
    scenario: Scenario,
    *,
    model: LPVModel | None = None,
    gains: VertexGains | None = None,
    progress: Callable[[float], None] | None = None,
) -> SimulationResult:
    """Simulate one scenario, once per scheduling mode.

    Parameters
    ----------
    spec
        The spec (its design data and raw model texts are used).
    scenario
        From :func:`parse_scenarios`.
    model, gains
        The model and vertex gains; built from ``spec`` when not given.
    progress
        Called with the fraction done (0 to 1) during the integration.

    Returns
    -------
    SimulationResult
        The runs with their trajectories, metrics, notes and warnings.

    Raises
    ------
    SpecError
        If the controller needs what the design does not give (tracking1 needs LQR).
    DesignError
        If the vertex design (or the augmented design of tracking3) fails.
    """
    model = model if model is not None else build_model(spec)
    if gains is None:
        gains = design_at_vertices(model, spec.design)
    if scenario.controller == "tracking1" and any(g.P is None for g in gains.gains):
        line, column = spec.where(f"simulations.{scenario.name}.controller")
        raise SpecError(
            "controller tracking1 needs the Riccati solutions P_i of an LQR vertex design "
            f"(design.method: lqr); found design.method: {spec.design.method}",
            file=spec.file,
            path=f"simulations.{scenario.name}.controller",
            line=line,
            column=column,
        )
    plant_fns = _plant_functions(model)
    notes = _controller_notes(model, gains, spec.design, scenario)
    if spec.scheduling:
        notes.append(
            "the spec's scheduling variables ("
            + ", ".join(spec.scheduling)
            + ") are not used by simulate yet: the controller interpolates over the spec's "
            "parameters θ, not over the covering that check certifies"
        )
    runs = []
    k = len(scenario.scheduling)
    for i, mode in enumerate(scenario.scheduling):
        system = _assemble(model, gains, spec.design, scenario, mode)
        if i == 0:
            notes.extend(system.notes)
        runs.append(
            _run(
                model,
                system,
                scenario,
                mode,
                spec_raw=spec.raw,
                plant_fns=plant_fns,
                progress=progress,
                span=(i / k, (i + 1) / k),
            )
        )
    if progress is not None:
        progress(1.0)
    p = model.polytope
    return SimulationResult(
        scenario=scenario,
        model_name=model.name,
        states=tuple(model.states),
        inputs=tuple(model.inputs),
        parameters=tuple(p.names),
        vertex_labels=tuple(p.labels),
        bounds=(_readonly(p.lower), _readonly(p.upper)),
        runs=tuple(runs),
        notes=tuple(notes),
    )


def run_simulations(
    spec: Spec,
    *,
    text: str | None = None,
    names: Sequence[str] | None = None,
    progress: Callable[[str, float], None] | None = None,
) -> tuple[SimulationResult, ...]:
    """Parse and run the spec's scenarios (all, or those named).

    Parameters
    ----------
    spec
        The spec.
    text
        Its YAML text, for line/column in errors (see :func:`parse_scenarios`).
    names
        Scenario names to run; None runs them all, in file order.
    progress
        Called with (scenario name, fraction done).

    Returns
    -------
    tuple of SimulationResult
        One per scenario run.

    Raises
    ------
    SpecError
        No scenarios, an unknown name, or a malformed scenario.
    """
    scenarios = parse_scenarios(spec, text=text)
    if not scenarios:
        raise SpecError(
            "the spec has no simulations; add a simulations: mapping of scenarios "
            "(see the README's table of scenario keys)",
            file=spec.file,
            path="simulations",
        )
    by_name = {s.name: s for s in scenarios}
    if names:
        for nm in names:
            if nm not in by_name:
                raise SpecError(
                    f"no scenario '{nm}'{did_you_mean(nm, by_name)} "
                    f"(scenarios: {', '.join(by_name)})",
                    file=spec.file,
                    path="simulations",
                )
        chosen = [by_name[nm] for nm in dict.fromkeys(names)]
    else:
        chosen = list(scenarios)
    model = build_model(spec)
    gains = design_at_vertices(model, spec.design)
    results = []
    for sc in chosen:
        cb = None
        if progress is not None:

            def cb(frac: float, name: str = sc.name) -> None:
                assert progress is not None
                progress(name, frac)

        results.append(simulate(spec, sc, model=model, gains=gains, progress=cb))
    return tuple(results)


# ---------------------------------------------------------------------------
# outputs


def csv_columns(result: SimulationResult) -> list[str]:
    """CSV header: t, the states, the inputs, the parameters, alpha_1..alpha_N."""
    n_vertices = len(result.vertex_labels)
    return [
        "t",
        *result.states,
        *result.inputs,
        *result.parameters,
        *(f"alpha_{i + 1}" for i in range(n_vertices)),
    ]


def trajectory_csv(result: SimulationResult, run: Trajectory) -> str:
    """One run as CSV text (header from :func:`csv_columns`; floats round-trip exactly).

    A time where θ jumps (a ``step``) appears twice: the left and the right limit.
    """
    data = np.column_stack([run.t, run.x, run.u, run.theta, run.alpha])
    lines = [",".join(csv_columns(result))]
    lines.extend(",".join(repr(float(v)) for v in row) for row in data)  # shortest round trip
    return "\n".join(lines) + "\n"


def simulation_report(results: Sequence[SimulationResult], spec_file: str | None) -> dict[str, Any]:
    """JSON-ready report of simulation results (metrics, intervals, solver statistics)."""
    from . import __version__
    from .report import REPORT_VERSION, jsonable

    first = results[0] if results else None
    return cast(
        dict[str, Any],
        jsonable(
            {
                "report_version": REPORT_VERSION,
                "kind": "simulation",
                "version": __version__,
                "spec": spec_file,
                "name": first.model_name if first else None,
                "states": list(first.states) if first else [],
                "inputs": list(first.inputs) if first else [],
                "parameters": list(first.parameters) if first else [],
                "vertices": list(first.vertex_labels) if first else [],
                "scenarios": [r.as_dict() for r in results],
            }
        ),
    )
