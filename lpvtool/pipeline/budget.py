"""Work limits: the cost of a job, estimated from the model alone, refused before any work.

The work of lpvtool grows exponentially with the number q of scheduling
coordinates: N = 2^q vertices (eq. 8), 3^q LMIs per test for the default Bernstein
relaxation (Π (3 + k) with elevation k; N² for the all-pairs conditions of Remark 2.1.1,
N(N+1)/2 for the pairwise ones, on request), and per_axis^q points
on the validation grid, each with an eigenvalue and an H∞ computation. Nothing of
that is allocated until :func:`check_vertices` and :func:`check_work` have
compared the estimate with :class:`WorkLimits` (and :func:`check_pdlf_work` the
rate-bounded tests' own, :func:`pdlf_lmi_bound`); above a limit, they raise a
:class:`~lpvtool.errors.UsageError` (exit 2) that says how big the job is and how
to raise the limit.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from lpvtool.errors import UsageError

if TYPE_CHECKING:  # the checks of lpvtool.pipeline.spec_budget run before the model is built
    from lpvtool.plant.model import LPVModel

__all__ = [
    "DEFAULT_MAX_GRID_POINTS",
    "DEFAULT_MAX_LMIS",
    "DEFAULT_MAX_MEMORY",
    "WorkEstimate",
    "WorkLimits",
    "check_pdlf_work",
    "check_vertices",
    "check_work",
    "estimate_work",
    "lmi_count",
    "pdlf_lmi_bound",
    "vertex_count_message",
]

#: Default largest number of LMIs in one test (also bounds the vertex count N, since
#: every test imposes at least one LMI per vertex). 1024 LMIs: q = 5 pairwise (528)
#: or rational all-pairs (1024), q = 10 for a vertex test.
DEFAULT_MAX_LMIS = 1024
#: Default largest number of points of the validation grid (per_axis^q).
DEFAULT_MAX_GRID_POINTS = 20_000
#: Default largest memory, in bytes, that the LMI data of one test may take (2 GiB): a
#: lower bound of it is computed from the spec (lpvtool.pipeline.spec_budget).
DEFAULT_MAX_MEMORY = 2 * 2**30

_RATIONAL_MATRICES = ("A", "B", "C", "D")


@dataclass(frozen=True)
class WorkLimits:
    """Upper bounds on the work one command may start (validated on construction).

    Parameters
    ----------
    max_lmis
        Largest number of LMIs in one test, and of vertices N = 2^q. The command line's
        ``--max-lmis`` sets it.
    max_grid_points
        Largest number of points of the validation grid, per_axis^q (``--grid``
        sets per_axis; ``--grid 0`` turns the grid off).
    max_memory
        Largest number of bytes the conic data of one LMI test may take, refused on the
        lower bound :func:`lpvtool.pipeline.spec_budget.lyapunov_assembly_bytes` before the
        model is built. The command line's ``--max-memory`` sets it (in GiB).
    """

    max_lmis: int = DEFAULT_MAX_LMIS
    max_grid_points: int = DEFAULT_MAX_GRID_POINTS
    max_memory: int = DEFAULT_MAX_MEMORY

    def __post_init__(self) -> None:
        for name in ("max_lmis", "max_grid_points", "max_memory"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise UsageError(f"{name} must be a positive integer, got {value!r}")


@dataclass(frozen=True)
class WorkEstimate:
    """How much one ``check`` would do, from the model alone.

    ``n_lmis`` is an upper bound per test for the requested conditions: N when B and D
    are free of θ and no plant matrix is rational (vertex conditions, exact whatever the
    gains), else Π (3 + k) for the Bernstein relaxation, N² for all pairs, N(N+1)/2 for
    pairwise ones. ``grid_points`` counts the points :func:`lpvtool.analysis.grid.theta_points`
    will use. For a ``discretize:`` spec, ``zoh_cells`` is the discretisation's number of
    cells and ``companion`` the estimate of the continuous check run beside it (on the
    plant before sampling): :func:`check_work` holds both to the limits.
    """

    n_coordinates: int
    n_vertices: int
    n_lmis: int
    conditions: str
    grid_points: int
    grid_per_axis: int
    grid_parameters: int
    zoh_cells: int = 0
    companion: WorkEstimate | None = None

    @property
    def checks(self) -> int:
        """How many checks run: 2 with the continuous companion of a discretised spec."""
        return 1 + (self.companion.checks if self.companion is not None else 0)


def vertex_count_message(q: int, what: str, limits: WorkLimits) -> str:
    """The refusal of q coordinates, 2^q vertices, above ``limits.max_lmis``."""
    n = 2**q
    return (
        f"{what} has q = {q} scheduling coordinates, so 2^{q} = {n:,} vertices, and every "
        f"test imposes at least one LMI per vertex: above the limit of {limits.max_lmis:,} "
        f"LMIs. Use fewer parameters, or raise the limit on LMIs to {max(n, 1)} "
        "(WorkLimits.max_lmis) if the machine can take it"
    )


def check_vertices(model: LPVModel, limits: WorkLimits, *, what: str = "the model") -> None:
    """Refuse a model whose 2^q vertices exceed ``limits.max_lmis``, before building them.

    Raises
    ------
    UsageError
        With q, 2^q, the limit and the flag that raises it.
    """
    q = len(model.polytope.names)
    if q >= 63 or 2**q > limits.max_lmis:
        raise UsageError(vertex_count_message(q, what, limits), option="max_lmis")


def estimate_work(
    model: LPVModel,
    *,
    grid: int,
    truth: LPVModel | None = None,
    conditions: str | None = None,
    elevation: Sequence[int] | None = None,
) -> WorkEstimate:
    """Estimate the LMIs per test and the grid points of ``check``, without doing them.

    Parameters
    ----------
    model
        The model the LMIs use (the plant, or its covering).
    grid
        Points per axis of the validation grid (0: none).
    truth
        The true plant when ``model`` is a covering; the grid is over its θ.
    conditions
        None: the vertex-pair conditions (all pairs if rational, else pairwise). Else the
        requested conditions (:data:`lpvtool.spec.types.CONDITION_REQUESTS`):
        ``auto``, ``bernstein`` and ``vertex`` (which falls back to Bernstein where it
        is not a proof) count the Bernstein coefficients Π_k (3 + k_k) ≥ N; ``pairwise``
        and ``all_pairs`` their own pairs.
    elevation
        The Bernstein elevation per coordinate (default 0).
    """
    from lpvtool.analysis.grid import grid_point_count

    q = len(model.polytope.names)
    n = 2**q
    bernstein = 1
    for k in elevation if elevation is not None else (0,) * q:
        bernstein *= 3 + int(k)
    # Classification evaluates d(θ) at the N vertices: cheap once N is within the limits.
    rational = any(model.dependence[name].is_rational for name in _RATIONAL_MATRICES)
    # B and D free of θ (and nothing rational): the vertex conditions apply whatever
    # the gains are (lpvtool.lmi.relaxations.conditions), one LMI per vertex.
    vertex = _vertex_class(model)
    n_lmis, text = lmi_count(n, bernstein, vertex=vertex, rational=rational, conditions=conditions)
    grid_model = truth if truth is not None else model
    q_grid = len(grid_model.polytope.names)
    # Above lpvtool.analysis.grid.GRID_POINT_CAP the grid is a Sobol' sample plus vertices
    # and edges.
    points = grid_point_count(q_grid, grid) if grid > 0 else 0
    return WorkEstimate(q, n, n_lmis, text, points, grid, q_grid)


def lmi_count(
    n_vertices: int, bernstein: int, *, vertex: bool, rational: bool, conditions: str | None
) -> tuple[int, str]:
    """LMIs per test, and how they are counted, for one classification of the plant.

    ``vertex``: B and D free of θ and nothing rational; ``bernstein``: Π_k (3 + k_k).
    """
    n = n_vertices
    if vertex and conditions in (None, "auto", "vertex"):
        return n, "vertex, N"
    if conditions == "all_pairs" or (conditions is None and rational):
        return n * n, "all-pairs, N²"
    if conditions is None or (conditions == "pairwise" and not rational):
        return n * (n + 1) // 2, "pairwise, N(N+1)/2"
    # a pairwise request for a rational plant falls back to Bernstein, too
    return bernstein, "Bernstein, Π (3 + k)"


def check_work(estimate: WorkEstimate, limits: WorkLimits) -> None:
    """Refuse a ``check`` whose estimate exceeds the limits, before any work.

    Raises
    ------
    UsageError
        Saying what is too big, by how much, and how to make it smaller or raise the limit.
    """
    if estimate.companion is not None:  # the continuous check of a discretised spec
        check_work(estimate.companion, limits)
    if estimate.n_lmis > limits.max_lmis:
        raise UsageError(
            f"check would impose up to {estimate.n_lmis:,} LMIs per test "
            f"({estimate.conditions} for N = 2^{estimate.n_coordinates} = "
            f"{estimate.n_vertices:,} vertices), above the limit of {limits.max_lmis:,}: "
            "use fewer parameters, or raise the limit on LMIs to "
            f"{estimate.n_lmis} (WorkLimits.max_lmis) if the machine can take it",
            option="max_lmis",
        )
    if estimate.grid_points > limits.max_grid_points:
        per_axis = max(int(limits.max_grid_points ** (1 / estimate.grid_parameters)), 2)
        while per_axis > 2 and per_axis**estimate.grid_parameters > limits.max_grid_points:
            per_axis -= 1
        tensor = estimate.grid_per_axis**estimate.grid_parameters
        how = (
            f"{estimate.grid_per_axis}^{estimate.grid_parameters} = {tensor:,}"
            if tensor == estimate.grid_points
            else f"{estimate.grid_points:,} (a Sobol' sample of the {estimate.grid_per_axis}^"
            f"{estimate.grid_parameters}-point grid, plus every vertex and edge midpoint)"
        )
        raise UsageError(
            f"the validation grid would have {how} points, above the limit "
            f"of {limits.max_grid_points:,}: use {per_axis} points per axis (or 0 to skip "
            "the grid), or raise WorkLimits.max_grid_points",
            option="grid",
        )


def _vertex_class(model: LPVModel) -> bool:
    """B and D free of θ and nothing rational: the closed loop is multi-affine (degree 1)."""
    rational = any(model.dependence[name].is_rational for name in _RATIONAL_MATRICES)
    return not rational and not any(model.depends_on_theta(m) for m in ("B", "D"))


def pdlf_lmi_bound(model: LPVModel, *, depends: Sequence[int], elevate: int, cells: int) -> int:
    """Most coefficient LMIs of one SDP of a rate-bounded (PDLF) test, from the model alone.

    Per cell, the Bernstein coefficients of the conditions of :mod:`lpvtool.lmi.pdlf.solve`:
    degree d_k + [k ∈ depends] + elevate in each θ_k, with d_k = 1 for a multi-affine
    closed loop (B, D θ-free, nothing rational) and 2 otherwise (the degree of
    :mod:`lpvtool.lmi.relaxations.conditions`), so Π_k (d_k + 1 + [k ∈ depends] + elevate)
    coefficients; times the 2^|depends| vertices of the rate box; times ``cells``.
    """
    top = 1 if _vertex_class(model) else 2
    per_cell = 1
    for k in range(len(model.polytope.names)):
        per_cell *= top + 1 + (1 if k in depends else 0) + int(elevate)
    return per_cell * 2 ** len(depends) * int(cells)


def check_pdlf_work(n_lmis: int, limits: WorkLimits, *, cells: int) -> None:
    """Refuse rate-bounded tests whose first SDP (``n_lmis``, on ``cells`` cells) is too big.

    The adaptive refinement then stops where the next round would exceed the limit
    (:func:`lpvtool.lmi.pdlf.solve.solve_pdlf`, ``max_lmis``).

    Raises
    ------
    UsageError
        In the style of :func:`check_work`, naming the limit and how to raise it.
    """
    if n_lmis > limits.max_lmis:
        raise UsageError(
            f"the rate-bounded tests would impose up to {n_lmis:,} LMIs per test (Bernstein "
            f"coefficients of P(θ)'s conditions at every rate vertex, on {cells:,} "
            f"cell{'s' if cells != 1 else ''}), above the limit of {limits.max_lmis:,}: "
            "use fewer rate-bounded parameters or a common Lyapunov matrix (--lyapunov "
            f"common), or raise the limit on LMIs to {n_lmis} (WorkLimits.max_lmis) if the "
            "machine can take it",
            option="max_lmis",
        )
