"""Reading YAML nodes with positions: the building blocks of every section reader.

:class:`NodeReader` walks a composed YAML tree and keeps, for each key path, where it
is (line, column) and the scalar text as written. It also catches what PyYAML lets
through silently: duplicate mapping keys, unknown keys (with a did-you-mean), and
booleans or dates where numbers are expected.

Numbers and expression strings go through :func:`lpvtool.spec.expr.parse_expression`
and stay exact. PyYAML reads ``47e-6`` (no dot) as a string; it is parsed as an
expression, which is intended.
"""

from __future__ import annotations

import keyword
import math
import re
import sys
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, TypeVar, cast

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from lpvtool.errors import SpecError, raise_spec_errors
from lpvtool.spec.compose import (
    TAG,
    TOO_DEEP,
    describe,
    inner_position,
    join_path,
    plural,
    yaml_error,
)
from lpvtool.spec.expr import (
    BUILTIN_CONSTANT_NAMES,
    DEFAULT_FUNCTION_NAMES,
    ExpressionError,
    check_syntax,
    did_you_mean,
    parse_expression,
)
from lpvtool.spec.lazy import NotExact
from lpvtool.spec.schema import DESIGN_METHODS

if TYPE_CHECKING:  # imported where values are built: structural errors come first
    import numpy as np
    import sympy

__all__ = ["NAME", "RESERVED_NAMES", "NodeReader", "NotExact"]

#: Names a spec may not declare: they already mean something in expressions.
RESERVED_NAMES: frozenset[str] = frozenset(BUILTIN_CONSTANT_NAMES) | frozenset(
    DEFAULT_FUNCTION_NAMES
)

#: A declarable name: an ASCII identifier.
NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_T = TypeVar("_T")
_R = TypeVar("_R")

_NON_FINITE = re.compile(r"[+-]?\.?(inf|infinity|nan)\Z", re.IGNORECASE)


class NodeReader:
    """The YAML node readers that every section uses: structure, names, numbers, matrices."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.locations: dict[str, tuple[int, int]] = {}
        self.texts: dict[str, str] = {}  # key path -> scalar text as written
        self.declared: dict[str, tuple[str, str]] = {}  # name -> (kind, path)
        self.constants: dict[str, sympy.Expr] = {}
        self.symbols: dict[str, sympy.Symbol] = {}
        self.entry_texts: dict[str, tuple[tuple[str, ...], ...]] = {}
        self.input_bounds: tuple[np.ndarray, np.ndarray] | None = None  # top-level key
        self.state_bounds: tuple[np.ndarray, np.ndarray] | None = None  # top-level key
        #: Set while the values are read on python-flint (the loader's exact pass): then
        #: ``constants`` and ``symbols`` hold :class:`~lpvtool.numerics.exact.Exact` values
        #: and :meth:`constant_number` gives Fractions or ExactReals (:mod:`lpvtool.spec.load`).
        self.exact_parameters: tuple[str, ...] | None = None
        # Only for turning scalar nodes into Python values with YAML's own rules.
        self.constructor = yaml.SafeLoader("")

    # -- errors and positions ------------------------------------------------

    def error(
        self,
        message: str,
        path: str | None,
        node: Node | None = None,
        *,
        position: tuple[int, int] | None = None,
    ) -> SpecError:
        """A :class:`SpecError` at ``path``, located at ``position`` or at ``node``."""
        if position is None and node is not None:
            position = (node.start_mark.line + 1, node.start_mark.column + 1)
        return SpecError(
            message,
            file=self.file,
            path=path or None,
            line=position[0] if position else None,
            column=position[1] if position else None,
        )

    def at(self, node: Node, path: str) -> None:
        """Record where ``path`` is."""
        self.locations[path] = (node.start_mark.line + 1, node.start_mark.column + 1)

    # -- structure -----------------------------------------------------------

    def check_duplicate_keys(self, root: Node) -> None:
        """Reject every mapping that repeats a key anywhere in the document (all at once)."""
        errors: list[SpecError] = []
        seen_nodes: set[int] = set()
        stack: list[tuple[Node, str]] = [(root, "")]
        while stack:
            node, path = stack.pop()
            if id(node) in seen_nodes:
                continue  # an alias of a node already checked
            seen_nodes.add(id(node))
            if isinstance(node, SequenceNode):
                stack.extend((item, f"{path}[{i}]") for i, item in enumerate(node.value))
            elif isinstance(node, MappingNode):
                first: dict[tuple[str, str], Node] = {}
                for key, value in node.value:
                    label = str(key.value) if isinstance(key, ScalarNode) else repr(key.value)
                    child = f"{path}.{label}" if path else label
                    ident = (key.tag, label)
                    if isinstance(key, ScalarNode) and ident in first:
                        previous = first[ident].start_mark.line + 1
                        errors.append(
                            self.error(
                                f"duplicate key '{label}' (first given on line {previous}); "
                                "YAML would silently keep only the last one",
                                child,
                                key,
                            )
                        )
                    first[ident] = key
                    stack.append((value, child))
        raise_spec_errors(sorted(errors, key=lambda e: (e.line or 0, e.column or 0)))

    def mapping(
        self,
        node: Node,
        path: str,
        allowed: Sequence[str],
        required: Sequence[str] = (),
        *,
        what: str = "a mapping",
    ) -> dict[str, Node]:
        """Check a mapping's keys: unknown keys (did-you-mean) and missing ones, all at once."""
        entries = self.any_mapping(node, path, what=what)
        errors: list[SpecError] = []
        for key, (key_node, _) in entries.items():
            if key not in allowed:
                errors.append(
                    self.error(
                        f"unknown key '{key}'{did_you_mean(key, allowed)} "
                        f"(allowed here: {', '.join(allowed)})",
                        join_path(path, key),
                        key_node,
                    )
                )
        for key in required:
            if key not in entries:
                errors.append(
                    self.error(
                        f"missing required key '{key}'" + _REQUIRED_HINTS.get(key, ""),
                        join_path(path, key),
                        node,
                    )
                )
        raise_spec_errors(errors)
        return {key: value for key, (_, value) in entries.items()}

    def any_mapping(
        self, node: Node, path: str, *, what: str = "a mapping"
    ) -> dict[str, tuple[Node, Node]]:
        """Return a mapping's entries by key text, in file order, recording positions."""
        if not isinstance(node, MappingNode):
            raise self.error(f"expected {what}, found {describe(node)}", path, node)
        entries: dict[str, tuple[Node, Node]] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, ScalarNode):
                raise self.error(
                    f"expected a name as key, found {describe(key_node)}", path, key_node
                )
            key = str(key_node.value)
            self.at(value_node, join_path(path, key))
            entries[key] = (key_node, value_node)
        return entries

    def sequence(self, node: Node, path: str, *, what: str) -> list[Node]:
        """Return a list's items, recording their positions; ``what`` names what is expected."""
        if not isinstance(node, SequenceNode):
            raise self.error(f"expected {what}, found {describe(node)}", path, node)
        for i, item in enumerate(node.value):
            self.at(item, f"{path}[{i}]")
        return list(node.value)

    def pair(self, node: Node, path: str, *, what: str, expected: str) -> tuple[Node, Node]:
        """The two items of ``[a, b]``; ``expected`` says what, for a list of another length."""
        items = self.sequence(node, path, what=what)
        if len(items) != 2:
            raise self.error(f"expected {expected}, found a list of {len(items)}", path, node)
        return items[0], items[1]

    def number_pair(
        self, node: Node, path: str, *, what: str, expected: str, context: str
    ) -> tuple[sympy.Expr, sympy.Expr]:
        """``[a, b]`` as two numbers that may use the constants (see :meth:`pair`)."""
        items = self.pair(node, path, what=what, expected=expected)
        a, b = (self.constant_number(x, f"{path}[{i}]", context) for i, x in enumerate(items))
        return a, b

    def string(self, node: Node, path: str) -> str:
        """Read a YAML string (not a number or boolean)."""
        if not (isinstance(node, ScalarNode) and node.tag == TAG + "str"):
            raise self.error(f"expected a string, found {describe(node)}", path, node)
        return str(node.value)

    # -- names ---------------------------------------------------------------

    def declare(self, name: str, node: Node, path: str, kind: str) -> None:
        """Check a declared name: an identifier, not reserved, not used before."""
        if not NAME.match(name) or keyword.iskeyword(name):
            raise self.error(
                f"expected a name (an ASCII identifier such as 'v_c' or 'theta1', not a "
                f"Python keyword) for this {kind}, found {name!r}",
                path,
                node,
            )
        if name in RESERVED_NAMES:
            meaning = "the constant pi" if name in BUILTIN_CONSTANT_NAMES else "a function"
            raise self.error(
                f"the {kind} name '{name}' would shadow {meaning} in expressions; "
                "choose another name",
                path,
                node,
            )
        if name in self.declared:
            other_kind, other_path = self.declared[name]
            line = self.locations.get(other_path, (None,))[0]
            where = f"{other_path}, line {line}" if line else other_path
            raise self.error(
                f"the name '{name}' is already used by a {other_kind} ({where}); "
                "every constant, parameter, state, input, output and disturbance needs "
                "its own name",
                path,
                node,
            )
        self.declared[name] = (kind, path)

    def name_list(self, node: Node, path: str, kind: str) -> tuple[str, ...]:
        """Read a non-empty list of new names of one ``kind`` (state, input, ...)."""
        items = self.sequence(node, path, what=f"a list of {kind} names")
        if not items:
            raise self.error(f"expected at least one {kind} name, found an empty list", path, node)

        def read(i: int, item: Node) -> str:
            item_path = f"{path}[{i}]"
            if not isinstance(item, ScalarNode) or item.tag != TAG + "str":
                raise self.error(f"expected a {kind} name, found {describe(item)}", item_path, item)
            self.declare(str(item.value), item, item_path, kind)
            return str(item.value)

        return tuple(self.each(enumerate(items), lambda pair: read(*pair)))

    # -- numbers and expressions ---------------------------------------------

    def expression(
        self, node: Node, path: str, names: Mapping[str, sympy.Expr], *, context: str
    ) -> sympy.Expr:
        """Read a number or an expression string into an exact sympy expression.

        ``context`` says which names are allowed here (e.g. "gains may use only
        constants"); it explains the error when a declared name that is not in
        ``names`` is used.
        """
        text = self.expression_text(node, path)
        assert isinstance(node, ScalarNode)  # expression_text rejects every other node
        if node.tag in (TAG + "int", TAG + "float"):
            return self.yaml_number(node, path)
        try:
            if self.exact_parameters is not None:
                from lpvtool.spec.exact_expr import ExactNames, parse_exact

                return parse_exact(text, ExactNames.of(self.exact_parameters, names))
            return parse_expression(text, names)
        except ExpressionError as exc:
            raise self.expression_error(exc, node, path, context=context) from None

    def expression_syntax(
        self, node: Node, path: str, names: Collection[str], *, context: str
    ) -> None:
        """Check what :meth:`expression` checks before it needs values; build nothing.

        The node's kind, and an expression string's syntax, constructs and names
        (:func:`lpvtool.spec.expr.check_syntax`), with the same messages; numbers and
        values are read later by :meth:`expression`. No sympy is imported.
        """
        text = self.expression_text(node, path)
        assert isinstance(node, ScalarNode)  # expression_text rejects every other node
        if node.tag != TAG + "str":
            return
        try:
            check_syntax(text, names)
        except ExpressionError as exc:
            raise self.expression_error(exc, node, path, context=context) from None

    def expression_text(self, node: Node, path: str) -> str:
        """The text of a number or expression node; reject other nodes and inf/nan text."""
        if not isinstance(node, ScalarNode):
            raise self.error(
                f"expected a number or an expression string, found {describe(node)}",
                path,
                node,
            )
        text = str(node.value)
        self.texts[path] = text
        if node.tag in (TAG + "int", TAG + "float"):
            return text
        if node.tag != TAG + "str":
            raise self.error(
                f"expected a number or an expression string, found {describe(node)}",
                path,
                node,
            )
        if _NON_FINITE.match(text.strip()):
            raise self.error(f"expected a finite number, found {text!r}", path, node)
        return text

    def expression_error(
        self, exc: ExpressionError, node: ScalarNode, path: str, *, context: str
    ) -> SpecError:
        """The located :class:`SpecError` of an expression's error."""
        message = exc.message
        if exc.name is not None and exc.name in self.declared:
            kind, where = self.declared[exc.name]
            message = f"{context}, found the {kind} '{exc.name}' ({where})"
        return self.error(
            f"in {node.value!r} at character {exc.column}: {message}",
            path,
            position=inner_position(node, exc.column),
        )

    def yaml_number(self, node: ScalarNode, path: str) -> sympy.Expr:
        """Turn a YAML int/float into an exact sympy number, rejecting inf and nan."""
        value = self.constructor.construct_object(node)
        if isinstance(value, float) and not math.isfinite(value):
            raise self.error(f"expected a finite number, found {node.value}", path, node)
        if self.exact_parameters is not None:
            return self._exact_yaml_number(node, path, value)
        import sympy

        # Read the decimal text exactly when it is also a Python literal (it nearly
        # always is); YAML 1.1 oddities such as octal 010 or 1:30 keep YAML's value.
        try:
            exact = parse_expression(str(node.value), {})
        except ExpressionError:
            exact = None
        if exact is not None and exact.is_Rational and float(exact) == float(value):
            return cast(sympy.Expr, exact)
        if isinstance(value, int):
            if abs(value) > sys.float_info.max:
                raise self.error(
                    f"the number {node.value} is outside the float64 range", path, node
                )
            return sympy.Integer(value)
        return sympy.Rational(repr(value))

    def _exact_yaml_number(self, node: ScalarNode, path: str, value: object) -> Any:
        """:meth:`yaml_number` on python-flint: the same value, as an exact number."""
        from fractions import Fraction

        from lpvtool.numerics.exact import exact_number
        from lpvtool.spec.exact_expr import ExactNames, parse_exact

        assert self.exact_parameters is not None
        params = self.exact_parameters
        try:
            exact = parse_exact(str(node.value), ExactNames.of(params, {})).rational()
        except ExpressionError:
            exact = None
        if exact is not None and float(exact) == float(cast(float, value)):
            return exact_number(exact, params)
        if isinstance(value, int):
            if abs(value) > sys.float_info.max:
                raise self.error(
                    f"the number {node.value} is outside the float64 range", path, node
                )
            return exact_number(Fraction(value), params)
        return exact_number(Fraction(repr(value)), params)

    def constant_number(self, node: Node, path: str, what: str) -> sympy.Expr:
        """Read a number that may use the constants (but no parameter).

        In the exact pass, a Fraction, or an irrational number as an
        :class:`~lpvtool.spec.exact_real.ExactReal` (compared and rounded by arb).
        """
        value = self.expression(
            node, path, self.constants, context=f"{what} may use only constants"
        )
        if self.exact_parameters is None:
            return value
        from lpvtool.spec.exact_real import as_number

        return cast("sympy.Expr", as_number(value))

    def real(self, node: Node, path: str, what: str) -> float:
        """Read a number that may use the constants, as a float."""
        return float(self.constant_number(node, path, what))

    # -- matrices ------------------------------------------------------------

    def rows(self, node: Node, path: str) -> list[list[Node]]:
        """Read a list of rows of scalar nodes (no shape check yet)."""
        rows = self.sequence(node, path, what="a matrix (a list of rows, each a list)")
        if not rows:
            raise self.error("expected a matrix with at least one row, found []", path, node)
        result = []
        for i, row in enumerate(rows):
            entries = self.sequence(
                row, f"{path}[{i}]", what="a row (a list of entries, e.g. [0, 1])"
            )
            if not entries:
                raise self.error(
                    "expected a row with at least one entry, found []", f"{path}[{i}]", row
                )
            result.append(entries)
        return result

    def check_shape(
        self,
        rows: list[list[Node]],
        node: Node,
        path: str,
        label: str,
        *,
        n_rows: int | None,
        rows_reason: str,
        n_cols: int | None,
        cols_reason: str,
    ) -> tuple[int, int]:
        """Check the row count and every row length; return the shape.

        ``None`` for a size means "any, but the same for every row".
        """
        if n_rows is not None and len(rows) != n_rows:
            raise self.error(
                f"{path} has {plural(len(rows), 'row')} but {rows_reason}: "
                f"{label} must have {plural(n_rows, 'row')}",
                path,
                node,
            )
        width = n_cols if n_cols is not None else len(rows[0])
        reason = cols_reason if n_cols is not None else f"like {path}[0]"
        raise_spec_errors(
            [
                self.error(
                    f"{path}[{i}] has {plural(len(row), 'entry', 'entries')}, "
                    f"expected {width} ({reason})",
                    f"{path}[{i}]",
                    node.value[i],
                )
                for i, row in enumerate(rows)
                if len(row) != width
            ]
        )
        return len(rows), width

    def entries(
        self,
        rows: list[list[Node]],
        path: str,
        read: Callable[[Node, str], _R],
    ) -> list[list[_R]]:
        """Read every entry of a matrix with ``read``; every bad entry is reported at once."""
        cells = [(i, j, entry) for i, row in enumerate(rows) for j, entry in enumerate(row)]
        values = iter(self.each(cells, lambda cell: read(cell[2], f"{path}[{cell[0]}][{cell[1]}]")))
        return [[next(values) for _ in row] for row in rows]

    def each(self, items: Iterable[_T], read: Callable[[_T], _R]) -> list[_R]:
        """``read`` every item; the :class:`SpecError` of every bad item is raised at once.

        Only for items that do not depend on each other (the entries of a matrix, the
        names of a list), so that one error cannot cause the next.
        """
        values: list[_R] = []
        errors: list[SpecError] = []
        for item in items:
            try:
                values.append(read(item))
            except SpecError as exc:
                errors.append(exc)
        raise_spec_errors(errors)
        return values

    def numeric_matrix(
        self,
        node: Node,
        path: str,
        *,
        n_rows: int,
        n_cols: int,
        rows_reason: str,
        cols_reason: str,
        what: str,
    ) -> np.ndarray:
        """Read an n_rows×n_cols matrix of numbers (constants allowed) as float64."""
        import numpy as np

        rows = self.rows(node, path)
        self.check_shape(
            rows,
            node,
            path,
            path,
            n_rows=n_rows,
            rows_reason=rows_reason,
            n_cols=n_cols,
            cols_reason=cols_reason,
        )
        values = self.entries(rows, path, lambda n, p: self.constant_number(n, p, what))
        return np.array([[float(v) for v in row] for row in values], dtype=np.float64)

    def construct(self, root: Node) -> dict[str, object]:
        """Build the plain YAML data of the tree (YAML's own errors first; scenarios use it)."""
        try:
            data = self.constructor.construct_document(root)
        except yaml.MarkedYAMLError as exc:
            raise yaml_error(exc, self.file) from None
        except RecursionError:
            raise SpecError(TOO_DEEP, file=self.file) from None
        return data if isinstance(data, dict) else {}


_REQUIRED_HINTS: Mapping[str, str] = {
    "name": " (a short name of the plant)",
    "parameters": " (a mapping name: [min, max])",
    "states": " (a list of state names)",
    "inputs": " (a list of input names)",
    "model": " (a mapping with at least A and B)",
    "design": " (a mapping with at least method)",
    "A": " (the n×n state matrix)",
    "B": " (the n×m input matrix)",
    "method": " (one of " + ", ".join(DESIGN_METHODS) + ")",
}
