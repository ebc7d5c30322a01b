"""Typed scenarios of ``simulations:`` (the paper's Section 4), read by the spec loader.

A scenario gives θ(t) as expressions of ``t``, the initial state, the plant (the
symbolic model, or its polytopic form), where the controller's α comes from (the
``scheduling``), which controller runs and how ``solve_ivp`` is called; see
:mod:`lpvtool.simulate` for what each choice means.

:func:`read_scenarios` validates the plain data that the loader constructed from its
one composed YAML tree, with the loader's key-path → (line, column) map, so every
error is a located :class:`~lpvtool.errors.SpecError` like the rest of the spec.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Literal, Protocol, cast

import numpy as np
from yaml.nodes import MappingNode, Node, SequenceNode

from lpvtool.errors import SpecError, raise_spec_errors
from lpvtool.numerics.arrays import readonly as _readonly
from lpvtool.spec.disturbance import read_disturbance
from lpvtool.spec.expr import ExpressionError, did_you_mean, parse_expression
from lpvtool.spec.signal_eval import exact_number, exact_signals
from lpvtool.spec.signal_eval import sympy_table as _sympy_table
from lpvtool.spec.signals import ParameterSignals, sign_change_roots

if TYPE_CHECKING:
    import sympy

__all__ = [
    "CONTROLLERS",
    "MAX_SAMPLES",
    "MAX_STEPS",
    "METHODS",
    "SCENARIO_KEYS",
    "SCHEDULING_MODES",
    "STEP_FUNCTIONS",  # noqa: F822 (built on first use, see __getattr__)
    "T_SYMBOL",  # noqa: F822
    "AlphaVariant",
    "ControllerKind",
    "Method",
    "ParameterSignals",
    "PlantKind",
    "Scenario",
    "Scheduling",
    "SolverSettings",
    "read_input_bounds",
    "read_scenarios",
    "record_positions",
    "sign_change_roots",
]

PlantKind = Literal["true", "polytopic"]
Scheduling = Literal["measured", "estimated", "nearest"]
AlphaVariant = Literal["raw", "normalised"]
ControllerKind = Literal["regulation", "tracking1", "tracking2", "tracking3"]
Method = Literal["Radau", "BDF", "LSODA"]

SCHEDULING_MODES: tuple[Scheduling, ...] = ("measured", "estimated", "nearest")
CONTROLLERS: tuple[ControllerKind, ...] = ("regulation", "tracking1", "tracking2", "tracking3")
METHODS: tuple[Method, ...] = ("Radau", "BDF", "LSODA")

#: Keys a scenario may have (see the table in docs/simulation.md).
SCENARIO_KEYS: tuple[str, ...] = (
    "description",
    "t_final",
    "x0",
    "parameters",
    "w",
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

#: Largest ``samples``: the output arrays are (samples × signals) floats held in memory.
MAX_SAMPLES = 1_000_000
#: Smallest ``rtol``: solve_ivp raises a smaller one to 100 machine epsilons, with a warning.
MIN_RTOL = 100 * float(np.finfo(np.float64).eps)

#: Largest number of steps that ``max_step`` may force (t_final / max_step).
MAX_STEPS = 1_000_000
#: Largest |x0_j| (and |x_d,j|): the integration stops when the state grows 1e12 times
#: beyond the initial scale, which must stay a finite float.
MAX_STATE = 1e150


# T_SYMBOL (time t, real) and STEP_FUNCTIONS (the spec's functions and step) are built
# on first use (PEP 562, lpvtool.spec.signal_eval): a spec is read without sympy.
def __getattr__(name: str) -> Any:
    if name in ("T_SYMBOL", "STEP_FUNCTIONS"):
        return _sympy_table(name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
    input_bounds
        The spec's declared range of u (top-level ``input_bounds``), (lower, upper)
        each (m,), or None: a run whose u leaves it is warned about.
    units
        Name → unit for the axes (states, inputs, parameters, ``t``).
    solver
        Integration settings.
    steady_state_tol
        Relative residual of 0 = A x_d + B u_d above which u_d is not exact.
    description
        Free text.
    w
        The disturbance w(t), one signal per channel (:mod:`lpvtool.spec.disturbance`), or None.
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
    input_bounds: tuple[np.ndarray, np.ndarray] | None = None
    units: Mapping[str, str] = field(default_factory=dict)
    solver: SolverSettings = field(default_factory=SolverSettings)
    steady_state_tol: float = 1e-8
    description: str = ""
    w: ParameterSignals | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "x0", _readonly(self.x0))
        if self.x_d is not None:
            object.__setattr__(self, "x_d", _readonly(self.x_d))
        if self.saturation is not None:
            lo, hi = self.saturation
            object.__setattr__(self, "saturation", (_readonly(lo), _readonly(hi)))
        if self.input_bounds is not None:
            lo, hi = self.input_bounds
            object.__setattr__(self, "input_bounds", (_readonly(lo), _readonly(hi)))
        object.__setattr__(self, "units", dict(self.units))

    def settings(self) -> dict[str, Any]:
        """JSON-ready echo of the settings."""
        sat = None
        if self.saturation is not None:
            sat = [
                [_finite_or_none(a), _finite_or_none(b)]
                for a, b in zip(*self.saturation, strict=True)
            ]
        bounds = None
        if self.input_bounds is not None:
            bounds = [
                [_finite_or_none(a), _finite_or_none(b)]
                for a, b in zip(*self.input_bounds, strict=True)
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
            "input_bounds": bounds,
            "units": dict(self.units),
            "method": self.solver.method,
            "rtol": self.solver.rtol,
            "atol": self.solver.atol,
            "max_step": _finite_or_none(self.solver.max_step),
            "samples": self.solver.samples,
            **({"w": dict(zip(self.w.names, self.w.texts, strict=True))} if self.w else {}),
        }


def _finite_or_none(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


@dataclass(frozen=True)
class _Context:
    """What a scenario is validated against: the spec's names, constants and positions."""

    file: str
    locations: Mapping[str, tuple[int, int]]
    constants: Mapping[str, sympy.Expr]
    parameters: tuple[str, ...]
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    n_vertices: int | None
    disturbances: tuple[str, ...] = ()


class _Reader:
    """Validate the scenario mappings of ``simulations``."""

    def __init__(
        self,
        context: _Context,
        input_bounds: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        self.ctx = context
        self.input_bounds = input_bounds

    @cached_property
    def constants(self) -> dict[str, sympy.Expr]:
        """The spec's constants (sympy numbers; a lazy mapping is built here, when used)."""
        return dict(self.ctx.constants)

    def fail(self, message: str, path: str) -> SpecError:
        """A located error: the node's own position, else its closest known parent's."""
        line, column = self.ctx.locations.get(path, (None, None))
        parent = path
        while line is None and ("." in parent or "[" in parent):
            parent = parent[: max(parent.rfind("."), parent.rfind("["))]
            line, column = self.ctx.locations.get(parent, (None, None))
        return SpecError(message, file=self.ctx.file, path=path, line=line, column=column)

    def check_keys(
        self, value: Mapping[Any, Any], path: str, allowed: Sequence[str], *, what: str, known: str
    ) -> None:
        """Reject every key of ``value`` that is not ``allowed``, all at once, with a did-you-mean.

        ``what`` names a key (``key``, ``parameter``, ...); ``known`` ends the message,
        e.g. `` (allowed here: t_final, x0, ...)``.
        """
        raise_spec_errors(
            [
                self.fail(
                    f"unknown {what} '{key}'{did_you_mean(str(key), allowed)}{known}",
                    f"{path}.{key}",
                )
                for key in value
                if key not in allowed
            ]
        )

    def number(self, value: object, path: str, what: str) -> float:
        if isinstance(value, bool) or value is None:
            raise self.fail(f"expected {what}, found {value!r}", path)
        if isinstance(value, int | float):
            v = float(value)
        elif (
            isinstance(value, str) and getattr(self.ctx.constants, "exact", None) is not None
        ):  # flint pass
            v = exact_number(self, value, path)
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
            self.check_keys(
                value, path, names, what=f"{what} name", known=f" (expected {', '.join(names)})"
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
        names = self.ctx.parameters
        if not isinstance(value, Mapping):
            raise self.fail(
                "expected a mapping of each parameter to an expression of t, e.g. "
                f'{{{names[0]}: "1 + sin(t)"}}',
                path,
            )
        self.check_keys(
            value, path, names, what="parameter", known=f" (parameters: {', '.join(names)})"
        )
        missing = [n for n in names if n not in value]
        if missing:
            raise self.fail(
                f"every parameter needs a signal θ(t); missing {', '.join(missing)} "
                f'(e.g. {missing[0]}: "1 + 0.5*sin(2*pi*t)"; steps as "15 - 2*step(t - 0.005)")',
                path,
            )
        if "t" in self.ctx.constants:
            raise self.fail(
                "the constant 't' clashes with time t in parameter signals; rename it", path
            )
        if getattr(self.ctx.constants, "exact", None) is not None:  # the loader's flint pass
            return ParameterSignals(names, *exact_signals(self, names, value, path, t_final))
        texts, exprs = [], []
        names_map: dict[str, sympy.Expr] = {**self.constants, "t": _sympy_table("T_SYMBOL")}
        for n in names:
            raw = value[n]
            p = f"{path}.{n}"
            if isinstance(raw, bool) or not isinstance(raw, int | float | str):
                raise self.fail(f"expected a number or an expression of t, found {raw!r}", p)
            text = str(raw)
            try:
                expr = parse_expression(text, names_map, functions=_sympy_table("STEP_FUNCTIONS"))
            except ExpressionError as exc:
                raise self.fail(f"in {text!r}: {exc}", p) from None
            texts.append(text)
            exprs.append(expr)
        sig = ParameterSignals(names, tuple(texts), tuple(exprs))
        bad = sig.first_nonfinite(np.linspace(0.0, t_final, 2001).tolist())
        if bad is not None:
            t_bad, j = bad
            raise self.fail(
                f"{names[j]}(t) = {texts[j]!r} is not finite at t = {t_bad:g}",
                f"{path}.{names[j]}",
            )
        return sig

    def saturation(
        self, value: object, path: str, *, what: str = "input"
    ) -> tuple[np.ndarray, np.ndarray]:
        inputs = self.ctx.inputs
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
            self.check_keys(bounds, path, inputs, what=what, known="")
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
                f"expected [lower, upper] for every {what}, {m} such pairs, or "
                f"{{{what}: [lower, upper]}}, found {value!r}",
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
        self.check_keys(
            data,
            path,
            SCENARIO_KEYS,
            what="key",
            known=f" (allowed here: {', '.join(SCENARIO_KEYS)})",
        )
        for key in ("t_final", "parameters"):
            if key not in data:
                raise self.fail(f"missing required key '{key}'", f"{path}.{key}")
        ctx = self.ctx
        t_final = self.number(data["t_final"], f"{path}.t_final", "a positive time")
        if t_final <= 0:
            raise self.fail(f"expected t_final > 0, found {t_final:g}", f"{path}.t_final")
        x0 = (
            self.vector(data["x0"], f"{path}.x0", ctx.states, "state")
            if "x0" in data
            else np.zeros(len(ctx.states))
        )
        self.check_state_scale(x0, f"{path}.x0")
        signals = self.signals(data["parameters"], f"{path}.parameters", t_final)
        plant_raw = data.get("plant", True)
        if plant_raw is True or plant_raw == "true":
            plant: PlantKind = "true"
        elif plant_raw == "polytopic":
            plant = "polytopic"
        else:
            raise self.fail(f"expected true or polytopic, found {plant_raw!r}", f"{path}.plant")
        alpha = cast(
            AlphaVariant,
            self.choice(data.get("alpha", "normalised"), f"{path}.alpha", ("raw", "normalised")),
        )
        controller = cast(
            ControllerKind,
            self.choice(data.get("controller", "regulation"), f"{path}.controller", CONTROLLERS),
        )
        x_d = self.reference(data, path, controller)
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
            scheduling=self.modes(data, path),
            alpha=alpha,
            initial_vertex=self.initial_vertex(data, path),
            controller=controller,
            x_d=x_d,
            epsilon=epsilon,
            epsilon_in_plant=eps_in_plant,
            saturation=saturation,
            input_bounds=self.input_bounds,
            units=units,
            solver=self.solver(data, path, t_final),
            steady_state_tol=ss_tol,
            description=str(description) if description is not None else "",
            w=read_disturbance(self, data.get("w"), f"{path}.w", t_final, ctx.disturbances),
        )

    def check_state_scale(self, value: np.ndarray, path: str) -> None:
        """Refuse states so large that the divergence bound (1e12 × the scale) overflows."""
        big = np.flatnonzero(np.abs(value) > MAX_STATE)
        if big.size:
            raise self.fail(
                f"expected |entries| ≤ {MAX_STATE:g}, found {float(value[big[0]]):g}: "
                "the integration could not tell growth from the initial scale; rescale the "
                "states (e.g. other units)",
                f"{path}[{int(big[0])}]",
            )

    def modes(self, data: Mapping[str, Any], path: str) -> tuple[Scheduling, ...]:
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
            return modes
        return (
            cast(
                Scheduling,
                self.choice(
                    data.get("scheduling", "measured"), f"{path}.scheduling", SCHEDULING_MODES
                ),
            ),
        )

    def initial_vertex(self, data: Mapping[str, Any], path: str) -> int:
        if "initial_vertex" not in data:
            return 0
        v = data["initial_vertex"]
        n_vertices = self.ctx.n_vertices
        if (
            isinstance(v, bool)
            or not isinstance(v, int)
            or not (1 <= v <= n_vertices if n_vertices is not None else 1 <= v)
        ):
            bound = f"1..{n_vertices}" if n_vertices is not None else "≥ 1"
            raise self.fail(
                f"expected a vertex number {bound} (eq. 8 order), found {v!r}",
                f"{path}.initial_vertex",
            )
        return v - 1

    def reference(
        self, data: Mapping[str, Any], path: str, controller: ControllerKind
    ) -> np.ndarray | None:
        states = self.ctx.states
        if controller != "regulation":
            ref = data.get("reference")
            if not isinstance(ref, Mapping) or "x_d" not in ref:
                raise self.fail(
                    f"controller {controller} needs reference: {{x_d: [...]}} "
                    f"({len(states)} numbers: {', '.join(states)})",
                    f"{path}.reference",
                )
            extra = [k for k in ref if k != "x_d"]
            if extra:
                raise self.fail(
                    f"unknown key '{extra[0]}' (allowed here: x_d)", f"{path}.reference.{extra[0]}"
                )
            x_d = self.vector(ref["x_d"], f"{path}.reference.x_d", states, "state")
            self.check_state_scale(x_d, f"{path}.reference.x_d")
            return x_d
        if "reference" in data:
            raise self.fail(
                "controller regulation takes no reference (it regulates x to 0); "
                "use tracking1, tracking2 or tracking3",
                f"{path}.reference",
            )
        return None

    def solver(self, data: Mapping[str, Any], path: str, t_final: float) -> SolverSettings:
        method = cast(Method, self.choice(data.get("method", "LSODA"), f"{path}.method", METHODS))
        rtol = self.number(data.get("rtol", 1e-6), f"{path}.rtol", "a relative tolerance")
        atol = self.number(data.get("atol", 1e-9), f"{path}.atol", "an absolute tolerance")
        for key, v in (("rtol", rtol), ("atol", atol)):
            if v <= 0:
                raise self.fail(f"expected {key} > 0, found {v:g}", f"{path}.{key}")
        if rtol < MIN_RTOL:  # scipy would raise it with a warning; say so here instead
            raise self.fail(
                f"expected rtol ≥ {MIN_RTOL:.3g} (100 machine epsilons, the smallest "
                f"relative tolerance solve_ivp accepts), found {rtol:g}",
                f"{path}.rtol",
            )
        max_step = math.inf
        if data.get("max_step") is not None:
            max_step = self.number(data["max_step"], f"{path}.max_step", "a positive step")
            if max_step <= 0:
                raise self.fail(f"expected max_step > 0, found {max_step:g}", f"{path}.max_step")
            if t_final / max_step > MAX_STEPS:
                raise self.fail(
                    f"max_step = {max_step:g} would force t_final / max_step = "
                    f"{t_final / max_step:.3g} steps, more than the {MAX_STEPS:g} allowed; "
                    f"use max_step ≥ {t_final / MAX_STEPS:.3g} (or none)",
                    f"{path}.max_step",
                )
        samples = data.get("samples")
        if samples is not None and (
            isinstance(samples, bool) or not isinstance(samples, int) or samples < 2
        ):
            raise self.fail(f"expected an integer ≥ 2, found {samples!r}", f"{path}.samples")
        if samples is not None and samples > MAX_SAMPLES:
            raise self.fail(
                f"expected at most {MAX_SAMPLES} samples, found {samples}: every sample "
                "holds the state, input, θ and α in memory",
                f"{path}.samples",
            )
        return SolverSettings(method, rtol, atol, max_step, samples)


def read_scenarios(
    data: object,
    *,
    file: str,
    locations: Mapping[str, tuple[int, int]],
    constants: Mapping[str, sympy.Expr],
    parameters: tuple[str, ...],
    states: tuple[str, ...],
    inputs: tuple[str, ...],
    n_vertices: int | None,
    input_bounds: tuple[np.ndarray, np.ndarray] | None = None,
    disturbances: tuple[str, ...] = (),
) -> tuple[Scenario, ...]:
    """Validate the ``simulations`` mapping into :class:`Scenario` objects.

    Parameters
    ----------
    data
        The plain YAML data of ``simulations`` (constructed from the loader's tree).
    file, locations
        The spec's file name and its key path → (line, column) map, for errors.
    constants, parameters, states, inputs
        The spec's constants and names.
    n_vertices
        2^q when the controller is scheduled on the parameters; None when it is
        scheduled on declared variables (the count is known after the covering).
    input_bounds
        The spec's ``input_bounds`` (:func:`read_input_bounds`), given to every scenario.

    Returns
    -------
    tuple of Scenario
        In file order; empty for an empty mapping.

    Raises
    ------
    SpecError
        A malformed scenario, with its key path, line and column.
    """
    reader = _Reader(
        _Context(file, locations, constants, parameters, states, inputs, n_vertices, disturbances),
        input_bounds,
    )
    if not isinstance(data, Mapping):
        raise reader.fail("expected a mapping of scenario names to scenarios", "simulations")
    shared_units = reader.units(data.get("units"), "simulations.units")
    return tuple(
        reader.scenario(str(name), value, shared_units)
        for name, value in data.items()
        if name not in _RESERVED_KEYS
    )


class _SpecContext(Protocol):
    """What :func:`read_input_bounds` needs of the loader: the file, positions, constants."""

    file: str
    locations: dict[str, tuple[int, int]]
    constants: dict[str, sympy.Expr]


def read_input_bounds(
    top: Mapping[str, Node],
    data: Mapping[str, object],
    inputs: tuple[str, ...],
    spec: _SpecContext,
    *,
    key: str = "input_bounds",
) -> tuple[np.ndarray, np.ndarray] | None:
    """Validate the top-level ``input_bounds``: the physical range of each input.

    The forms of ``saturation``: ``{u: [0, 1]}``, ``[lo, hi]`` for every input, or one
    pair per input; ``null`` for an open side. ``simulate`` warns and draws limit lines;
    ``check`` certifies the region under these limits. None without the key. With
    ``key="state_bounds"`` (``inputs`` then the states) the same forms give the state box.

    Raises
    ------
    SpecError
        A malformed range, with its key path, line and column.
    """
    if key not in top:
        return None
    record_positions(top[key], key, spec.locations)
    context = _Context(spec.file, spec.locations, spec.constants, (), (), inputs, None)
    what = "state" if key == "state_bounds" else "input"
    return _Reader(context).saturation(data.get(key), key, what=what)


def record_positions(node: Node, path: str, locations: dict[str, tuple[int, int]]) -> None:
    """Add the 1-based (line, column) of every node under ``path`` (kept where known)."""
    stack: list[tuple[Node, str]] = [(node, path)]
    seen: set[int] = set()
    while stack:
        item, where = stack.pop()
        if id(item) in seen:
            continue  # an alias of a node already walked: its first path has the position
        seen.add(id(item))
        locations.setdefault(where, (item.start_mark.line + 1, item.start_mark.column + 1))
        if isinstance(item, MappingNode):
            stack.extend((v, f"{where}.{k.value}") for k, v in item.value)
        elif isinstance(item, SequenceNode):
            stack.extend((v, f"{where}[{i}]") for i, v in enumerate(item.value))
