"""The section readers of constants, model, z and w names, scheduling, gains, scenarios.

:class:`SectionReader` adds them to :class:`~lpvtool.spec.nodes.NodeReader`;
:mod:`lpvtool.spec.load` puts the sections together into a :class:`Spec`.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from fractions import Fraction
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

from yaml.nodes import Node

from lpvtool.errors import SpecError, raise_spec_errors
from lpvtool.spec.compose import plural, shape_text, there_are
from lpvtool.spec.nodes import NodeReader
from lpvtool.spec.schema import SPEC_SCHEMA
from lpvtool.spec.types import MATRIX_NAMES, Parameter

if TYPE_CHECKING:  # imported where values are built: structural errors come first
    import numpy as np
    import sympy

    from lpvtool.numerics.exact import Exact
    from lpvtool.spec.scenarios import Scenario

__all__ = ["SectionReader"]

_MODEL_KEYS: tuple[str, ...] = tuple(SPEC_SCHEMA["properties"]["model"]["properties"])
_MODEL_REQUIRED: tuple[str, ...] = tuple(SPEC_SCHEMA["properties"]["model"]["required"])
_MODEL_CONTEXT = "matrix entries may use only constants and parameters"


class SectionReader(NodeReader):
    """The readers of the spec's sections other than parameters, design and analysis.

    ``constants``, ``model``, ``outputs``/``disturbances``, ``scheduling``,
    ``design.gains``, ``input_bounds`` and ``simulations``.
    """

    def read_simulations(
        self,
        top: Mapping[str, Node],
        data: Mapping[str, object],
        parameters: tuple[Parameter, ...],
        states: tuple[str, ...],
        inputs: tuple[str, ...],
        scheduling: Mapping[str, sympy.Expr],
        *,
        disturbances: tuple[str, ...] = (),
    ) -> tuple[Scenario, ...]:
        """``input_bounds`` and ``simulations:`` from the same tree: positions, then the data.

        ``disturbances`` names the channels of w, for the scenarios' ``w(t)``.
        """
        from lpvtool.spec.scenarios import read_input_bounds, read_scenarios, record_positions

        # checked even without scenarios; sympy's constants only if a bound uses one
        view = SimpleNamespace(
            file=self.file, locations=self.locations, constants=self.constant_view()
        )
        bounds = read_input_bounds(top, data, inputs, view)
        self.input_bounds = bounds  # the Spec keeps them too: export saturates with them
        self.state_bounds = read_input_bounds(top, data, states, self, key="state_bounds")
        if "simulations" not in top:
            return ()
        self.any_mapping(top["simulations"], "simulations", what="a mapping of simulations")
        record_positions(top["simulations"], "simulations", self.locations)
        return read_scenarios(
            data.get("simulations"),
            file=self.file,
            locations=self.locations,
            constants=self.constant_view(),
            parameters=tuple(p.name for p in parameters),
            states=states,
            inputs=inputs,
            n_vertices=None if scheduling else 2 ** len(parameters),
            input_bounds=bounds,
            disturbances=disturbances,
        )

    def top_bounds(self) -> dict[str, Any]:
        """The Spec's ``input_bounds`` and ``state_bounds``, as read by :meth:`read_simulations`."""
        return {"input_bounds": self.input_bounds, "state_bounds": self.state_bounds}

    def read_constants(self, nodes: Mapping[str, Node]) -> None:
        """Evaluate the constants in order; each may use the earlier ones only."""
        for key, node in nodes.items():
            value = self.expression(
                node,
                f"constants.{key}",
                self.constants,
                context="a constant may use only the constants defined before it",
            )
            self.constants[key] = value

    def constant_view(self) -> Mapping[str, sympy.Expr]:
        """The constants as sympy numbers, made when first used (:meth:`sympy_constants`)."""
        if self.exact_parameters is None:
            return self.constants
        from lpvtool.spec.lazy import LazyMapping

        view = LazyMapping(tuple(self.constants), self.sympy_constants)
        view.exact = dict(self.constants)  # the scenarios' flint pass (θ-free Exact values)
        return view

    def sympy_constants(self) -> dict[str, sympy.Expr]:
        """The constants as sympy numbers (in the exact pass, made from their exact values)."""
        if self.exact_parameters is None:
            return dict(self.constants)
        import sympy

        from lpvtool.spec.expr import parse_expression

        out: dict[str, sympy.Expr] = {}
        for key, value in self.constants.items():
            q = value.rational()
            if q is not None:
                out[key] = sympy.Rational(q.numerator, q.denominator)
            else:  # irrational: sympy's reading of the same text (a constant's is a string)
                out[key] = parse_expression(self.texts[f"constants.{key}"], dict(out))
        return out

    def model_shapes(
        self, given: Mapping[str, Node], states: tuple[str, ...], inputs: tuple[str, ...]
    ) -> tuple[dict[str, list[list[Node]]], list[SpecError]]:
        """The rows of every matrix given whose shape is right, and the errors of the others.

        The matrices are checked independently, so that every bad one is reported at
        once; D and Dw are checked only when the C and Bw they are sized by are good.
        """
        n, m = len(states), len(inputs)
        rows: dict[str, list[list[Node]]] = {}
        errors: list[SpecError] = []

        def attempt(
            key: str, n_rows: int | None, rows_reason: str, n_cols: int | None, cols_reason: str
        ) -> tuple[int, int] | None:
            path = f"model.{key}"
            try:
                found = self.rows(given[key], path)
                shape = self.check_shape(
                    found,
                    given[key],
                    path,
                    key,
                    n_rows=n_rows,
                    rows_reason=rows_reason,
                    n_cols=n_cols,
                    cols_reason=cols_reason,
                )
            except SpecError as exc:
                errors.append(exc)
                return None
            rows[key] = found
            return shape

        a_size = f"A is {shape_text(n, n)}"
        attempt("A", n, there_are(n, "state", states), n, f"one per state; {a_size}")
        b_shape = attempt("B", n, a_size, m, f"one per input; {there_are(m, 'input', inputs)}")
        p: int | None = n
        c_rows = f"C = I is {shape_text(n, n)}"
        if "C" in given:
            c_shape = attempt("C", None, "", n, f"one per state; {a_size}")
            p = c_shape[0] if c_shape is not None else None
            c_rows = f"C has {plural(p, 'row')}" if p is not None else ""
        if p is not None and "D" in given:
            attempt("D", p, c_rows, m, f"one per input; B is {shape_text(n, m)}")
        l_dist: int | None = m if b_shape is not None else None
        if "Bw" in given:
            bw_shape = attempt("Bw", n, a_size, None, "")
            l_dist = bw_shape[1] if bw_shape is not None else None
        if p is not None and l_dist is not None and "Dw" in given:
            bw_size = f"one per disturbance; Bw is {shape_text(n, l_dist)}"
            attempt("Dw", p, c_rows, l_dist, bw_size)
        return rows, errors

    def check_model_structure(
        self,
        node: Node,
        states: tuple[str, ...],
        inputs: tuple[str, ...],
        names: Collection[str],
    ) -> None:
        """Check ``model`` before any value is built: keys, shapes, every entry's syntax.

        Every error is raised at once, before sympy is imported (a spec error is
        reported in a fraction of a second). :meth:`read_model` then builds the values.

        Parameters
        ----------
        node
            The ``model`` node.
        states, inputs
            The names declared.
        names
            The names matrix entries may use: the constants and parameters.
        """
        given = self.mapping(
            node, "model", _MODEL_KEYS, _MODEL_REQUIRED, what="a mapping of the matrices A, B, ..."
        )
        rows, errors = self.model_shapes(given, states, inputs)
        for key, found in rows.items():
            try:
                self.entries(
                    found,
                    f"model.{key}",
                    lambda e, p: self.expression_syntax(e, p, names, context=_MODEL_CONTEXT),
                )
            except SpecError as exc:
                errors.append(exc)
        raise_spec_errors(sorted(errors, key=lambda e: (e.line or 0, e.column or 0)))

    def read_model_exact(
        self, node: Node, states: tuple[str, ...], inputs: tuple[str, ...]
    ) -> tuple[dict[str, tuple[Exact, ...]], dict[str, tuple[int, int]], frozenset[str]]:
        """:meth:`read_model` on python-flint: the entries (row-major), shapes and keys given.

        Every entry is held: a non-rational factor is an opaque atom, which sympy may
        fold where the exact layer does not (docs/flint-model-layer.md): the model's
        classification of such an entry is then coarser than sympy's, never finer.
        """
        from lpvtool.numerics.exact import exact_number

        assert self.exact_parameters is not None
        given = self.mapping(
            node, "model", _MODEL_KEYS, _MODEL_REQUIRED, what="a mapping of the matrices A, B, ..."
        )
        rows, errors = self.model_shapes(given, states, inputs)
        names = {**self.constants, **self.symbols}
        read: dict[str, tuple[Exact, ...]] = {}
        shapes: dict[str, tuple[int, int]] = {}
        for key, found in rows.items():
            try:
                values = self.entries(
                    found,
                    f"model.{key}",
                    lambda e, p: self.expression(e, p, names, context=_MODEL_CONTEXT),
                )
            except SpecError as exc:
                errors.append(exc)
                continue
            self.entry_texts[key] = tuple(tuple(str(e.value) for e in row) for row in found)
            read[key] = tuple(v for row in values for v in row)
            shapes[key] = (len(values), len(values[0]))
        raise_spec_errors(sorted(errors, key=lambda e: (e.line or 0, e.column or 0)))
        params = self.exact_parameters
        zero, one = exact_number(Fraction(0), params), exact_number(Fraction(1), params)
        n, m = len(states), len(inputs)
        if "C" not in read:
            read["C"] = tuple(one if i == j else zero for i in range(n) for j in range(n))
            shapes["C"] = (n, n)
        p = shapes["C"][0]
        if "D" not in read:
            read["D"], shapes["D"] = (zero,) * (p * m), (p, m)
        if "Bw" not in read:
            read["Bw"], shapes["Bw"] = read["B"], shapes["B"]
        l_dist = shapes["Bw"][1]
        if "Dw" not in read:
            read["Dw"] = read["D"] if l_dist == m else (zero,) * (p * l_dist)
            shapes["Dw"] = (p, l_dist)
        return (
            {key: read[key] for key in MATRIX_NAMES},
            {key: shapes[key] for key in MATRIX_NAMES},
            frozenset(given),
        )

    def read_model(
        self, node: Node, states: tuple[str, ...], inputs: tuple[str, ...]
    ) -> tuple[dict[str, sympy.ImmutableMatrix], frozenset[str]]:
        """Read the plant matrices, fill the defaults; also return the keys given."""
        import sympy

        given = self.mapping(
            node, "model", _MODEL_KEYS, _MODEL_REQUIRED, what="a mapping of the matrices A, B, ..."
        )
        rows, errors = self.model_shapes(given, states, inputs)
        names: dict[str, sympy.Expr] = {**self.constants, **self.symbols}
        read: dict[str, sympy.ImmutableMatrix] = {}
        for key, found in rows.items():
            try:
                values = self.entries(
                    found,
                    f"model.{key}",
                    lambda e, p: self.expression(e, p, names, context=_MODEL_CONTEXT),
                )
            except SpecError as exc:
                errors.append(exc)
                continue
            self.entry_texts[key] = tuple(tuple(str(e.value) for e in row) for row in found)
            read[key] = sympy.ImmutableMatrix(values)
        raise_spec_errors(sorted(errors, key=lambda e: (e.line or 0, e.column or 0)))
        n, m = len(states), len(inputs)
        A, B = read["A"], read["B"]
        C = read["C"] if "C" in read else sympy.ImmutableMatrix(sympy.eye(n))
        p = C.shape[0]
        D = read["D"] if "D" in read else sympy.ImmutableMatrix(sympy.zeros(p, m))
        Bw = read["Bw"] if "Bw" in read else B
        l_dist = Bw.shape[1]
        if "Dw" in read:
            Dw = read["Dw"]
        elif l_dist == m:
            Dw = D
        else:
            Dw = sympy.ImmutableMatrix(sympy.zeros(p, l_dist))
        matrices = {"A": A, "B": B, "C": C, "D": D, "Bw": Bw, "Dw": Dw}
        return {key: matrices[key] for key in MATRIX_NAMES}, frozenset(given)

    def check_signal_names(
        self,
        given: tuple[str, ...] | None,
        top: Mapping[str, Node],
        key: str,
        count: int,
        prefix: str,
        reason: str,
    ) -> tuple[str, ...]:
        """Check the names of z or w against their count, or make default names."""
        if given is None:
            defaults = tuple(f"{prefix}{i + 1}" for i in range(count))
            for default in defaults:
                if default in self.declared:
                    kind, path = self.declared[default]
                    raise self.error(
                        f"the default {key} name '{default}' is already used by a {kind}; "
                        f"give the {key} names explicitly",
                        path,
                        position=self.locations.get(path),
                    )
            return defaults
        if len(given) != count:
            raise self.error(
                f"{key} has {plural(len(given), 'name')} but {reason}: give {count}",
                key,
                top[key],
            )
        return given

    def read_scheduling(self, node: Node) -> dict[str, sympy.Expr]:
        """Read name → expression in the parameters (and constants)."""
        entries = self.any_mapping(node, "scheduling", what="a mapping name → expression")
        names: dict[str, sympy.Expr] = {**self.constants, **self.symbols}
        out: dict[str, sympy.Expr] = {}
        for key, (key_node, value) in entries.items():
            path = f"scheduling.{key}"
            self.declare(key, key_node, path, "scheduling variable")
            expr = self.expression(
                value, path, names, context="a scheduling variable is an expression of parameters"
            )
            if not (expr.free_symbols & set(self.symbols.values())):
                raise self.error(
                    f"scheduling variable '{key}' = {expr} does not depend on any parameter",
                    path,
                    value,
                )
            out[key] = expr
        return out

    def read_gains(self, node: Node, n: int, m: int, q: int | None) -> tuple[np.ndarray, ...]:
        """Read the given K_i (m×n each); their count is checked when q is given."""
        from lpvtool.numerics.arrays import readonly

        path = "design.gains"
        count = "one gain matrix per vertex" if q is None else f"{2**q} gain matrices"
        items = self.sequence(node, path, what=f"a list of {count}")
        if q is not None and len(items) != 2**q:
            raise self.error(
                f"design.gains has {plural(len(items), 'matrix', 'matrices')}, "
                f"expected 2^q = {2**q}: one K_i per vertex for q = {plural(q, 'parameter')}",
                path,
                node,
            )
        gains = []
        for i, item in enumerate(items):
            gain = self.numeric_matrix(
                item,
                f"{path}[{i}]",
                n_rows=m,
                n_cols=n,
                rows_reason=f"K_{i + 1} is m×n = {shape_text(m, n)}, one row per input",
                cols_reason=f"one per state, n = {n}",
                what="gains",
            )
            gains.append(readonly(gain))
        return tuple(gains)
