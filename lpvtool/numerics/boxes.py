"""Inf-sup interval enclosures over wide boxes: of exact entries (no mpmath), or of sympy's.

Used where an expression is bounded over the whole parameter box, not at a point:
the fictitious parameters' bounds (:mod:`lpvtool.plant.cover`) and the rates through
them (:mod:`lpvtool.lmi.pdlf.rate_map`).  Both work on sympy expressions, and sympy
brings mpmath, so mpmath is imported only when one of them runs (never by a check
that needs neither).

Why not arb balls (:mod:`lpvtool.numerics.intervals`) here: a ball's radius carries a
30-bit mantissa, so the ball of a wide range [lo, hi] overshoots each end by about
2⁻³⁰ (hi − lo).  That is still rigorous, but it moves the reported bounds of a
fictitious parameter (1/R over R ∈ [0.1, 3] gives 10.0000003, not 10.000000000000002)
and every number computed from them.  mpmath's intervals hold both endpoints at
170 bits and round each operation outward, so the box is exact and the bounds tight.

An exact entry (:class:`lpvtool.numerics.exact.Exact`, the flint reading) is bounded
without mpmath by :func:`exact_bounds`: rational interval arithmetic on the endpoints
(exact), with arb only for the atoms, at each endpoint of a monotone one (so the
ends stay tight), rounded outward. The sympy path (:func:`enclose`) is left for a
model read by the loader's sympy fallback.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from fractions import Fraction
from functools import cache
from typing import TYPE_CHECKING, Any

from lpvtool.errors import ModelError

if TYPE_CHECKING:
    import sympy

    from lpvtool.numerics.exact import Atom, Exact

__all__ = [
    "IV",
    "Unbounded",
    "enclose",
    "enclose_over_box",
    "exact_bounds",
    "exact_float_bounds",
    "toward_zero",
]

_PREC = 170


@cache
def _iv() -> Any:
    import mpmath

    ctx = mpmath.iv.__class__()  # a private context: no global mpmath setting changes
    ctx.prec = _PREC
    return ctx


class _LazyContext:
    """mpmath's interval context, imported on first use (``IV.mpf([lo, hi])``, ``IV.sqrt`` …)."""

    def __getattr__(self, name: str) -> Any:
        return getattr(_iv(), name)


#: The 170-bit inf-sup interval context (mpmath's ``iv``, private), imported lazily.
IV = _LazyContext()


def enclose_over_box(expr: sympy.Expr, box: Mapping[sympy.Symbol, Any]) -> Any:
    """Enclose a sympy expression over a box of intervals (no eval, no sympify)."""
    import sympy

    iv = _iv()
    if expr in box:
        return box[expr]
    if expr.is_Integer or expr.is_Rational:
        p, q = sympy.fraction(expr)
        return iv.mpf(int(p)) / iv.mpf(int(q))
    if expr.is_Float:
        p, q = sympy.Rational(expr).as_numer_denom()  # the Float's exact binary value
        return iv.mpf(int(p)) / iv.mpf(int(q))
    if expr == sympy.pi:
        return iv.pi
    if expr == sympy.E:
        return iv.e
    if expr.is_Add or expr.is_Mul:
        result = iv.mpf(0) if expr.is_Add else iv.mpf(1)
        for a in expr.args:
            v = enclose_over_box(a, box)
            result = result + v if expr.is_Add else result * v
        return result
    if expr.is_Pow:
        base, exp = expr.args
        b = enclose_over_box(base, box)
        if exp.is_Integer:
            return b ** int(exp)
        if exp == sympy.Rational(1, 2):
            return iv.sqrt(b)
        if exp.is_number:
            return iv.exp(enclose_over_box(exp, box) * iv.log(b))
        raise ModelError(f"cannot bound {expr}: a symbolic exponent")
    funcs = {
        sympy.sin: iv.sin,
        sympy.cos: iv.cos,
        sympy.tan: iv.tan,
        sympy.exp: iv.exp,
        sympy.log: iv.log,
        sympy.Abs: abs,
    }
    for f, g in funcs.items():
        if isinstance(expr, f):
            return g(enclose_over_box(expr.args[0], box))
    raise ModelError(f"cannot bound {expr} with interval arithmetic")


#: The name the callers use (the same function).
enclose = enclose_over_box


# -- exact entries (python-flint), without sympy or mpmath ---------------------

Span = tuple[Fraction, Fraction]


def exact_bounds(entry: Exact, box: Mapping[str, tuple[float, float]]) -> Span:
    """Rigorous inf-sup bounds [lo, hi] (exact rationals) of an exact entry over a box.

    ``box`` maps each parameter the entry uses to its (lower, upper) floats, read as
    the rationals they are. The polynomial parts are evaluated term by term in exact
    rational interval arithmetic (sums and products of endpoints, an integer power by
    its monotone pieces), so only the atoms round: a monotone atom (``sqrt``, ``exp``,
    ``log``, ``pow``, ``abs``) is an arb ball at each endpoint at :data:`_PREC` bits,
    taken outward (mid − rad, mid + rad, exact dyadics); ``sin``, ``cos`` are their
    ends' balls and ±1 where an extremum may lie inside, ``tan`` its ends' balls
    (unbounded where a pole may lie inside). A quotient is also bounded term by term
    and as quotient plus remainder, and the tightest of these holds (:func:`_exact_span`);
    mpmath bounded sympy's form of the value as written, so the two can differ.

    Raises
    ------
    ModelError
        If the entry is not defined everywhere on the box (a square root or logarithm
        of a range reaching below 0); :class:`Unbounded` for a divisor whose range
        holds 0 (:func:`exact_float_bounds` gives −inf, inf then).
    """
    spans: dict[str, Span] = {}
    for p in entry.parameters:
        if p in box:
            lo, hi = box[p]
            spans[p] = (Fraction(float(lo)), Fraction(float(hi)))
    return _exact_span(entry, spans)


def exact_float_bounds(entry: Exact, box: Mapping[str, tuple[float, float]]) -> tuple[float, float]:
    """:func:`exact_bounds` rounded toward zero to float64 each (±inf where they overflow).

    Not yet outward: the callers widen each end by one ulp (``np.nextafter``), which
    covers the rounding toward zero, as they did with mpmath's ``float(x.a)`` (mpmath
    converts toward zero); so the printed bounds are mpmath's, digit for digit (unless a
    float lies within 2⁻¹⁷⁰ of an end, where mpmath's rounded end and the exact one part).
    A divisor whose range holds 0 gives the bounds of :class:`Unbounded` (one infinite).
    """
    try:
        lo, hi = exact_bounds(entry, box)
    except Unbounded as exc:
        return exc.lower, exc.upper
    return toward_zero(lo), toward_zero(hi)


def toward_zero(x: Fraction) -> float:
    """The float64 next to x toward zero (mpmath's ``float`` of an mpf); ±inf on overflow."""
    try:
        f = float(x)
    except OverflowError:
        return float("inf") if x > 0 else float("-inf")
    if abs(Fraction(f)) > abs(x):
        f = math.nextafter(f, 0.0)
    return f


def _exact_span(entry: Exact, spans: Mapping[str, Span]) -> Span:
    """The span of num/den, intersected with the span of the same value split otherwise.

    num and den bounded apart lose their correlation ((3R + 2)/R on R ∈ [0.1, 3] gives
    [0.767, 110]). Two exact rewritings of the same value are bounded too, and each bound
    holds, so their intersection does: term by term over a monomial den (3 + 2·R⁻¹:
    [3.667, 23]), and the quotient and remainder of num by den (R + 1/(R + 1) for
    (R² + R + 1)/(R + 1)).
    """
    used = entry.used()
    gens: list[Span | None] = [spans.get(p) if p in used else None for p in entry.parameters]
    gens += [_atom_span(a, spans) if a.name in used else None for a in entry.atoms]
    num = _poly_span(entry.num, gens, entry)
    if entry.den.is_one():
        return num
    den = _poly_span(entry.den, gens, entry)
    lo, hi = _div(num, den, entry)
    for other in (_termwise_span, _division_span):
        span = other(entry, gens)
        if span is not None:
            lo, hi = max(lo, span[0]), min(hi, span[1])
    return lo, hi


def _termwise_span(entry: Exact, gens: list[Span | None]) -> Span | None:
    """Σ_t c_t·Π g^(a_t − b) for a monomial den c·Π g^b, each power on its own range."""
    if len(entry.den) != 1:
        return None
    (below,) = entry.den.monoms()
    d = entry.den.leading_coefficient()
    scale = Fraction(int(d.q), int(d.p))  # 1/d
    lo = hi = Fraction(0)
    for monom, coeff in zip(entry.num.monoms(), entry.num.coeffs(), strict=True):
        c = Fraction(int(coeff.p), int(coeff.q)) * scale
        term: Span = (c, c)
        for g, (a, b) in enumerate(zip(monom, below, strict=True)):
            e = int(a) - int(b)
            if not e:
                continue
            span = gens[g]
            if span is None or (e < 0 and span[0] <= 0 <= span[1]):
                return None
            power = _int_power(span, abs(e))
            term = _mul(term, power if e > 0 else (1 / power[1], 1 / power[0]))
        lo, hi = lo + term[0], hi + term[1]
    return lo, hi


def _division_span(entry: Exact, gens: list[Span | None]) -> Span | None:
    """The span of q + r/den, where num = q·den + r exactly (flint's division)."""
    q, r = divmod(entry.num, entry.den)
    if q.is_zero() or len(entry.den) == 1:
        return None
    whole = _poly_span(q, gens, entry)
    if r.is_zero():
        return whole
    try:
        rest = _div(_poly_span(r, gens, entry), _poly_span(entry.den, gens, entry), entry)
    except Unbounded:
        return None
    return whole[0] + rest[0], whole[1] + rest[1]


def _poly_span(poly: Any, gens: list[Span | None], entry: Exact) -> Span:
    lo = hi = Fraction(0)
    for monom, coeff in zip(poly.monoms(), poly.coeffs(), strict=True):
        c = Fraction(int(coeff.p), int(coeff.q))
        term: Span = (c, c)
        for g, e in enumerate(monom):
            if not e:
                continue
            span = gens[g]
            if span is None:
                raise ModelError(f"cannot bound {entry}: {entry.names[g]} has no range")
            term = _mul(term, _int_power(span, int(e)))
        lo, hi = lo + term[0], hi + term[1]
    return lo, hi


def _mul(a: Span, b: Span) -> Span:
    products = (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1])
    return min(products), max(products)


def _int_power(a: Span, n: int) -> Span:
    lo, hi = a
    if n % 2 == 1 or lo >= 0:
        return lo**n, hi**n
    if hi <= 0:
        return hi**n, lo**n
    return Fraction(0), max(lo**n, hi**n)


class Unbounded(ModelError):
    """A divisor whose range holds 0: the quotient is unbounded on the box.

    ``lower``/``upper``: float bounds of the quotient (one of them infinite), finite
    where the divisor only touches 0 at one end and the numerator keeps one sign.
    """

    def __init__(self, message: str, lower: float = -math.inf, upper: float = math.inf):
        super().__init__(message)
        self.lower, self.upper = lower, upper


def _one_sided(a: Span, b: Span) -> tuple[float, float]:
    """Bounds of a/b when b = [0, h] or [l, 0] and a keeps one sign; else (−inf, inf)."""
    inf = math.inf
    if b[0] == 0 < b[1] and a[0] >= 0:
        return toward_zero(a[0] / b[1]), inf
    if b[0] == 0 < b[1] and a[1] <= 0:
        return -inf, toward_zero(a[1] / b[1])
    if b[0] < 0 == b[1] and a[0] >= 0:
        return -inf, toward_zero(a[0] / b[0])
    if b[0] < 0 == b[1] and a[1] <= 0:
        return toward_zero(a[1] / b[0]), inf
    return -inf, inf


def _div(a: Span, b: Span, entry: Exact) -> Span:
    if b[0] <= 0 <= b[1]:
        raise Unbounded(
            f"division by zero: the divisor of {entry} ranges over [{float(b[0]):g}, "
            f"{float(b[1]):g}], which holds 0",
            *_one_sided(a, b),
        )
    return _mul(a, (1 / b[1], 1 / b[0]))


def _ball_span(ball: Any, what: str) -> Span:
    """The exact dyadic ends mid ∓ rad of an arb ball."""
    if not ball.is_finite():
        raise ModelError(f"{what} is not finite (or not real) on the box")
    m_man, m_exp = ball.mid().man_exp()
    r_man, r_exp = ball.rad().man_exp()
    mid = Fraction(int(m_man)) * Fraction(2) ** int(m_exp)
    rad = Fraction(int(r_man)) * Fraction(2) ** int(r_exp)
    return mid - rad, mid + rad


def _arb(x: Fraction) -> Any:
    import flint

    return flint.arb(flint.fmpq(x.numerator, x.denominator))


def _atom_span(atom: Atom, spans: Mapping[str, Span]) -> Span:
    import flint

    with flint.ctx.workprec(_PREC):
        if atom.function == "pi":
            return _ball_span(flint.arb.pi(), "pi")
        assert atom.argument is not None
        try:
            lo, hi = _exact_span(atom.argument, spans)
        except Unbounded as exc:  # an unbounded argument: nothing is known of the atom
            raise Unbounded(str(exc)) from None
        f = atom.function
        if f == "pow":
            assert atom.power is not None
            y = atom.power.rational()
            if y is None or atom.power.free_parameters():
                raise ModelError(f"cannot bound {atom.name}: the exponent is not a rational number")
            if lo <= 0:
                raise ModelError(f"{atom.name}: its base ranges down to {float(lo):g} ≤ 0")
            ends = [(_arb(x).log() * _arb(y)).exp() for x in (lo, hi)]
            return _hull(ends, atom.name)
        if f in ("sqrt", "log") and (lo < 0 or (f == "log" and lo == 0)):
            raise ModelError(
                f"{atom.name} is not defined everywhere on the box: its argument ranges "
                f"over [{float(lo):g}, {float(hi):g}]"
            )
        if f in ("sqrt", "exp", "log"):
            fn = {"sqrt": lambda x: x.sqrt(), "exp": lambda x: x.exp(), "log": lambda x: x.log()}
            return _hull([fn[f](_arb(x)) for x in (lo, hi)], atom.name)
        if f == "abs":
            if lo >= 0:
                return lo, hi
            if hi <= 0:
                return -hi, -lo
            return Fraction(0), max(-lo, hi)
        if f == "step":
            return (
                (Fraction(1), Fraction(1))
                if lo >= 0
                else ((Fraction(0), Fraction(0)) if hi < 0 else (Fraction(0), Fraction(1)))
            )
        if f in ("sin", "cos", "tan"):
            return _trig_span(f, lo, hi, atom.name)
    raise ModelError(f"cannot bound {atom.name} with interval arithmetic")


def _trig_span(f: str, lo: Fraction, hi: Fraction, what: str) -> Span:
    """sin, cos, tan over [lo, hi]: the ends' balls, and ±1 where an extremum may lie inside.

    An extremum of sin is at π/2 + kπ, of cos at kπ; one is counted inside unless arb
    proves it outside (so undecided means included: rigorous). tan is monotone between
    its poles π/2 + kπ; a pole that may lie in [lo, hi] makes it unbounded.
    """
    import flint

    ends = [_arb(lo), _arb(hi)]
    pi = flint.arb.pi()
    shift = pi / 2 if f in ("sin", "tan") else flint.arb(0)
    # integers k with lo ≤ shift + kπ ≤ hi: k from ceil((lo − shift)/π) to floor((hi − shift)/π)
    k_lo, k_hi = (ends[0] - shift) / pi, (ends[1] - shift) / pi
    first = math.floor(float(k_lo.lower()))
    last = math.ceil(float(k_hi.upper()))
    inside = [
        k for k in range(first, last + 1) if not (k < k_lo or k > k_hi)
    ]  # k not proven outside
    if f == "tan":
        if inside:
            raise Unbounded(f"{what}: a pole of tan may lie in the range")
        return _hull([x.tan() for x in ends], what)
    fn = (lambda x: x.sin()) if f == "sin" else (lambda x: x.cos())
    span = _hull([fn(x) for x in ends], what)
    low, high = span
    for k in inside:  # sin(π/2 + kπ) = cos(kπ) = (−1)^k
        value = Fraction(1 if k % 2 == 0 else -1)
        low, high = min(low, value), max(high, value)
    return max(low, Fraction(-1)), min(high, Fraction(1))


def _hull(balls: list[Any], what: str) -> Span:
    spans = [_ball_span(b, what) for b in balls]
    return min(s[0] for s in spans), max(s[1] for s in spans)
