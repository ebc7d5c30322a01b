"""A rigorous entrywise remainder on a model's matrices.

Some models are polynomial approximations of the true plant: the zero-order-hold
discretisation of a continuous LPV plant (A_d(θ) = exp(A(θ) Ts) is not polynomial in θ)
is one. Such a model carries a :class:`ModelRemainder`: for every θ in the box, and every
matrix it names, the true matrix lies in ``model.M(θ) + [−bound, +bound]`` entrywise.

A proof about a model with a remainder must hold for every matrix in that set; a family
that cannot account for the remainder refuses the model (it never ignores it).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from lpvtool.errors import ModelError, UnsupportedDomain

__all__ = ["ModelRemainder", "require_no_remainder"]


@dataclass(frozen=True)
class ModelRemainder:
    """Entrywise bounds |M_true(θ) − M_model(θ)| ≤ ``bounds[M]`` for every θ in the box.

    Parameters
    ----------
    bounds
        Per matrix name (among ``A``, ``B``, ``C``, ``D``, ``Bw``, ``Dw``), a float array of
        the matrix's shape, nonnegative, already rounded up. A matrix not named is exact.
    source
        How the bound was obtained, for reports (``"zoh, Taylor degree 8, arb"``).
    """

    bounds: Mapping[str, np.ndarray]
    source: str
    details: Mapping[str, object] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        for name, bound in self.bounds.items():
            arr = np.asarray(bound, dtype=float)
            if arr.ndim != 2 or not np.all(np.isfinite(arr)) or np.any(arr < 0):
                raise ModelError(
                    f"remainder bound on {name} must be a finite nonnegative matrix, "
                    f"found {bound!r}"
                )

    def bound(self, name: str, shape: tuple[int, int]) -> np.ndarray:
        """The bound on matrix ``name`` (zeros when it is exact)."""
        if name in self.bounds:
            return np.asarray(self.bounds[name], dtype=float)
        return np.zeros(shape)

    @property
    def is_zero(self) -> bool:
        """True when every bound is exactly zero."""
        return all(not np.any(np.asarray(b)) for b in self.bounds.values())

    def as_dict(self) -> dict[str, object]:
        """JSON-ready form: the source, and the largest bound per matrix."""
        return {
            "source": self.source,
            "max_entry": {
                k: float(np.max(v)) if np.size(v) else 0.0 for k, v in self.bounds.items()
            },
            **dict(self.details),
        }


def require_no_remainder(remainder: ModelRemainder | None, *, what: str) -> None:
    """Raise :class:`~lpvtool.errors.UnsupportedDomain` if ``remainder`` is non-zero.

    ``what`` names the part that cannot account for it (``"vertex-gain synthesis"``): its
    proof would be about the polynomial model only, not the plant it approximates.
    """
    if remainder is not None and not remainder.is_zero:
        raise UnsupportedDomain(
            f"{what} cannot account for the model's remainder ({remainder.source}): its "
            "proof would be about the polynomial model only, not the plant it approximates, "
            "so it refuses the model"
        )
