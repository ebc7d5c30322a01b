"""Frozen data of a parsed plant spec (the output of :func:`lpvtool.spec.load_spec`).

Everything here is already validated: matrices have consistent shapes, numbers
are finite, bounds satisfy min < max. Symbolic entries are sympy expressions in
the parameter symbols only (constants are substituted as exact rationals).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

if TYPE_CHECKING:  # annotations only: a spec's errors are found before these are imported
    import numpy as np
    import sympy

    from lpvtool.numerics.exact import Exact
    from lpvtool.spec.scenarios import Scenario

__all__ = [
    "CONDITION_REQUESTS",
    "DEFAULT_MAX_REMAINDER",
    "DISCRETIZE_MAX_CELLS",
    "DISCRETIZE_MAX_DEGREE",
    "MATRIX_NAMES",
    "AnalysisSpec",
    "ConditionRequest",
    "DesignSpec",
    "DiscretizeSpec",
    "Parameter",
    "RegionSpec",
    "Spec",
    "SpecOutline",
    "SynthesisSpec",
]

#: The plant matrices of a spec, in report order.
MATRIX_NAMES: tuple[str, ...] = ("A", "B", "C", "D", "Bw", "Dw")

#: The LMI conditions a check may ask for (lpvtool.lmi.relaxations.conditions): ``auto`` is vertex
#: where exact, else the Bernstein relaxation.
ConditionRequest = Literal["auto", "vertex", "pairwise", "all_pairs", "bernstein"]
CONDITION_REQUESTS: tuple[ConditionRequest, ...] = (
    "auto",
    "vertex",
    "pairwise",
    "all_pairs",
    "bernstein",
)


@dataclass(frozen=True)
class Parameter:
    """A scheduling parameter θ_j with its box bounds ``lower < upper``.

    ``rate`` is (lo, hi) with lo ≤ dθ_j/dt ≤ hi (units of θ_j per second), or None:
    arbitrarily fast; on a discrete-time plant (:attr:`Spec.sample_time`) it bounds the step,
    lo ≤ θ_j[k+1] − θ_j[k] ≤ hi (units of θ_j per sample).  ``lower`` and ``upper`` are
    the declared bounds rounded outward to floats, so the box that certificates cover
    contains the declared one;
    ``declared`` is the float interval inside the declared bounds (rounded inward; the
    same as (lower, upper) when they are binary floats), where a refutation's witness
    must lie.  None: (lower, upper) are the declared bounds.
    """

    name: str
    lower: float
    upper: float
    rate: tuple[float, float] | None = None
    declared: tuple[float, float] | None = None

    @property
    def symbol(self) -> sympy.Symbol:
        """The parameter's sympy symbol, ``Symbol(name, real=True)`` (imports sympy)."""
        import sympy

        return sympy.Symbol(self.name, real=True)


@dataclass(frozen=True)
class RegionSpec:
    """``design.region``: Re λ < −decay, damping ratio > damping, |λ| < max_speed."""

    decay: float | None = None
    damping: float | None = None
    max_speed: float | None = None
    #: discrete plants only: the disk |z − center| < max_speed
    center: float | None = None


@dataclass(frozen=True)
class SynthesisSpec:
    """``method: synthesis``: what to optimise, and the optional γ, gain bound and region."""

    objective: Literal["l2_gain", "lq_cost", "decay", "feasible", "actuator_region"] = "l2_gain"
    gamma: float | None = None
    max_gain: float | None = None
    region: RegionSpec = field(default_factory=RegionSpec)
    #: lq_cost only: the initial state of the bound J ≤ x0ᵀ Q⁻¹ x0 (None: tr Q⁻¹).
    x0: tuple[float, ...] | None = None
    #: actuator_region only: "scenarios" (their x0s), or a box (lower, upper) of states.
    initial_states: str | tuple[tuple[float, ...], tuple[float, ...]] = "scenarios"


@dataclass(frozen=True)
class DesignSpec:
    """How the vertex gains K_i are obtained.

    ``Q`` (n×n) and ``R`` (m×m) are set for ``lqr``; ``poles`` (n values) for
    ``place``; ``gains`` (2^q matrices m×n, in vertex order) for ``gains``;
    ``synthesis`` (and ``R``, the input weight of ``lq_cost``) for ``synthesis``;
    nothing for ``none`` (K_i = 0: the spec's A(θ) is the closed loop analysed).
    """

    method: Literal["lqr", "place", "gains", "synthesis", "none"]
    Q: np.ndarray | None = None
    R: np.ndarray | None = None
    poles: tuple[complex, ...] | None = None
    gains: tuple[np.ndarray, ...] | None = None
    synthesis: SynthesisSpec | None = None


@dataclass(frozen=True)
class AnalysisSpec:
    """What the LMI tests use: γ to test (None: only γ_min), the LQ weight Π, the conditions.

    ``elevate`` is the Bernstein degree elevation: one integer for every parameter, or a
    mapping from parameter (or scheduling variable) names to integers, absent ones 0.
    """

    gamma: float | None = None
    Pi: np.ndarray | None = None  # n×n, symmetric positive definite; None means identity
    conditions: ConditionRequest = "auto"
    elevate: int | Mapping[str, int] = 0
    #: Where refinement stops (proven / floor ≤ 1 + tolerance); None: the default.
    tolerance: float | None = None


#: The largest zoh interpolation degree per parameter (the Bernstein LMIs grow as Π(d_k+1)).
DISCRETIZE_MAX_DEGREE = 8
#: The largest number of zoh cells.
DISCRETIZE_MAX_CELLS = 256
#: The default ``discretize.cells``: at most this many cells, bisected where the remainder is
#: largest, along parameters of A only (an A free of θ stays one cell). Degree 2 with 16 cells
#: certifies the buck at Ts = 1e-5 s and 5e-5 s within 5× the continuous check's CPU
#: (benchmarks/bench_discretize.py); one cell fits 1/R on [0.1, 3] to 0.08–0.28 only.
DEFAULT_CELLS = 16
#: The default ``discretize.max_remainder`` (largest remainder entry on A_d accepted).
DEFAULT_MAX_REMAINDER = 1e-3


@dataclass(frozen=True)
class DiscretizeSpec:
    """``discretize:``: the zero-order-hold discretisation of a continuous plant (issue 20).

    ``sample_time`` is Ts in seconds; ``degree`` the interpolation degree in each parameter
    of A; ``cells`` the number of cells of the subdivision; ``max_remainder`` the largest
    entry of the remainder on A_d that a spec accepts (larger: a located error, exit 2).
    """

    sample_time: float
    method: Literal["zoh"] = "zoh"
    degree: int = 2
    cells: int = DEFAULT_CELLS
    max_remainder: float = DEFAULT_MAX_REMAINDER


@dataclass(frozen=True)
class SpecOutline:
    """What a spec says about the size of its job, read before any expression is parsed.

    The loader hands it to ``load_spec(..., outline=...)`` once the model's keys, shapes
    and entry syntax are checked, and before any value is built (no sympy yet), so that a
    job over the work limits is refused in the time the YAML takes to read
    (:mod:`lpvtool.pipeline.spec_budget`). :meth:`Spec.outline` gives the same of a
    loaded spec. ``entry_texts`` holds the matrices given, their entries as written
    (absent ones take the loader's defaults: C = I, D = 0, Bw = B, Dw = D);
    ``conditions`` and ``elevate`` are ``analysis``'s (defaults: ``auto``, 0).
    """

    file: str
    parameters: tuple[str, ...]
    scheduling: tuple[str, ...]
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    entry_texts: Mapping[str, tuple[tuple[str, ...], ...]]
    conditions: ConditionRequest = "auto"
    elevate: int | Mapping[str, int] = 0


@dataclass(frozen=True)
class Spec:
    """A validated plant spec.

    ``matrices`` maps each name of :data:`MATRIX_NAMES` to an immutable sympy
    matrix, defaults already filled in (C = I, D = 0, Bw = B, Dw = D). When the
    exact layer holds the spec (``exact_matrices``), ``matrices`` and ``constants``
    are built on first access (:mod:`lpvtool.spec.lazy`), so that a command that does
    not use them never imports sympy; :func:`lpvtool.spec.lazy.shape_of` gives a
    matrix's shape without building it.
    ``locations`` maps key paths such as ``model.A[1][0]`` to 1-based
    ``(line, column)`` so that later stages can point back into the file.
    """

    file: str
    name: str
    description: str
    constants: Mapping[str, sympy.Expr]
    parameters: tuple[Parameter, ...]
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    disturbances: tuple[str, ...]
    matrices: Mapping[str, sympy.ImmutableMatrix]
    design: DesignSpec
    analysis: AnalysisSpec
    #: Key path → the expression text as written, for messages that quote it.
    texts: Mapping[str, str] = field(default_factory=dict)
    locations: Mapping[str, tuple[int, int]] = field(default_factory=dict)
    #: Declared scheduling variables (fictitious parameters), name → expression in θ.
    scheduling: Mapping[str, sympy.Expr] = field(default_factory=dict)
    #: The scenarios of ``simulations:``, in file order (see :mod:`lpvtool.spec.scenarios`).
    simulations: tuple[Scenario, ...] = ()
    #: The entry texts of the given matrices as written (``model.A[r][c]``), for messages.
    entry_texts: Mapping[str, tuple[tuple[str, ...], ...]] = field(default_factory=dict)
    #: The top-level ``input_bounds`` (lower, upper), shape (m,) each, ±inf for an open
    #: side; None without the key. The LMI tests do not use them; ``simulate`` warns and
    #: ``export --saturate`` clips u to them.
    input_bounds: tuple[np.ndarray, np.ndarray] | None = None
    #: The top-level ``state_bounds`` (lower, upper), shape (n,) each, ±inf for an open
    #: side; None without the key. Only the report of the region under actuator limits
    #: uses it (its volume relative to this box).
    state_bounds: tuple[np.ndarray, np.ndarray] | None = None
    #: sha256 of the file's bytes as read (:func:`lpvtool.spec.load_spec`); None for a
    #: spec parsed from text.
    sha256: str | None = None
    #: The matrices' entries (row-major) read exactly on python-flint, or None when some
    #: entry is beyond the exact layer (:mod:`lpvtool.spec.exact_read`).
    exact_matrices: Mapping[str, tuple[Exact, ...]] | None = None
    #: The declared scheduling variables read exactly on python-flint (name → value), or
    #: None (no section, or read by sympy) (:mod:`lpvtool.spec.scheduling_exact`).
    exact_scheduling: Mapping[str, Exact] | None = None
    #: ``time``'s sample time Ts in seconds for a discrete-time plant, x[k+1] = A x[k] + B u[k]
    #: (:mod:`lpvtool.spec.time`); None: continuous time. Parameters' rates are then per step.
    sample_time: float | None = None
    #: ``discretize:``: the zoh discretisation to apply to this continuous plant, or None.
    discretize: DiscretizeSpec | None = None

    @property
    def n_states(self) -> int:
        """n, the number of states."""
        return len(self.states)

    @property
    def n_inputs(self) -> int:
        """m, the number of control inputs."""
        return len(self.inputs)

    def outline(self) -> SpecOutline:
        """The :class:`SpecOutline` of this spec (what the loader's ``outline`` hook saw)."""
        return SpecOutline(
            file=self.file,
            parameters=tuple(p.name for p in self.parameters),
            scheduling=tuple(self.scheduling),
            states=self.states,
            inputs=self.inputs,
            entry_texts=self.entry_texts,
            conditions=self.analysis.conditions,
            elevate=self.analysis.elevate,
        )

    def where(self, path: str) -> tuple[int | None, int | None]:
        """(line, column) of a key path, or (None, None)."""
        loc = self.locations.get(path)
        return (loc[0], loc[1]) if loc else (None, None)
