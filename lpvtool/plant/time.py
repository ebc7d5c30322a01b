"""The time domain of a plant: continuous, or discrete with a sample time.

Every type that assumes a time domain carries one (the model, the LMI families, the
frozen H∞ norm, simulation and design), as python-control's ``dt`` does on one system
class. Only the continuous domain is implemented today; a part that cannot handle the
domain it is given raises :class:`~lpvtool.errors.UnsupportedDomain` with its own name
(:func:`require_domain`), so a discrete plant never reaches a continuous-time proof.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from lpvtool.errors import ModelError, UnsupportedDomain

__all__ = ["CONTINUOUS", "DomainKind", "TimeDomain", "discrete", "require_domain"]

DomainKind = Literal["continuous", "discrete"]


@dataclass(frozen=True)
class TimeDomain:
    """Continuous time (ẋ = A x + B u), or discrete time x[k+1] = A x[k] + B u[k].

    Parameters
    ----------
    kind
        ``"continuous"`` or ``"discrete"``.
    sample_time
        Ts in seconds for a discrete domain (finite and > 0); None for continuous.
    """

    kind: DomainKind = "continuous"
    sample_time: float | None = None

    def __post_init__(self) -> None:
        if self.kind == "continuous":
            if self.sample_time is not None:
                raise ModelError("a continuous-time domain has no sample time")
        elif self.kind == "discrete":
            Ts = self.sample_time
            if Ts is None or not math.isfinite(Ts) or Ts <= 0:
                raise ModelError(f"a discrete-time domain needs a sample time Ts > 0, not {Ts!r}")
        else:
            raise ModelError(f"unknown time domain {self.kind!r}")

    @property
    def is_continuous(self) -> bool:
        """True for continuous time."""
        return self.kind == "continuous"

    def describe(self) -> str:
        """``continuous`` or ``discrete (Ts = 0.001 s)``, for messages and reports."""
        if self.is_continuous:
            return "continuous"
        return f"discrete (Ts = {self.sample_time:g} s)"


#: The continuous-time domain, the default of every plant.
CONTINUOUS = TimeDomain()


def discrete(sample_time: float) -> TimeDomain:
    """The discrete-time domain with sample time ``sample_time`` seconds."""
    return TimeDomain("discrete", float(sample_time))


def require_domain(domain: TimeDomain, *, supported: tuple[DomainKind, ...], what: str) -> None:
    """Raise :class:`UnsupportedDomain` unless ``domain`` is one that ``what`` handles.

    Parameters
    ----------
    domain
        The plant's time domain.
    supported
        The kinds that the caller implements.
    what
        The caller, as the message names it (``"the frozen H∞ norm"``).
    """
    if domain.kind not in supported:
        kinds = " and ".join(supported)
        raise UnsupportedDomain(
            f"{what} handles {kinds}-time plants; this plant is {domain.describe()}"
        )
