"""The checks ``check`` reports beside its main one, typed: built once, final.

- :class:`AugmentedCheck` — LPV control 3 (eqs. 35–36), the ε-augmented loop certified with
  the same tests; another controller than the main one, never counted in its verdict;
- :class:`SynthesisCheck` — a ``method: synthesis`` design and, beside its certificate, that
  of the spec's LQR design (Q = I, R) under the same tests.

:func:`lpvtool.report.build.check_report` decides their JSON shape.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from lpvtool.analysis.results import CheckResult
from lpvtool.plant.model import LPVModel

if TYPE_CHECKING:  # the design and synthesis modules load with the runs that build these
    from lpvtool.design import VertexGains
    from lpvtool.synth import SynthesisResult

__all__ = ["AugmentedCheck", "SynthesisCheck"]


@dataclass(frozen=True)
class AugmentedCheck:
    """The ε-augmented loop of eq. (35) of one ``tracking3`` scenario, and its check.

    Either the augmented design failed (``failure`` says why; no model, gains or result),
    or ``model``, ``gains`` and ``result`` are all given.

    Attributes
    ----------
    scenario
        The ``tracking3`` scenario whose ε is certified.
    epsilon
        The ε of eq. (35).
    notes
        What the certificate covers, beside the design's own notes.
    model, gains, result
        The augmented model, its vertex gains and their check.
    failure
        The message of the augmented design's error.
    """

    scenario: str
    epsilon: float
    notes: tuple[str, ...] = ()
    model: LPVModel | None = None
    gains: VertexGains | None = None
    result: CheckResult | None = None
    failure: str | None = None

    def __post_init__(self) -> None:
        parts = (self.model, self.gains, self.result)
        if self.failure is None and any(p is None for p in parts):
            raise ValueError("AugmentedCheck: expected a model, gains and result, or a failure")
        if self.failure is not None and (any(p is not None for p in parts) or self.notes):
            raise ValueError(
                "AugmentedCheck: a failed augmented design has no model, gains, result or notes"
            )
        object.__setattr__(self, "notes", tuple(self.notes))


@dataclass(frozen=True)
class SynthesisCheck:
    """A synthesis and the certificate of the spec's LQR design beside its own.

    Either the LQR design failed (``lqr_failure`` says why), or ``lqr_gains`` and
    ``lqr_result`` are both given.
    """

    synthesis: SynthesisResult
    lqr_gains: VertexGains | None = None
    lqr_result: CheckResult | None = None
    lqr_failure: str | None = None

    def __post_init__(self) -> None:
        given = (self.lqr_gains is not None, self.lqr_result is not None)
        if self.lqr_failure is None and given != (True, True):
            raise ValueError("SynthesisCheck: expected the LQR gains and result, or a failure")
        if self.lqr_failure is not None and any(given):
            raise ValueError("SynthesisCheck: a failed LQR design has no gains or result")
