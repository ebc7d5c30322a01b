"""The spec's plant matrices read a second time, exactly, on python-flint.

The loader reads constants and matrices into sympy first (its located errors are
raised there); this module then builds the same entries as
:class:`lpvtool.numerics.exact.Exact` values for the model layer:

* an entry (or constant) that is a rational number is taken from the value already
  read, exactly (so YAML's own numbers, ``010`` or ``1:30``, keep YAML's value);
* any other entry is read from its text by :func:`lpvtool.spec.exact_expr.parse_exact`,
  with the constants read the same way, in order.

When an entry cannot be read exactly (a construct the exact layer does not hold
yet), there are no exact matrices: None, and the model keeps the sympy reading.
So it is too when an entry has a factor that sympy might fold where the exact layer
keeps an opaque atom: an atom of θ (``exp(θ)*exp(-θ)`` is 1 to sympy), or an atom
met twice in one term (``sqrt(2)**2``, ``abs(x)*abs(x)``). Only θ-free atoms that
occur at most once per term (``pi*θ``, ``sqrt(2)*θ``) are read exactly.
"""

from __future__ import annotations

from collections.abc import Mapping
from fractions import Fraction
from typing import TYPE_CHECKING, Any

from lpvtool.spec.exact_expr import ExactNames, parse_exact
from lpvtool.spec.expr import ExpressionError
from lpvtool.spec.types import MATRIX_NAMES

if TYPE_CHECKING:
    from lpvtool.numerics.exact import Exact

__all__ = ["check_atoms", "exact_matrices"]


def _rational(value: Any) -> Fraction | None:
    if getattr(value, "is_Rational", False):
        return Fraction(int(value.p), int(value.q))
    return None


def exact_matrices(
    parameters: tuple[str, ...],
    constants: Mapping[str, Any],
    constant_texts: Mapping[str, str],
    matrices: Mapping[str, Any],
    entry_texts: Mapping[str, tuple[tuple[str, ...], ...]],
) -> dict[str, tuple[Exact, ...]] | None:
    """Each matrix's entries (row-major) as exact values, or None (see the module note).

    ``constants`` and ``matrices`` are the loader's sympy readings, ``constant_texts``
    and ``entry_texts`` the texts as written (an absent matrix was a default).
    """
    try:
        return _read(parameters, constants, constant_texts, matrices, entry_texts)
    except (ExpressionError, NotImplementedError, ArithmeticError, ValueError, RecursionError):
        return None  # the loader's sympy reading already accepted the text: fall back to it


def _read(
    parameters: tuple[str, ...],
    constants: Mapping[str, Any],
    constant_texts: Mapping[str, str],
    matrices: Mapping[str, Any],
    entry_texts: Mapping[str, tuple[tuple[str, ...], ...]],
) -> dict[str, tuple[Exact, ...]]:
    names = ExactNames(parameters)
    only_constants = ExactNames(parameters)
    only_constants.table.clear()
    for key, value in constants.items():
        q = _rational(value)
        if q is not None:
            exact = names.number(q)
        elif key in constant_texts:
            exact = parse_exact(constant_texts[key], only_constants)
        else:
            raise NotImplementedError(f"constant {key} has no text")
        names.table[key] = only_constants.table[key] = exact
    out: dict[str, tuple[Exact, ...]] = {}
    for key in MATRIX_NAMES:
        mat = matrices[key]
        rows, cols = mat.shape
        texts = entry_texts.get(key)
        entries = []
        for i in range(rows):
            for j in range(cols):
                q = _rational(mat[i, j])
                if q is not None:
                    entries.append(names.number(q))
                elif texts is not None:
                    entries.append(parse_exact(texts[i][j], names))
                else:  # a default taken from another matrix (Bw = B, Dw = D)
                    source = "B" if key == "Bw" else "D"
                    entries.append(out[source][i * cols + j])
        for e in entries:
            check_atoms(e)
        out[key] = tuple(entries)
    return out


def check_atoms(entry: Exact) -> None:
    """Refuse what sympy might fold and the exact layer would not (see the module note)."""
    if entry.theta_atoms():
        raise NotImplementedError(f"{entry} has a factor of θ that is not rational")
    q = len(entry.parameters)
    for part in (entry.num, entry.den):
        for monom in part.monoms():
            if sum(monom[q:]) > 1:
                raise NotImplementedError(f"{entry} has a product of non-rational factors")
