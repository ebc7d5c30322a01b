"""Fast float64 functions of exact entries: Python code generated from their coefficients.

The simulation's right-hand side evaluates A(θ), B(θ) and θ(t) at one point per call,
thousands of times: a per-point pass through numpy coefficient arrays
(:func:`lpvtool.numerics.exact.compile_entries`) costs tens of microseconds there, a
straight-line Python function about one. This module writes that function from an
:class:`~lpvtool.numerics.exact.Exact`'s own data, never from spec text:

* numbers are the ``repr`` of the float64 rounding of each exact coefficient;
* variables are positional arguments ``_p0 … _p{q-1}`` (the parameters, in order) and
  locals ``_a0 …`` (the atoms, computed once per call, arguments before the atoms that
  use them);
* functions are a fixed table (``sin``, ``exp`` … from ``math`` or ``numpy``), chosen by
  the atom's function name, which the spec parser only sets from that same table.

So the code's only inputs are rationals, indices and table keys; the names and texts
of the spec never reach :func:`compile`. A term is written coefficient first, then the
atoms, then the parameters (``40*pi*t`` as sympy prints it, so ``lambdify``'s float
rounding is kept), a quotient as ``(num)/(den)``.

:func:`derivative_functions` writes d e/d θ_k the same way, by the chain rule on the
polynomial parts (fmpq_mpoly derivatives, exact) and the atoms' derivatives.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from fractions import Fraction
from typing import Any, cast

import numpy as np

from lpvtool.numerics.exact import Atom, Exact

__all__ = ["UnsupportedAtom", "derivative_functions", "entry_functions", "step_arguments"]


class UnsupportedAtom(Exception):
    """An atom this module cannot write (the caller uses its other path)."""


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
            "pi": math.pi,
            "inf": math.inf,
            "__builtins__": {},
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
        "pi": math.pi,
        "inf": math.inf,
        "__builtins__": {},
    }


_FUNCTION_NAMES = ("sin", "cos", "tan", "exp", "log", "sqrt", "abs", "step")


def _number(q: Any) -> str:
    """The float64 rounding of a rational as code (``inf`` when it overflows)."""
    f = Fraction(int(q.p), int(q.q))
    try:
        value = float(f)
    except OverflowError:
        return "inf" if f > 0 else "(-inf)"
    if value == int(value) and abs(value) < 2**53:
        return str(int(value))
    return repr(value)


class _Writer:
    """Straight-line code for entries over the parameters ``_p0 …``, atoms as locals."""

    def __init__(self, parameters: tuple[str, ...], shift: Sequence[Fraction] | None) -> None:
        self.parameters = parameters
        self.shift = shift
        self.lines: list[str] = []
        self.atoms: dict[str, tuple[str, Atom]] = {}  # name → (local, atom)
        self.dvars: dict[tuple[str, int], str] = {}  # (atom name, k) → its derivative local

    # -- values ----------------------------------------------------------------

    def parameter(self, name: str) -> str:
        return f"_d{self.parameters.index(name)}"

    def atom(self, atom: Atom) -> str:
        hit = self.atoms.get(atom.name)
        if hit is not None:
            return hit[0]
        if atom.function == "pi":
            code = "pi"
        elif atom.function == "pow":
            assert atom.argument is not None and atom.power is not None
            code = f"({self.value(atom.argument)})**({self.value(atom.power)})"
        elif atom.function in _FUNCTION_NAMES and atom.argument is not None:
            code = f"{atom.function}({self.value(atom.argument)})"
        else:
            raise UnsupportedAtom(atom.name)
        local = f"_a{len(self.atoms)}"
        self.lines.append(f"    {local} = {code}")
        self.atoms[atom.name] = (local, atom)
        return local

    def generators(self, entry: Exact) -> list[str]:
        gens = [self.parameter(p) for p in entry.parameters]
        used = entry.used()  # an unused atom is not computed (log(0) would raise)
        return gens + [self.atom(a) if a.name in used else "0" for a in entry.atoms]

    def poly(self, poly: Any, gens: list[str], q: int) -> str:
        terms = []
        for monom, coeff in zip(poly.monoms(), poly.coeffs(), strict=True):
            factors = []
            order = list(range(q, len(gens))) + list(range(q))  # atoms, then parameters
            for g in order:
                e = monom[g]
                if e:
                    factors.append(gens[g] if e == 1 else f"{gens[g]}**{e}")
            c = _number(coeff)
            if not factors:
                terms.append(c)
            elif c == "1":
                terms.append("*".join(factors))
            elif c == "-1":
                terms.append("-" + "*".join(factors))
            else:
                terms.append(c + "*" + "*".join(factors))
        if not terms:
            return "0"
        return " + ".join(terms)

    def value(self, entry: Exact) -> str:
        gens = self.generators(entry)
        q = len(entry.parameters)
        num, den = entry.num, entry.den
        if self.shift is not None and any(self.shift):
            from lpvtool.numerics.exact import _shifted

            num, den = _shifted(num, list(self.shift), q), _shifted(den, list(self.shift), q)
        top = self.poly(num, gens, q)
        if den.is_one():
            return top
        return f"({top})/({self.poly(den, gens, q)})"

    # -- derivatives (no shift: the caller's entries are signals of t) ---------

    def derivative(self, entry: Exact, k: int) -> str:
        gens = self.generators(entry)
        q = len(entry.parameters)
        dgens = [("1" if i == k else "0") for i in range(q)]
        used = entry.used()
        dgens += [self.atom_derivative(a, k) if a.name in used else "0" for a in entry.atoms]

        def d_poly(poly: Any) -> str:
            parts = []
            for g, dg in enumerate(dgens):
                if dg == "0":
                    continue
                dp = poly.derivative(g)
                if dp.is_zero():
                    continue
                parts.append(f"({self.poly(dp, gens, q)})" + ("" if dg == "1" else f"*{dg}"))
            return " + ".join(parts) if parts else "0"

        num, den = entry.num, entry.den
        dn = d_poly(num)
        if den.is_one():
            return dn
        n, d = self.poly(num, gens, q), self.poly(den, gens, q)
        dd = d_poly(den)
        return f"(({dn})*({d}) - ({n})*({dd}))/(({d})**2)"

    def atom_derivative(self, atom: Atom, k: int) -> str:
        key = (atom.name, k)
        if key in self.dvars:
            return self.dvars[key]
        a = self.atom(atom)
        f = atom.function
        if f == "pi" or not atom.depends_on(self.parameters[k : k + 1]):
            self.dvars[key] = "0"
            return "0"
        assert atom.argument is not None
        x, dx = self.value(atom.argument), self.derivative(atom.argument, k)
        if f == "sin":
            code = f"cos({x})*({dx})"
        elif f == "cos":
            code = f"-sin({x})*({dx})"
        elif f == "tan":
            code = f"(1 + {a}**2)*({dx})"
        elif f == "exp":
            code = f"{a}*({dx})"
        elif f == "log":
            code = f"({dx})/({x})"
        elif f == "sqrt":
            code = f"({dx})/(2*{a})"
        elif f == "abs":
            code = f"sign({x})*({dx})"
        elif f == "step":
            code = "0"  # a jump where the argument crosses 0: see step_arguments
        elif f == "pow":
            assert atom.power is not None
            y, dy = self.value(atom.power), self.derivative(atom.power, k)
            code = f"{a}*(({dy})*log({x}) + ({y})*({dx})/({x}))"
        else:
            raise UnsupportedAtom(atom.name)
        local = f"_da{len(self.dvars)}"
        self.lines.append(f"    {local} = {code}")
        self.dvars[key] = local
        return local

    def compile(self, results: list[str], module: str) -> Callable[..., list[Any]]:
        q = len(self.parameters)
        args = ", ".join(f"_p{i}" for i in range(q))
        head = []
        for i in range(q):
            c = self.shift[i] if self.shift is not None else Fraction(0)
            if c:
                head.append(f"    _d{i} = _p{i} - {_number(_fmpq(c))}")
            else:
                head.append(f"    _d{i} = _p{i}")
        body = "\n".join([f"def _entries({args}):", *head, *self.lines])
        source = f"{body}\n    return [{', '.join(results)}]\n"
        namespace = _namespace(module)
        exec(compile(source, "<lpvtool exact entries>", "exec"), namespace)  # noqa: S102
        fn = namespace["_entries"]
        fn.source = source
        return cast(Callable[..., list[Any]], fn)


def _fmpq(c: Fraction) -> Any:
    import flint

    return flint.fmpq(c.numerator, c.denominator)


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
    w = _Writer(parameters, shift)
    results = [w.value(e) for e in entries]
    return w.compile(results, module)


def derivative_functions(
    entries: Sequence[Exact], parameters: tuple[str, ...], k: int, *, module: str = "numpy"
) -> Callable[..., list[Any]]:
    """``f(θ)`` → the derivatives d e / d θ_k of the entries (a step's jump counts 0)."""
    w = _Writer(parameters, None)
    results = [w.derivative(e, k) for e in entries]
    return w.compile(results, module)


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
