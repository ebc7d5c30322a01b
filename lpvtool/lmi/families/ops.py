"""The data an LMI family is built on, and the arithmetics its builders run in.

:class:`LoopData` is the closed-loop data of one term. A builder runs unchanged on
PICOS expressions (:data:`PICOS`, to solve, on scaled data), on float64 arrays
(:data:`NUMPY`, to verify on the original data) and on interval or ball data (the ops of
:mod:`lpvtool.lmi.verify` and :mod:`lpvtool.lmi.pdlf.coefficients`), so that what is
verified is exactly what was solved. The batched evaluations (interval enclosures, the
grid, the conic coefficients) give their own :class:`Arith` to a family's ``tail``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple, Protocol

import numpy as np

__all__ = ["NUMPY", "PICOS", "Arith", "LoopData", "Magnitude", "MagnitudeArith", "Ops"]


@dataclass(frozen=True)
class LoopData:
    """Closed-loop data of one term G_ij: A = A_i − B_i K_j, C = C_i − D_i K_j."""

    A: np.ndarray
    Bw: np.ndarray
    C: np.ndarray
    Dw: np.ndarray

    #: The field names, in order.
    FIELDS: ClassVar[tuple[str, ...]] = ("A", "Bw", "C", "Dw")

    def transformed(self, T: np.ndarray, time_scale: float) -> LoopData:
        """Data after x = T x̃ and τ = c t: (T⁻¹AT/c, T⁻¹B_w/c, C T, D_w)."""
        Tinv = np.linalg.inv(T)
        return LoopData(
            Tinv @ self.A @ T / time_scale, Tinv @ self.Bw / time_scale, self.C @ T, self.Dw
        )


class Ops:
    """Linear-algebra primitives shared by numpy and PICOS builders."""

    def __init__(
        self,
        const: Callable[[Any], Any],
        mm: Callable[[Any, Any], Any],
        block: Callable[[Any], Any],
    ) -> None:
        self.const = const
        self.mm = mm
        self.block = block


class Arith(Protocol):
    """A batched arithmetic in which a family builds its matrix (``Family.batched``).

    Each caller (interval enclosures, the float grid, the conic coefficients, the
    Bernstein coefficients) keeps its own rounding order in these operations.  The first
    four complete a matrix from its core (``Family.tail``); the Q-form callers also give
    the core's ingredients (``Family.core``): the data, its products with the decision
    matrix Q, and Q itself.  The P-form callers (Bernstein coefficients, PDLF grid)
    compute their core themselves and only need the first four.
    """

    def T(self, x: Any) -> Any:
        """The transpose over the last two axes."""
        ...

    def block(self, rows: list[list[Any]]) -> Any:
        """The block matrix of ``rows``."""
        ...

    def weighted(self, X11: Any, Pi: Any) -> Any:
        """X11 plus the constant block Π, counted once per pair of the LMI."""
        ...

    def eye_block(self, size: int, weight: Any) -> Any:
        """−weight·I of order ``size``, counted once per pair (``weight`` None: −I)."""
        ...

    def data(self, name: str) -> Any:
        """The (summed) data field ``name`` of :class:`LoopData` (``"Bw"``, ``"Dw"``, …)."""
        ...

    def product(self, name: str) -> Any:
        """The data field ``name`` times Q (``"A"``: A Q, ``"C"``: C Q)."""
        ...

    def sym(self, X: Any) -> Any:
        """X + Xᵀ."""
        ...

    def decision(self, weight: float) -> Any:
        """weight·Q, counted once per pair (the Q-blocks of a discrete-time form)."""
        ...

    def zeros(self, rows: int, cols: int) -> Any:
        """A zero block."""
        ...


def _picos_constant(x: Any) -> Any:
    import picos  # imported on first use: the default solve path never needs PICOS

    return picos.Constant(x)


def _picos_block(rows: Any) -> Any:
    import picos

    return picos.block(rows)


NUMPY = Ops(lambda x: np.asarray(x, dtype=float), lambda a, b: a @ b, np.block)
PICOS = Ops(_picos_constant, lambda a, b: a * b, _picos_block)


class Magnitude(NamedTuple):
    """A batch of float matrices and their entrywise magnitudes (for a rounding bound)."""

    value: np.ndarray
    magnitude: np.ndarray

    @property
    def shape(self) -> tuple[int, ...]:
        """The shape of the matrices."""
        return self.value.shape


class MagnitudeArith:
    """The :class:`Arith` of the grids: float LMIs with the magnitudes of their terms.

    ``eye(size, weight)`` gives the w and z blocks, each grid in its own rounding order.
    """

    def __init__(self, eye: Callable[[int, Any], Magnitude]) -> None:
        self._eye = eye

    def T(self, x: Magnitude) -> Magnitude:  # noqa: N802 - numpy's name
        """The transpose over the last two axes, of both parts."""
        return Magnitude(np.swapaxes(x.value, -1, -2), np.swapaxes(x.magnitude, -1, -2))

    def block(self, rows: list[list[Magnitude]]) -> Magnitude:
        """The block matrices of values and of magnitudes."""
        return Magnitude(
            np.block([[b.value for b in r] for r in rows]),
            np.block([[b.magnitude for b in r] for r in rows]),
        )

    def weighted(self, X11: Magnitude, Pi: np.ndarray) -> Magnitude:
        """X11 + Π, with magnitude M11 + |Π|."""
        return Magnitude(X11.value + Pi, X11.magnitude + np.abs(Pi))

    def eye_block(self, size: int, weight: Any) -> Magnitude:
        """−weight·I (−I for None) and its magnitude, in the grid's own rounding."""
        return self._eye(size, weight)

    def sym(self, X: Magnitude) -> Magnitude:
        """X + Xᵀ, with magnitude |X| + |X|ᵀ."""
        return Magnitude(
            X.value + np.swapaxes(X.value, -1, -2), X.magnitude + np.swapaxes(X.magnitude, -1, -2)
        )
