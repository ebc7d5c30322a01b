"""Fast float64 functions of exact entries, built from their coefficients (no code text).

The simulation's right-hand side evaluates A(θ), B(θ) and θ(t) at one point per call,
thousands of times: a per-point pass through numpy coefficient arrays
(:func:`lpvtool.numerics.exact.compile_entries`) costs tens of microseconds there, a
tree of small Python closures about one. This module builds that tree from an
:class:`~lpvtool.numerics.exact.Exact`'s own data; nothing is parsed, compiled or
evaluated as text (the package has no ``eval``/``exec``):

* numbers are the float64 rounding of each exact coefficient;
* variables are slots: the parameters (in order, shifted by a centre when asked),
  then the atoms, computed once per call, arguments before the atoms that use them;
* functions come from a fixed table (``sin``, ``exp`` … of ``math`` or ``numpy``),
  chosen by the atom's function name, which the spec parser only sets from that table.

The operations run in the order a printed formula would: a term is its coefficient,
then the atoms, then the parameters, multiplied left to right (``40*pi*t`` as sympy
prints it, so ``lambdify``'s float rounding is kept), a sum left to right, a quotient
``num/den``: on the shipped specs the values are lambdify's, bit for bit.

:func:`derivative_functions` builds d e/d θ_k the same way, by the chain rule on the
polynomial parts (fmpq_mpoly derivatives, exact) and the atoms' derivatives.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import Any

import numpy as np

from lpvtool.numerics.exact import Atom, Exact

__all__ = ["UnsupportedAtom", "derivative_functions", "entry_functions", "step_arguments"]


class UnsupportedAtom(Exception):
    """An atom this module cannot build (the caller uses its other path)."""


def _scalar_step(x: float) -> float:
    """The Heaviside step with step(0) = 1 (``nan`` counts as below 0, as before)."""
    return 1.0 if x >= 0 else 0.0


def _vector_step(x: Any) -> Any:
    return np.heaviside(x, 1.0)


def _namespace(module: str) -> dict[str, Any]:
    if module == "math":
        return {
            "sin": math.sin,
            "cos": math.cos,
            "tan": math.tan,
            "exp": math.exp,
            "log": math.log,
            "sqrt": math.sqrt,
            "abs": abs,
            "step": _scalar_step,
            "sign": lambda x: math.copysign(1.0, x) if x else 0.0,
        }
    return {
        "sin": np.sin,
        "cos": np.cos,
        "tan": np.tan,
        "exp": np.exp,
        "log": np.log,
        "sqrt": np.sqrt,
        "abs": np.abs,
        "step": _vector_step,
        "sign": np.sign,
    }


_FUNCTION_NAMES = ("sin", "cos", "tan", "exp", "log", "sqrt", "abs", "step")

Node = Callable[[list[Any]], Any]


def _float(q: Any) -> float:
    """The float64 rounding of a rational (±inf when it overflows)."""
    f = Fraction(int(q.p), int(q.q))
    try:
        return float(f)
    except OverflowError:
        return math.inf if f > 0 else -math.inf


def _const(c: float) -> Node:
    return lambda v: c


def _slot(i: int) -> Node:
    return lambda v: v[i]


def _power(node: Node, e: int) -> Node:
    return node if e == 1 else (lambda v: node(v) ** e)


def _binary(op: Callable[[Any, Any], Any], a: Node, b: Node) -> Node:
    return lambda v: op(a(v), b(v))


def _neg(a: Node) -> Node:
    return lambda v: -a(v)


def _call(fn: Callable[[Any], Any], a: Node) -> Node:
    return lambda v: fn(a(v))


def _product(nodes: list[Node]) -> Node:
    out = nodes[0]
    for n in nodes[1:]:
        out = _binary(operator.mul, out, n)
    return out


def _sum(nodes: list[Node]) -> Node:
    if not nodes:
        return _const(0.0)
    out = nodes[0]
    for n in nodes[1:]:
        out = _binary(operator.add, out, n)
    return out


class _Builder:
    """Closure trees for entries over the parameter slots, atoms in further slots."""

    def __init__(
        self, parameters: tuple[str, ...], shift: Sequence[Fraction] | None, module: str
    ) -> None:
        self.parameters = parameters
        self.shift = shift
        self.table = _namespace(module)
        self.atoms: dict[str, int] = {}  # atom name → its slot
        self.atom_nodes: list[Node] = []  # in slot order, after the parameters
        self.dcache: dict[tuple[str, int], Node | None] = {}

    # -- values ----------------------------------------------------------------

    def atom(self, atom: Atom) -> Node:
        slot = self.atoms.get(atom.name)
        if slot is not None:
            return _slot(slot)
        if atom.function == "pi":
            node = _const(math.pi)
        elif atom.function == "pow":
            assert atom.argument is not None and atom.power is not None
            node = _binary(operator.pow, self.value(atom.argument), self.value(atom.power))
        elif atom.function in _FUNCTION_NAMES and atom.argument is not None:
            node = _call(self.table[atom.function], self.value(atom.argument))
        else:
            raise UnsupportedAtom(atom.name)
        slot = len(self.parameters) + len(self.atom_nodes)
        self.atom_nodes.append(node)
        self.atoms[atom.name] = slot
        return _slot(slot)

    def generators(self, entry: Exact) -> list[Node | None]:
        gens: list[Node | None] = [_slot(self.parameters.index(p)) for p in entry.parameters]
        used = entry.used()  # an unused atom is not computed (log(0) would raise)
        return gens + [self.atom(a) if a.name in used else None for a in entry.atoms]

    def poly(self, poly: Any, gens: list[Node | None], q: int) -> Node:
        terms = []
        order = list(range(q, len(gens))) + list(range(q))  # atoms, then parameters
        for monom, coeff in zip(poly.monoms(), poly.coeffs(), strict=True):
            factors = []
            for g in order:
                if monom[g]:
                    node = gens[g]
                    assert node is not None
                    factors.append(_power(node, int(monom[g])))
            c = _float(coeff)
            if not factors:
                terms.append(_const(c))
            elif c == 1:
                terms.append(_product(factors))
            elif c == -1:
                terms.append(_product([_neg(factors[0]), *factors[1:]]))
            else:
                terms.append(_product([_const(c), *factors]))
        return _sum(terms)

    def value(self, entry: Exact) -> Node:
        gens = self.generators(entry)
        q = len(entry.parameters)
        num, den = entry.num, entry.den
        if self.shift is not None and any(self.shift):
            from lpvtool.numerics.exact import _shifted

            num, den = _shifted(num, list(self.shift), q), _shifted(den, list(self.shift), q)
        top = self.poly(num, gens, q)
        if den.is_one():
            return top
        return _binary(operator.truediv, top, self.poly(den, gens, q))

    # -- derivatives (no shift: the caller's entries are signals of t) ---------

    def derivative(self, entry: Exact, k: int) -> Node | None:
        """D entry / d θ_k, or None where it is 0."""
        gens = self.generators(entry)
        q = len(entry.parameters)
        used = entry.used()
        dgens: list[Node | bool | None] = [i == k for i in range(q)]
        dgens += [self.atom_derivative(a, k) if a.name in used else None for a in entry.atoms]

        def d_poly(poly: Any) -> Node | None:
            parts = []
            for g, dg in enumerate(dgens):
                if dg is None or dg is False:
                    continue
                dp = poly.derivative(g)
                if dp.is_zero():
                    continue
                node = self.poly(dp, gens, q)
                parts.append(node if dg is True else _binary(operator.mul, node, dg))
            return _sum(parts) if parts else None

        num, den = entry.num, entry.den
        dn = d_poly(num)
        if den.is_one():
            return dn
        n, d = self.poly(num, gens, q), self.poly(den, gens, q)
        dd = d_poly(den)
        zero = _const(0.0)
        top = _binary(
            operator.sub,
            _binary(operator.mul, dn or zero, d),
            _binary(operator.mul, n, dd or zero),
        )
        return _binary(operator.truediv, top, _power(d, 2))

    def atom_derivative(self, atom: Atom, k: int) -> Node | None:
        key = (atom.name, k)
        if key in self.dcache:
            return self.dcache[key]
        a = self.atom(atom)
        f = atom.function
        node: Node | None = None
        # pi and a step have no derivative here (a step's jump: see step_arguments)
        if f not in ("pi", "step") and atom.depends_on(self.parameters[k : k + 1]):
            node = self._chain(atom, a, k)
        self.dcache[key] = node
        return node

    def _chain(self, atom: Atom, a: Node, k: int) -> Node:
        """D atom / d θ_k = f'(x)·dx (``a`` is the atom's own value)."""
        assert atom.argument is not None
        f, t = atom.function, self.table
        x = self.value(atom.argument)
        dx = self.derivative(atom.argument, k) or _const(0.0)
        mul, div = operator.mul, operator.truediv
        if f == "sin":
            return _binary(mul, _call(t["cos"], x), dx)
        if f == "cos":
            return _binary(mul, _neg(_call(t["sin"], x)), dx)
        if f == "tan":
            return _binary(mul, _binary(operator.add, _const(1.0), _power(a, 2)), dx)
        if f == "exp":
            return _binary(mul, a, dx)
        if f == "log":
            return _binary(div, dx, x)
        if f == "sqrt":
            return _binary(div, dx, _binary(mul, _const(2.0), a))
        if f == "abs":
            return _binary(mul, _call(t["sign"], x), dx)
        if f == "pow":
            assert atom.power is not None
            y = self.value(atom.power)
            dy = self.derivative(atom.power, k) or _const(0.0)
            inner = _binary(
                operator.add,
                _binary(mul, dy, _call(t["log"], x)),
                _binary(div, _binary(mul, y, dx), x),
            )
            return _binary(mul, a, inner)
        raise UnsupportedAtom(atom.name)

    def function(self, results: list[Node | None]) -> Callable[..., list[Any]]:
        """``f(θ_1, …, θ_q)`` → the results' values (a None result is 0)."""
        q = len(self.parameters)
        shift = self.shift if self.shift is not None else [Fraction(0)] * q
        offsets = [float(c) if c else None for c in shift]
        shifted = any(o is not None for o in offsets)
        atoms = tuple(self.atom_nodes)
        nodes = tuple(_const(0.0) if r is None else r for r in results)

        def evaluate(*theta: Any) -> list[Any]:
            if shifted:
                v = [t if o is None else t - o for t, o in zip(theta, offsets, strict=True)]
            else:
                v = list(theta)
            for atom in atoms:
                v.append(atom(v))
            return [node(v) for node in nodes]

        return evaluate


def entry_functions(
    entries: Sequence[Exact],
    parameters: tuple[str, ...],
    *,
    centre: Sequence[float] | np.ndarray | None = None,
    module: str = "math",
) -> Callable[..., list[Any]]:
    """``f(θ_1, …, θ_q)`` → the entries' values, as a list (one float each, or arrays).

    ``module`` is ``"math"`` (one point, floats; a pole raises ZeroDivisionError) or
    ``"numpy"`` (arrays; a pole is inf or nan). ``centre``: as in
    :func:`~lpvtool.numerics.exact.compile_entries`, each part expanded exactly in
    θ − c first. Every entry must be over ``parameters``.

    Raises
    ------
    UnsupportedAtom
        An atom with a function outside the table.
    """
    shift = None if centre is None else [Fraction(float(c)) for c in centre]
    for e in entries:
        if e.parameters != parameters:
            raise ValueError(f"entry over {e.parameters}, expected {parameters}")
    b = _Builder(parameters, shift, module)
    results: list[Node | None] = [b.value(e) for e in entries]
    return b.function(results)


def derivative_functions(
    entries: Sequence[Exact], parameters: tuple[str, ...], k: int, *, module: str = "numpy"
) -> Callable[..., list[Any]]:
    """``f(θ)`` → the derivatives d e / d θ_k of the entries (a step's jump counts 0)."""
    b = _Builder(parameters, None, module)
    return b.function([b.derivative(e, k) for e in entries])


def step_arguments(entry: Exact) -> list[Exact]:
    """The arguments of the steps an entry uses, with those of its atoms' arguments."""
    out: dict[str, Exact] = {}

    def walk(value: Exact) -> None:
        used = value.used()
        for atom in value.atoms:
            if atom.name not in used:
                continue
            for part in (atom.argument, atom.power):
                if part is not None:
                    walk(part)
            if atom.function == "step" and atom.argument is not None:
                out.setdefault(atom.name, atom.argument)

    walk(entry)
    return list(out.values())
