"""Read a YAML plant spec into a validated, frozen :class:`~lpvtool.spec.types.Spec`.

The text is composed in :mod:`lpvtool.spec.compose` and its nodes are read with the
building blocks of :mod:`lpvtool.spec.nodes` (positions, keys, names, numbers,
matrices) and the section readers of :mod:`lpvtool.spec.sections`. This module puts
the sections together and keeps the readers of ``parameters``, ``design`` and
``analysis``.

Every error is a :class:`~lpvtool.errors.SpecError` rendered as
``file:line:column: key.path: message``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import replace
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, cast

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from lpvtool.errors import SpecError
from lpvtool.spec.analysis import read_analysis
from lpvtool.spec.compose import TAG as _TAG
from lpvtool.spec.compose import compose_yaml, decode_spec, read_spec_bytes
from lpvtool.spec.compose import describe as _describe
from lpvtool.spec.compose import plural as _count
from lpvtool.spec.compose import shape_text as _size
from lpvtool.spec.discretize import read_discretize
from lpvtool.spec.expr import did_you_mean
from lpvtool.spec.nodes import NAME as _NAME
from lpvtool.spec.rates import parameter_entry
from lpvtool.spec.schema import DESIGN_METHODS, SPEC_SCHEMA
from lpvtool.spec.sections import SectionReader
from lpvtool.spec.synthesis import read_actuator_region, read_synthesis_design
from lpvtool.spec.time import read_time
from lpvtool.spec.types import (
    CONDITION_REQUESTS,
    AnalysisSpec,
    ConditionRequest,
    DesignSpec,
    DiscretizeSpec,
    Parameter,
    Spec,
    SpecOutline,
)

if TYPE_CHECKING:  # imported where values are built: structural errors come first
    import numpy as np
    import sympy

__all__ = ["decode_spec", "load_spec", "parse_spec", "read_spec_bytes"]

# Key sets come from the schema so that loader and schema cannot drift apart.
_TOP_KEYS: tuple[str, ...] = tuple(SPEC_SCHEMA["properties"])
_TOP_REQUIRED: tuple[str, ...] = tuple(SPEC_SCHEMA["required"])
_DESIGN_KEYS: tuple[str, ...] = tuple(SPEC_SCHEMA["properties"]["design"]["properties"])

#: Which design keys each method uses.
_METHOD_KEYS: Mapping[str, tuple[str, ...]] = {
    "lqr": ("Q", "R"),
    "place": ("poles",),
    "gains": ("gains",),
    "none": (),
}

# Relative tolerance of the symmetry and definiteness checks of Q, R and Π.
_SYMMETRY_RTOL = 1e-12
_DEFINITE_RTOL = 1e-12


#: Called with the spec's outline before any value is built; it may raise to refuse the job.
OutlineHook = Callable[[SpecOutline], object]


def load_spec(path: str | Path, *, outline: OutlineHook | None = None) -> Spec:
    """Read and validate a YAML plant spec.

    Parameters
    ----------
    path
        The spec file.
    outline
        Called with the :class:`~lpvtool.spec.types.SpecOutline` once the model's
        structure is checked and before any expression is parsed (a work budget's
        hook: what it raises propagates). Not called when ``analysis.conditions`` or
        ``analysis.elevate`` is not plainly readable (the loader reports that error).

    Returns
    -------
    Spec
        The validated spec: exact symbolic matrices in the parameter symbols,
        defaults filled in, and the 1-based (line, column) of every key path read.

    Raises
    ------
    SpecError
        When the file cannot be read or the spec is malformed; the message gives
        the file, line, column and key path, what was expected and what was found.
    """
    import hashlib

    file = str(path)
    data = read_spec_bytes(file)
    return parse_spec(
        decode_spec(data, file=file),
        file=file,
        sha256=hashlib.sha256(data).hexdigest(),
        outline=outline,
    )


def _float_outward(x: sympy.Expr, direction: int) -> float:
    """The nearest float on the ``direction`` side of the exact number x (x itself if exact).

    x is a sympy number, or a Fraction (the exact pass).
    """
    import numpy as np

    from lpvtool.spec.exact_real import ExactReal

    if isinstance(x, ExactReal):
        return x.outward(direction)
    f = float(x)
    if isinstance(x, Fraction):
        exact: Any = Fraction(f)
    else:
        import sympy

        exact = sympy.Rational(f)
    if direction < 0 and exact > x:
        f = float(np.nextafter(f, -np.inf))
    elif direction > 0 and exact < x:
        f = float(np.nextafter(f, np.inf))
    return f


def parse_spec(
    text: str,
    *,
    file: str = "<string>",
    sha256: str | None = None,
    outline: OutlineHook | None = None,
    exact: bool = True,
) -> Spec:
    """Validate a plant spec given as YAML text.

    Parameters
    ----------
    text
        The YAML text.
    file
        The name to report in errors and to store in :attr:`Spec.file`.
    sha256
        The sha256 of the file's bytes the text was decoded from, stored in
        :attr:`Spec.sha256` (the JSON report names the spec by it).
    outline
        As for :func:`load_spec`.
    exact
        Read the values on python-flint, without sympy (the default: the reader, whose
        errors are the spec's); the sympy forms (``Spec.matrices``) are read only when
        first used. False: read them with sympy now (what that first use does, and the
        tests' peer). The spec and its values are the same; the errors too, but for
        the few differences of docs/flint-model-layer.md.

    Returns
    -------
    Spec
        As :func:`load_spec`.

    Raises
    ------
    SpecError
        As :func:`load_spec`.
    """
    root = compose_yaml(text, file=file)
    if root is None:
        raise SpecError(
            "the spec is empty; expected a mapping with the keys " + ", ".join(_TOP_REQUIRED),
            file=file,
        )
    reader = _Reader(file, outline, text=text, exact=exact)
    spec = replace(reader.spec(root), sample_time=reader.sample_time)
    return replace(spec, sha256=sha256) if sha256 is not None else spec


def _plain_analysis(node: Node | None) -> tuple[ConditionRequest, int | dict[str, int]] | None:
    """``analysis``'s conditions and elevation if plainly written, else None."""
    conditions: ConditionRequest = "auto"
    elevate: int | dict[str, int] = 0
    if node is None:
        return conditions, elevate
    if not isinstance(node, MappingNode):
        return None
    for key, value in node.value:
        if key.value == "conditions":
            if not isinstance(value, ScalarNode) or value.value not in CONDITION_REQUESTS:
                return None
            conditions = cast("ConditionRequest", value.value)
        elif key.value == "elevate":
            if isinstance(value, ScalarNode) and value.value.isdigit():
                elevate = int(value.value)
            elif isinstance(value, MappingNode) and all(
                isinstance(v, ScalarNode) and v.value.isdigit() for _, v in value.value
            ):
                elevate = {str(k.value): int(v.value) for k, v in value.value}
            else:
                return None
    return conditions, elevate


class _Reader(SectionReader):
    """One pass over a composed YAML tree, building a :class:`Spec`."""

    def __init__(
        self,
        file: str,
        outline: OutlineHook | None = None,
        *,
        text: str | None = None,
        exact: bool = False,
    ) -> None:
        super().__init__(file)
        self.outline_hook = outline
        self.text = text
        self.try_exact = exact and text is not None
        self.sample_time: float | None = None  # the ``time`` key's Ts; None: continuous

    def call_outline(
        self,
        top: Mapping[str, Node],
        parameters: tuple[str, ...],
        states: tuple[str, ...],
        inputs: tuple[str, ...],
    ) -> None:
        """Hand the outline to the hook, once the model's structure is known to be good."""
        analysis = _plain_analysis(top.get("analysis"))
        if self.outline_hook is None or analysis is None:
            return
        model = top["model"]
        assert isinstance(model, MappingNode)  # check_model_structure has passed
        texts = {
            str(key.value): tuple(
                tuple(str(e.value) for e in row) for row in self.rows(value, f"model.{key.value}")
            )
            for key, value in model.value
        }
        node = top.get("scheduling")
        scheduling = (
            tuple(str(k.value) for k, _ in node.value) if isinstance(node, MappingNode) else ()
        )
        self.outline_hook(
            SpecOutline(self.file, parameters, scheduling, states, inputs, texts, *analysis)
        )

    # -- the spec, section by section -----------------------------------------

    def spec(self, root: Node) -> Spec:
        self.check_duplicate_keys(root)
        data = self.construct(root)
        top = self.mapping(
            root,
            "",
            _TOP_KEYS,
            _TOP_REQUIRED,
            what="a mapping with the keys " + ", ".join(_TOP_REQUIRED) + " at the top level",
        )
        self.name = self.string(top["name"], "name")
        self.description = (
            self.string(top["description"], "description") if "description" in top else ""
        )

        constant_nodes = (
            self.any_mapping(
                top["constants"], "constants", what="a mapping of constant names to numbers"
            )
            if "constants" in top
            else {}
        )
        for key, (key_node, _) in constant_nodes.items():
            self.declare(key, key_node, f"constants.{key}", "constant")

        parameter_nodes = self.any_mapping(
            top["parameters"], "parameters", what="a mapping of parameter names to [min, max]"
        )
        if not parameter_nodes:
            raise self.error(
                "expected at least one parameter (name: [min, max]), found none",
                "parameters",
                top["parameters"],
            )
        for key, (key_node, _) in parameter_nodes.items():
            self.declare(key, key_node, f"parameters.{key}", "parameter")

        states = self.name_list(top["states"], "states", "state")
        inputs = self.name_list(top["inputs"], "inputs", "input")
        outputs = self.name_list(top["outputs"], "outputs", "output") if "outputs" in top else None
        disturbances = (
            self.name_list(top["disturbances"], "disturbances", "disturbance")
            if "disturbances" in top
            else None
        )

        self.check_model_structure(
            top["model"], states, inputs, [*constant_nodes, *parameter_nodes]
        )  # all of the model's structural errors at once, before sympy is imported
        self.design_method(top["design"])  # and the design's method and keys
        self.call_outline(top, tuple(parameter_nodes), states, inputs)
        args = (top, data, constant_nodes, parameter_nodes, states, inputs, outputs, disturbances)
        if self.try_exact:
            # The flint pass is the reader: its errors are the spec's (issue 22 §1).
            return self._exact_values(*args)
        return self._values(*args)

    def _exact_values(
        self,
        top: Mapping[str, Node],
        data: Mapping[str, object],
        constant_nodes: Mapping[str, tuple[Node, Node]],
        parameter_nodes: Mapping[str, tuple[Node, Node]],
        states: tuple[str, ...],
        inputs: tuple[str, ...],
        outputs: tuple[str, ...] | None,
        disturbances: tuple[str, ...] | None,
    ) -> Spec:
        """The values on python-flint; the sympy forms are read when first used."""
        from lpvtool.numerics.exact import exact_symbol
        from lpvtool.spec.lazy import LazyMapping, LazyMatrices

        names = tuple(parameter_nodes)
        self.exact_parameters = names
        self.read_constants({key: value for key, (_, value) in constant_nodes.items()})
        for key in names:
            self.symbols[key] = exact_symbol(key, names)
        parameters = self.read_parameters(
            {key: value for key, (_, value) in parameter_nodes.items()}, top.get("time")
        )
        scheduling: dict[str, Any] = {}
        if "scheduling" in top:
            from lpvtool.spec.scheduling_exact import read_scheduling_exact

            scheduling = read_scheduling_exact(self, top["scheduling"])
        exact, shapes, given = self.read_model_exact(top["model"], states, inputs)
        rest = self._rest(
            top, data, parameters, states, inputs, outputs, disturbances, scheduling, shapes, given
        )
        text, file = self.text, self.file
        assert text is not None

        def sympy_matrices() -> Mapping[str, Any]:
            return parse_spec(text, file=file, exact=False).matrices

        def sympy_scheduling() -> Mapping[str, Any]:
            return parse_spec(text, file=file, exact=False).scheduling

        exact_constants = dict(self.constants)
        return Spec(
            file=self.file,
            constants=LazyMapping(tuple(exact_constants), self.sympy_constants),
            parameters=parameters,
            states=states,
            inputs=inputs,
            matrices=LazyMatrices(shapes, sympy_matrices),
            texts=dict(self.texts),
            locations=dict(self.locations),
            scheduling=LazyMapping(tuple(scheduling), sympy_scheduling) if scheduling else {},
            entry_texts=self.entry_texts,
            **self.top_bounds(),
            exact_matrices=exact,
            exact_scheduling=scheduling or None,
            **rest,
        )

    def _values(
        self,
        top: Mapping[str, Node],
        data: Mapping[str, object],
        constant_nodes: Mapping[str, tuple[Node, Node]],
        parameter_nodes: Mapping[str, tuple[Node, Node]],
        states: tuple[str, ...],
        inputs: tuple[str, ...],
        outputs: tuple[str, ...] | None,
        disturbances: tuple[str, ...] | None,
    ) -> Spec:
        """The values with sympy (and the exact reading made from them)."""
        self.read_constants({key: value for key, (_, value) in constant_nodes.items()})
        parameters = self.read_parameters(
            {key: value for key, (_, value) in parameter_nodes.items()}, top.get("time")
        )
        scheduling = self.read_scheduling(top["scheduling"]) if "scheduling" in top else {}
        matrices, given = self.read_model(top["model"], states, inputs)
        from lpvtool.spec.exact_read import exact_matrices

        exact = exact_matrices(
            tuple(p.name for p in parameters),
            self.constants,
            {
                k[len("constants.") :]: t
                for k, t in self.texts.items()
                if k.startswith("constants.")
            },
            matrices,
            self.entry_texts,
        )
        shapes = {key: tuple(m.shape) for key, m in matrices.items()}
        rest = self._rest(
            top, data, parameters, states, inputs, outputs, disturbances, scheduling, shapes, given
        )
        return Spec(
            file=self.file,
            constants=dict(self.constants),
            parameters=parameters,
            states=states,
            inputs=inputs,
            matrices=matrices,
            texts=dict(self.texts),
            locations=dict(self.locations),
            scheduling=scheduling,
            entry_texts=self.entry_texts,
            **self.top_bounds(),
            exact_matrices=exact,
            **rest,
        )

    def _rest(
        self,
        top: Mapping[str, Node],
        data: Mapping[str, object],
        parameters: tuple[Parameter, ...],
        states: tuple[str, ...],
        inputs: tuple[str, ...],
        outputs: tuple[str, ...] | None,
        disturbances: tuple[str, ...] | None,
        scheduling: Mapping[str, Any],
        shapes: Mapping[str, tuple[int, ...]],
        given: frozenset[str],
    ) -> dict[str, Any]:
        """What follows the model: signal names, design, analysis, simulations."""
        p, l_dist = shapes["C"][0], shapes["Bw"][1]
        outputs = self.check_signal_names(
            outputs,
            top,
            "outputs",
            p,
            "z",
            f"model.C has {_count(p, 'row')}"
            if "C" in given
            else f"model.C is not given, so C = I and there are {p} outputs",
        )
        disturbances = self.check_signal_names(
            disturbances,
            top,
            "disturbances",
            l_dist,
            "w",
            f"model.Bw has {_count(l_dist, 'column')}"
            if "Bw" in given
            else f"model.Bw is not given, so Bw = B has {_count(l_dist, 'column')}",
        )
        # The number of gains is checked once, by lpvtool.pipeline.run.prepare, against the
        # box the controller is scheduled on (declared parameters, scheduling, covering).
        design = self.read_design(top["design"], len(states), len(inputs), None)
        names = (*(p.name for p in parameters), *scheduling)
        analysis = (
            read_analysis(self, top["analysis"], len(states), names)
            if "analysis" in top
            else AnalysisSpec()
        )
        simulations = self.read_simulations(
            top, data, parameters, states, inputs, scheduling, disturbances=disturbances
        )
        design = read_actuator_region(self, top, design, states, bool(simulations))
        return {
            "name": self.name,
            "description": self.description,
            "outputs": outputs,
            "disturbances": disturbances,
            "design": design,
            "analysis": analysis,
            "simulations": simulations,
            "discretize": self.read_discretize(top),  # before the locations are copied
        }

    def read_discretize(self, top: Mapping[str, Node]) -> DiscretizeSpec | None:
        """``discretize:``, or None (read after the constants: Ts may use them)."""
        if "discretize" not in top:
            return None
        return read_discretize(self, top["discretize"], top.get("time"))

    def read_parameters(
        self, nodes: Mapping[str, Node], time: Node | None = None
    ) -> tuple[Parameter, ...]:
        """The parameters, after the ``time`` key (their rates are per step on a discrete plant)."""
        self.sample_time = read_time(self, time) if time is not None else None
        parameters = []
        for key, given in nodes.items():
            path = f"parameters.{key}"
            node, bounds, rate = parameter_entry(
                self, given, path, outward=_float_outward, sample_time=self.sample_time
            )
            lower = self.constant_number(bounds[0], f"{path}[0]", "parameter bounds")
            upper = self.constant_number(bounds[1], f"{path}[1]", "parameter bounds")
            if not (lower < upper and float(lower) < float(upper)):
                raise self.error(
                    f"expected min < max, found min = {bounds[0].value} and max = "
                    f"{bounds[1].value}",
                    path,
                    node,
                )
            if not math.isfinite(float(upper) - float(lower)):
                if self.exact_parameters is not None:
                    from lpvtool.spec.exact_expr import sympy_digits4

                    width = sympy_digits4(upper - lower)
                else:
                    import sympy

                    width = f"{sympy.N(upper - lower, 4)}"
                raise self.error(
                    f"the range max − min = {width} is outside the float64 "
                    "range (about 1.8e308): lpvtool computes on the box in float64",
                    path,
                    node,
                )
            if self.exact_parameters is None:
                import sympy

                self.symbols[key] = sympy.Symbol(key, real=True)
            # Round outward: the float box that lpvtool certifies contains the declared one;
            # inward: the floats a refutation may use as its witness θ.
            parameters.append(
                Parameter(
                    key,
                    _float_outward(lower, -1),
                    _float_outward(upper, +1),
                    rate,
                    declared=(_float_outward(lower, +1), _float_outward(upper, -1)),
                )
            )
        return tuple(parameters)

    def design_method(self, node: Node) -> tuple[dict[str, Node], str]:
        """The design section's entries and method, with its key errors (no sympy needed)."""
        entries = self.mapping(
            node, "design", _DESIGN_KEYS, ("method",), what="a mapping with the key method"
        )
        method_node = entries["method"]
        is_text = isinstance(method_node, ScalarNode) and method_node.tag == _TAG + "str"
        method = str(method_node.value) if is_text else ""
        if method not in DESIGN_METHODS:
            raise self.error(
                f"unknown design method '{method}'{did_you_mean(method, DESIGN_METHODS)} "
                f"(expected one of {', '.join(DESIGN_METHODS)})"
                if is_text
                else f"expected one of {', '.join(DESIGN_METHODS)}, found {_describe(method_node)}",
                "design.method",
                method_node,
            )
        if method == "synthesis":
            return entries, method
        for key in entries:
            if key != "method" and key not in _METHOD_KEYS[method]:
                users = [m_ for m_, keys in _METHOD_KEYS.items() if key in keys] or ["synthesis"]
                raise self.error(
                    f"design.{key} is used only by method '{users[0]}', but this spec has "
                    f"method '{method}'; remove it or change the method",
                    f"design.{key}",
                    entries[key],
                )
        return entries, method

    def read_design(self, node: Node, n: int, m: int, q: int | None) -> DesignSpec:
        import numpy as np

        from lpvtool.numerics.arrays import readonly

        entries, method = self.design_method(node)
        if method == "synthesis":
            return read_synthesis_design(self, entries, m, n)
        if method == "none":
            return DesignSpec(method="none")
        literal = cast(Literal["lqr", "place", "gains"], method)
        if method == "lqr":
            Q = (
                self.weight(entries["Q"], "design.Q", n, definite=False, label="Q", unit="state")
                if "Q" in entries
                else readonly(np.eye(n))
            )
            R = (
                self.weight(entries["R"], "design.R", m, definite=True, label="R", unit="input")
                if "R" in entries
                else readonly(np.eye(m))
            )
            return DesignSpec(method=literal, Q=Q, R=R)
        if method == "place":
            if "poles" not in entries:
                raise self.error(
                    f"missing required key 'poles' for method 'place' (a list of {n} poles)",
                    "design.poles",
                    node,
                )
            return DesignSpec(method=literal, poles=self.read_poles(entries["poles"], n))
        if "gains" not in entries:
            raise self.error(
                "missing required key 'gains' for method 'gains' ("
                + (f"2^{q} = {2**q} matrices" if q is not None else "one matrix per vertex")
                + f" K_i, each {_size(m, n)})",
                "design.gains",
                node,
            )
        return DesignSpec(method=literal, gains=self.read_gains(entries["gains"], n, m, q))

    def weight(
        self, node: Node, path: str, size: int, *, definite: bool, label: str, unit: str
    ) -> np.ndarray:
        """Read 'identity', c (c·I) or a size×size symmetric (semi)definite matrix."""
        import numpy as np

        from lpvtool.numerics.arrays import readonly

        kind = "positive definite" if definite else "positive semidefinite"
        if isinstance(node, ScalarNode):
            text = str(node.value)
            if node.tag == _TAG + "str" and text.strip() == "identity":
                return readonly(np.eye(size))
            if (
                node.tag == _TAG + "str"
                and _NAME.match(text.strip())
                and text.strip() not in self.constants
                and text.strip() not in self.symbols
            ):
                raise self.error(
                    f"expected 'identity', a number or a {_size(size, size)} matrix, found "
                    f"{text!r}" + did_you_mean(text.strip(), ["identity", *self.constants]),
                    path,
                    node,
                )
            c = self.real(node, path, f"the weight {label}")
            if c < 0 or (definite and c == 0):
                raise self.error(
                    f"{label} = c·I must be {kind}: expected c {'>' if definite else '>='} 0, "
                    f"found {text}",
                    path,
                    node,
                )
            return readonly(c * np.eye(size))
        matrix = self.numeric_matrix(
            node,
            path,
            n_rows=size,
            n_cols=size,
            rows_reason=f"there {'is' if size == 1 else 'are'} {_count(size, unit)}",
            cols_reason=f"{label} is {_size(size, size)}, one column per {unit}",
            what=f"the weight {label}",
        )
        scale = max(1.0, float(np.abs(matrix).max()))
        asymmetry = float(np.abs(matrix - matrix.T).max())
        if asymmetry > _SYMMETRY_RTOL * scale:
            raise self.error(
                f"{label} must be symmetric; it differs from its transpose by {asymmetry:g}",
                path,
                node,
            )
        matrix = (matrix + matrix.T) / 2
        smallest = float(np.linalg.eigvalsh(matrix).min())
        tol = _DEFINITE_RTOL * scale
        if smallest < -tol or (definite and smallest <= tol):
            raise self.error(
                f"{label} must be symmetric {kind}; its smallest eigenvalue is {smallest:g}",
                path,
                node,
            )
        return readonly(matrix)

    def read_poles(self, node: Node, n: int) -> tuple[complex, ...]:
        import numpy as np

        path = "design.poles"
        items = self.sequence(node, path, what=f"a list of {n} poles")
        if len(items) != n:
            raise self.error(
                f"design.poles has {_count(len(items), 'pole')}, expected {n} "
                f"(one per state, n = {n})",
                path,
                node,
            )
        poles: list[complex] = []
        for i, item in enumerate(items):
            item_path = f"{path}[{i}]"
            if isinstance(item, SequenceNode):
                re_part, im_part = self.number_pair(
                    item,
                    item_path,
                    what="[re, im]",
                    expected="a complex pole as [re, im]",
                    context="poles",
                )
                poles.append(complex(float(re_part), float(im_part)))
            elif isinstance(item, ScalarNode):
                if item.tag == _TAG + "str" and _looks_complex(str(item.value)):
                    raise self.error(
                        f"a complex pole is written as a pair [re, im], e.g. [-1, 2] for "
                        f"-1+2j; found {item.value!r}",
                        item_path,
                        item,
                    )
                poles.append(complex(self.real(item, item_path, "poles"), 0.0))
            else:
                raise self.error(
                    f"expected a pole (a number, or [re, im]), found {_describe(item)}",
                    item_path,
                    item,
                )
            if self.sample_time is not None and not abs(poles[-1]) < 1:
                raise self.error(
                    f"the pole {poles[-1]:g} has |p| = {abs(poles[-1]):.6g} ≥ 1: a discrete-time "
                    f"plant (Ts = {self.sample_time:g} s) needs closed-loop poles inside the "
                    "unit disc, |p| < 1 (a continuous pole s maps to exp(s·Ts))",
                    item_path,
                    item,
                )
        for i, pole in enumerate(poles):
            if pole.imag != 0:
                mates = sum(1 for other in poles if other == pole.conjugate())
                if mates != sum(1 for other in poles if other == pole):
                    raise self.error(
                        f"complex poles must come in conjugate pairs so that K is real; "
                        f"{pole} has no partner {pole.conjugate()}",
                        f"{path}[{i}]",
                        items[i],
                    )
        with np.errstate(all="ignore"):
            coefficients = np.poly(np.array(poles, dtype=complex))
        if not np.all(np.isfinite(coefficients)):
            raise self.error(
                "the characteristic polynomial of these poles has coefficients outside the "
                "float64 range (about 1.8e308), so no gain can be computed for them; choose "
                "poles of smaller magnitude",
                path,
                node,
            )
        return tuple(poles)


def _looks_complex(text: str) -> bool:
    """Whether ``text`` is a Python complex literal such as ``-1+2j`` (not a real)."""
    try:
        value = complex(text.replace(" ", ""))
    except ValueError:
        return False
    return "j" in text.lower() and value.imag != 0
