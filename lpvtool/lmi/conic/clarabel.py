r"""PICOS interface to the Clarabel interior-point solver.

PICOS 2.6 ships no Clarabel interface. This module adds one through PICOS's
extension point for solvers shipped outside PICOS, the ``ad_hoc_solver``
option::

    solution = problem.solve(ad_hoc_solver=ClarabelSolver)
    solution.info["clarabel_status"]        # what Clarabel said, e.g. "Solved"

or, choosing the solver by name (``"clarabel"`` or any PICOS solver)::

    solution = solve_with(problem, solver="clarabel", primals=None)

Clarabel solves the conic program

.. math::

    \min_x \tfrac12 x^T P x + q^T x
    \quad\text{s.t.}\quad A x + s = b,\; s \in \mathcal K,

here with :math:`P = 0`, and :math:`\mathcal K` a product of zero cones
(equalities), nonnegative orthants (affine inequalities), second-order cones
(norms) and triangular PSD cones (LMIs). A PSD cone of order :math:`n` holds
:math:`\operatorname{svec}(M)`, the upper triangle of the symmetric matrix
:math:`M` stacked column by column, off-diagonal entries scaled by
:math:`\sqrt 2` so that :math:`\langle \operatorname{svec} X,
\operatorname{svec} Y\rangle = \operatorname{tr}(XY)` (:func:`svec`,
:func:`smat`). PICOS hands over every affine expression column-major and fully
vectorised, :math:`\operatorname{vec}(M) \in \mathbb R^{n^2}`;
:func:`svec_operator` maps one to the other.

PICOS 2.6.2 assumes in three places that every solver is registered inside
PICOS. ``Solver._make_solution`` looks the solver's name up in PICOS's
registry (a :exc:`LookupError` for an ad-hoc solver), so
:class:`ClarabelSolver` builds its :class:`picos.Solution` itself;
``Solver.penalty`` reads a ``penalty_<name>`` option that only registered
solvers have, so :meth:`ClarabelSolver.penalty` answers
:meth:`~ClarabelSolver.default_penalty`; and after a solve with Clarabel, a
later ``problem.solve(solver="cvxopt")`` on the same problem fails with a
:exc:`LookupError` while PICOS checks whether to reuse the old strategy.
:func:`solve_with` drops such a strategy first; with ``problem.solve`` use
``del problem.strategy``.

Accuracy: at the default tolerances (gap and feasibility 1e-8) a solution on
the curved boundary of a PSD or second-order cone, e.g. a rank-deficient
optimal matrix, is accurate to about :math:`\sqrt{10^{-8}} = 10^{-4}`, as
with any interior-point solver; the objective value to about 1e-8. Verify
certificates with a margin rather than trusting the last digits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import cvxopt
import numpy as np
import picos
import scipy.sparse
from numpy.typing import NDArray
from picos.constraints import (
    AffineConstraint,
    DummyConstraint,
    LMIConstraint,
    RSOCConstraint,
    SOCConstraint,
)
from picos.expressions import AffineExpression, RealVariable, SymmetricVariable
from picos.modeling.footprint import Specification
from picos.modeling.solution import (
    PS_UNKNOWN,
    SS_UNKNOWN,
    Solution,
)
from picos.solvers.solver import Solver

from lpvtool.errors import UsageError
from lpvtool.lmi.conic.cones import (
    CERTIFICATE_STATUSES,
    CLARABEL_CLAIMS,
    smat,
    svec_rows_of_vec,
)

if TYPE_CHECKING:
    import clarabel

__all__ = [
    "CLARABEL",
    "ClarabelSolver",
    "picos_solver_options",
    "solve_with",
]

CLARABEL = "clarabel"
"""The name under which :func:`picos_solver_options` selects Clarabel."""

# PICOS options that have no meaning for a continuous conic interior-point
# solver; setting them warns (or raises, with strict_options).
_UNSUPPORTED_OPTIONS = (
    "lp_root_method",
    "lp_node_method",
    "treememory",
    "max_fsb_nodes",
    "hotstart",
    "pool_size",
    "pool_abs_gap",
    "pool_rel_gap",
    "markowitz_tol",
)


class _AffineRows:
    """Rows ``G x + h`` of a conic program, G as COO triplets (duplicates add)."""

    __slots__ = ("h", "i", "j", "v")

    def __init__(
        self,
        i: NDArray[np.intp],
        j: NDArray[np.intp],
        v: NDArray[np.float64],
        h: NDArray[np.float64],
    ) -> None:
        self.i, self.j, self.v, self.h = i, j, v, h

    @classmethod
    def empty(cls, size: int, h: NDArray[np.float64] | None = None) -> _AffineRows:
        none_i = np.zeros(0, dtype=np.intp)
        return cls(none_i, none_i, np.zeros(0), np.zeros(size) if h is None else h)

    @property
    def size(self) -> int:
        return int(self.h.size)

    def scaled(self, factor: float) -> _AffineRows:
        return _AffineRows(self.i, self.j, factor * self.v, factor * self.h)

    def plus(self, other: _AffineRows) -> _AffineRows:
        assert self.size == other.size
        return _AffineRows(
            np.concatenate([self.i, other.i]),
            np.concatenate([self.j, other.j]),
            np.concatenate([self.v, other.v]),
            self.h + other.h,
        )

    def svec(self, order: int) -> _AffineRows:
        """Map column-major ``vec(M)`` rows to ``svec(M)`` rows (see svec_operator)."""
        target, weight = svec_rows_of_vec(order)
        assert self.size == order * order
        h: NDArray[np.float64] = np.bincount(
            target, weights=weight * self.h, minlength=order * (order + 1) // 2
        ).astype(np.float64)
        return _AffineRows(target[self.i], self.j, weight[self.i] * self.v, h)

    @staticmethod
    def stack(parts: list[_AffineRows]) -> _AffineRows:
        offsets = np.cumsum([0] + [p.size for p in parts[:-1]])
        return _AffineRows(
            np.concatenate([p.i + o for p, o in zip(parts, offsets, strict=True)]),
            np.concatenate([p.j for p in parts]),
            np.concatenate([p.v for p in parts]),
            np.concatenate([p.h for p in parts]),
        )


# --------------------------------------------------------------------------
# The solver interface.
# --------------------------------------------------------------------------


class ClarabelSolver(Solver):
    """PICOS solver interface to Clarabel.

    Pass the class (not an instance) to PICOS::

        problem.solve(ad_hoc_solver=ClarabelSolver)

    Supported: real scalar, vector and matrix variables
    (:class:`picos.RealVariable`, including bounds) and symmetric matrix
    variables (:class:`picos.SymmetricVariable`); a linear objective, or none,
    minimised or maximised; affine equalities and inequalities; real LMIs
    written with ``>>`` or ``<<``; second-order and rotated second-order cone
    constraints (norms, and what PICOS reformulates into them, e.g. convex
    quadratic objectives).

    PICOS options used: ``verbosity`` (≥ 1 → ``verbose``), ``max_iterations``
    (→ ``max_iter``), ``timelimit`` (→ ``time_limit``), ``abs_ipm_opt_tol``
    (→ ``tol_gap_abs``), ``rel_ipm_opt_tol`` (→ ``tol_gap_rel``) and the four
    ``*_fsb_tol`` feasibility tolerances, whose smallest set value becomes
    Clarabel's single ``tol_feas``. Options meaningless here (simplex method,
    solution pools, ...) warn, or raise with ``strict_options=True``.
    Clarabel settings without a PICOS counterpart go through
    :meth:`with_settings`.

    The :class:`picos.Solution` returned by ``problem.solve`` carries in
    ``info``: ``"clarabel_status"`` (Clarabel's status name, e.g.
    ``"AlmostSolved"``), ``"clarabel_iterations"``,
    ``"clarabel_solve_time"`` (seconds, as timed by Clarabel) and
    ``"clarabel_solution"`` (the raw ``clarabel.DefaultSolution``, whose
    ``x`` and ``z`` hold the infeasibility certificate when there is one).
    See :data:`~lpvtool.lmi.conic.cones.CLARABEL_CLAIMS` for how statuses map to PICOS claims.
    LMI duals are symmetric matrices, affine duals have the constraint's
    shape, both in PICOS's sign convention.
    """

    SUPPORTED = Specification(
        objectives=[AffineExpression],
        variables=[RealVariable, SymmetricVariable],
        constraints=[
            DummyConstraint,
            AffineConstraint,
            SOCConstraint,
            RSOCConstraint,
            LMIConstraint,
        ],
    )

    _settings_overrides: Mapping[str, Any] = MappingProxyType({})
    """Clarabel settings applied after the PICOS options (see with_settings)."""

    # ---------------------------------------------------------------- class API

    @classmethod
    def supports(cls, footprint: Any, explain: bool = False) -> Any:
        """Whether PICOS may hand a problem of this footprint to Clarabel.

        Parameters
        ----------
        footprint
            A :class:`picos.modeling.footprint.Footprint`.
        explain
            Also return one reason for a refusal (:obj:`None` if supported).

        Returns
        -------
        bool or tuple of (bool, str or None)
            As :meth:`picos.solvers.solver.Solver.supports`.
        """
        result = Solver.supports(footprint, explain)
        if not result or (explain and not result[0]):
            return result
        if footprint not in cls.SUPPORTED:
            if explain:
                return False, cls.SUPPORTED.mismatch_reason(footprint)
            return False
        return (True, None) if explain else True

    @classmethod
    def default_penalty(cls) -> float:
        """Penalty on PICOS's scale: 1.0, a stable free solver like CVXOPT."""
        return 1.0

    @classmethod
    def penalty(cls, options: Any) -> float:
        """Penalty for strategy search; PICOS has no ``penalty_clarabel`` option.

        Parameters
        ----------
        options
            The problem's :class:`picos.Options`.

        Returns
        -------
        float
            :meth:`default_penalty`.
        """
        return cls.default_penalty()

    @classmethod
    def test_availability(cls) -> None:
        """Import :mod:`clarabel`; raise :exc:`ImportError` if it is missing."""
        import clarabel  # noqa: F401

    @classmethod
    def names(cls) -> tuple[str, str, str, None]:
        """Return ``(internal, short, long, interface)`` names."""
        return "clarabel", "Clarabel", "Clarabel Interior Point Solver", None

    @classmethod
    def is_free(cls) -> bool:
        """Clarabel is free software (Apache 2.0)."""
        return True

    @classmethod
    def with_settings(cls, **settings: Any) -> type[ClarabelSolver]:
        """Return a subclass that also applies the given Clarabel settings.

        The settings are applied after those derived from PICOS options, so
        they take precedence::

            solver = ClarabelSolver.with_settings(max_iter=500,
                                                  presolve_enable=False)
            problem.solve(ad_hoc_solver=solver)

        Parameters
        ----------
        **settings
            Fields of ``clarabel.DefaultSettings``, e.g. ``tol_infeas_abs``,
            ``direct_solve_method``, ``chordal_decomposition_enable``.

        Returns
        -------
        type
            A subclass of :class:`ClarabelSolver`.

        Raises
        ------
        lpvtool.errors.UsageError
            If a name is not a Clarabel setting or a value is refused.
        """
        import clarabel

        probe = clarabel.DefaultSettings()
        known = sorted(a for a in dir(probe) if not a.startswith("_") and a != "default")
        for key, value in settings.items():
            if key not in known:
                raise UsageError(
                    f"'{key}' is not a Clarabel setting; expected one of: {', '.join(known)}."
                )
            try:
                setattr(probe, key, value)
            except (TypeError, ValueError) as error:
                raise UsageError(f"Clarabel refuses {key} = {value!r}: {error}.") from error
        merged = MappingProxyType({**cls._settings_overrides, **settings})
        namespace = {
            "_settings_overrides": merged,
            "__module__": cls.__module__,
            "__qualname__": cls.__qualname__,
            "__doc__": cls.__doc__,
        }
        return type(cls.__name__, (cls,), namespace)

    # ------------------------------------------------------------- instance API

    def __init__(self, problem: Any) -> None:
        super().__init__(problem)
        self.int: dict[str, Any] | None = None
        self._num_vars = 0
        self._var_offsets: dict[Any, int] = {}
        self._con_rows: dict[Any, slice] = {}
        self._objective_constant = 0.0
        self._objective_sign = 1.0

    def reset_problem(self) -> None:
        """Forget the imported problem (implements the PICOS API)."""
        self.int = None
        self._num_vars = 0
        self._var_offsets.clear()
        self._con_rows.clear()
        self._objective_constant = 0.0
        self._objective_sign = 1.0

    def _update_problem(self) -> None:
        # Clarabel's data updates cannot change the sparsity pattern or the
        # cones; re-importing is cheap next to an SDP solve.
        raise NotImplementedError

    def _import_problem(self) -> None:
        offset = 0
        for variable in self.ext.variables.values():
            self._var_offsets[variable] = offset
            offset += variable.dim
        self._num_vars = n = offset

        # Every constraint becomes s = G x + h ∈ K, i.e. A = -G and b = h.
        blocks: list[_AffineRows] = []
        cones: list[Any] = []
        row = 0
        bounds = [v.bound_constraint for v in self.ext.variables.values()]
        for constraint in [*self.ext.constraints.values(), *filter(None, bounds)]:
            conic = self._conic_form(constraint)
            if conic is None:
                continue
            slack, cone = conic
            blocks.append(slack)
            cones.append(cone)
            self._con_rows[constraint] = slice(row, row + slack.size)
            row += slack.size

        direction, objective = self.ext.no
        self._objective_sign = -1.0 if direction == "max" else 1.0
        c = self._affine_rows(objective)
        self._objective_constant = float(c.h[0])
        q = np.zeros(n)
        np.add.at(q, c.j, self._objective_sign * c.v)

        g = _AffineRows.stack(blocks) if blocks else _AffineRows.empty(0)
        self.int = {
            "P": scipy.sparse.csc_matrix((n, n)),
            "q": q,
            "A": scipy.sparse.csc_matrix((-g.v, (g.i, g.j)), shape=(row, n)),
            "b": g.h,
            "cones": cones,
        }

    def _affine_rows(self, expression: Any) -> _AffineRows:
        """``G x + h = vec(expression)``, column-major, as triplets.

        Reads PICOS's coefficient dictionary directly (what
        ``AffineExpression.sparse_matrix_form`` does, without building one
        sparse matrix per expression).
        """
        parts_i, parts_j, parts_v = [], [], []
        for mutable, coef in expression._sparse_linear_coefs.items():
            if mutable not in self._var_offsets:
                raise AssertionError(
                    f"{mutable.name} appears in a constraint but is not a "
                    "variable of the problem PICOS handed to Clarabel."
                )
            parts_i.append(np.asarray(coef.I, dtype=np.intp).ravel())
            parts_j.append(np.asarray(coef.J, dtype=np.intp).ravel() + self._var_offsets[mutable])
            parts_v.append(np.asarray(coef.V, dtype=np.float64).ravel())
        h = np.asarray(cvxopt.matrix(expression._constant_coef), dtype=np.float64).ravel()
        if not parts_i:
            return _AffineRows.empty(h.size, h)
        return _AffineRows(
            np.concatenate(parts_i), np.concatenate(parts_j), np.concatenate(parts_v), h
        )

    def _conic_form(self, constraint: Any) -> tuple[_AffineRows, Any] | None:
        """Return a constraint's slack ``s = G x + h`` and the cone it lies in."""
        import clarabel

        if isinstance(constraint, DummyConstraint):
            return None
        if isinstance(constraint, AffineConstraint):
            # le0 ≤ 0 (or = 0), so s = -le0.
            slack = self._affine_rows(constraint.le0).scaled(-1.0)
            if constraint.is_equality():
                return slack, clarabel.ZeroConeT(slack.size)
            return slack, clarabel.NonnegativeConeT(slack.size)
        if isinstance(constraint, SOCConstraint):
            # ‖ne‖ ≤ ub: s = (ub, ne) ∈ Q.
            slack = _AffineRows.stack(
                [self._affine_rows(constraint.ub), self._affine_rows(constraint.ne)]
            )
            return slack, clarabel.SecondOrderConeT(slack.size)
        if isinstance(constraint, RSOCConstraint):
            # ‖ne‖² ≤ ub1 ub2: s = (ub1 + ub2, 2 ne, ub1 - ub2) ∈ Q.
            ub1 = self._affine_rows(constraint.ub1)
            ub2 = self._affine_rows(constraint.ub2)
            ne = self._affine_rows(constraint.ne)
            slack = _AffineRows.stack([ub1.plus(ub2), ne.scaled(2.0), ub1.plus(ub2.scaled(-1.0))])
            return slack, clarabel.SecondOrderConeT(slack.size)
        if isinstance(constraint, LMIConstraint):
            # psd = mat(G x + h) ⪰ 0: s = svec(psd) = S (G x + h).
            order = constraint.size[0]
            slack = self._affine_rows(constraint.psd).svec(order)
            return slack, clarabel.PSDTriangleConeT(order)
        raise AssertionError(
            f"PICOS gave Clarabel an unsupported {type(constraint).__name__}; "
            "ClarabelSolver.supports should have refused it."
        )

    def _settings(self) -> clarabel.DefaultSettings:
        """Translate PICOS options into Clarabel settings."""
        import clarabel

        options = self.ext.options
        settings = clarabel.DefaultSettings()
        settings.verbose = self.verbosity() >= 1

        feasibility = [
            tol
            for tol in (
                options.abs_prim_fsb_tol,
                options.rel_prim_fsb_tol,
                options.abs_dual_fsb_tol,
                options.rel_dual_fsb_tol,
            )
            if tol is not None
        ]
        if feasibility:
            settings.tol_feas = float(min(feasibility))
        if options.abs_ipm_opt_tol is not None:
            settings.tol_gap_abs = float(options.abs_ipm_opt_tol)
        if options.rel_ipm_opt_tol is not None:
            settings.tol_gap_rel = float(options.rel_ipm_opt_tol)
        if options.max_iterations is not None:
            settings.max_iter = int(options.max_iterations)
        if options.timelimit is not None:
            settings.time_limit = float(options.timelimit)

        self._handle_unsupported_options(*_UNSUPPORTED_OPTIONS)

        for key, value in self._settings_overrides.items():
            setattr(settings, key, value)
        return settings

    def _solve(self) -> Solution:
        import clarabel

        p = self.int
        assert p is not None, "_solve runs after _import_problem."
        settings = self._settings()
        with self._header(), self._stopwatch():
            solver = clarabel.DefaultSolver(p["P"], p["q"], p["A"], p["b"], p["cones"], settings)
            result = solver.solve()

        status = str(result.status)
        primal_status, dual_status, problem_status = CLARABEL_CLAIMS.get(
            status, (SS_UNKNOWN, SS_UNKNOWN, PS_UNKNOWN)
        )
        x = np.asarray(result.x, dtype=np.float64)
        z = np.asarray(result.z, dtype=np.float64)
        meaningful = status not in CERTIFICATE_STATUSES

        primals: dict[Any, list[float]] = {}
        if self.ext.options.primals is not False and meaningful and np.all(np.isfinite(x)):
            for variable, offset in self._var_offsets.items():
                primals[variable] = x[offset : offset + variable.dim].tolist()

        duals: dict[Any, Any] = {}
        if self.ext.options.duals is not False and meaningful and np.all(np.isfinite(z)):
            duals = self._duals(z)

        value: float | None = None
        if meaningful and math.isfinite(result.obj_val):
            value = self._objective_sign * float(result.obj_val) + self._objective_constant

        info = {
            "clarabel_status": status,
            "clarabel_iterations": int(result.iterations),
            "clarabel_solve_time": float(result.solve_time),
            "clarabel_solution": result,
        }
        # Built directly: Solver._make_solution looks the solver up in PICOS's
        # registry, which ad-hoc solvers are not part of.
        return Solution(
            primals=primals,
            duals=duals,
            problem=self.ext,
            solver=self.name,
            primalStatus=primal_status,
            dualStatus=dual_status,
            problemStatus=problem_status,
            searchTime=float(self.timer),
            info=info,
            vectorizedPrimals=True,
            reportedValue=value,
        )

    def _duals(self, z: NDArray[np.float64]) -> dict[Any, Any]:
        """Read PICOS duals of the problem's own constraints from Clarabel's z.

        Clarabel's dual is ``max -b'z`` s.t. ``A'z + q = 0``, ``z ∈ K*``; for
        an LMI the dual matrix is ``smat(z)``, the multiplier of ``⟨Z, M(x)⟩``.
        Equality multipliers change sign to PICOS's (CVXOPT's) convention.
        """
        duals: dict[Any, Any] = {}
        for constraint in self.ext.constraints.values():
            if isinstance(constraint, DummyConstraint):
                duals[constraint] = cvxopt.spmatrix([], [], [], constraint.size)
                continue
            part = z[self._con_rows[constraint]]
            if isinstance(constraint, LMIConstraint):
                duals[constraint] = cvxopt.matrix(smat(part))
            elif isinstance(constraint, SOCConstraint):
                duals[constraint] = cvxopt.matrix(part.tolist())
            elif isinstance(constraint, RSOCConstraint):
                # Multipliers of ub1, ub2 and ne, undoing the rotation above.
                head, mid, last = part[0], part[1:-1], part[-1]
                rotated = [head + last, head - last, *(2.0 * mid).tolist()]
                duals[constraint] = cvxopt.matrix(rotated)
            elif constraint.is_equality():
                duals[constraint] = cvxopt.matrix((-part).tolist(), constraint.size)
            else:
                duals[constraint] = cvxopt.matrix(part.tolist(), constraint.size)
        return duals


# --------------------------------------------------------------------------
# Solver selection by name.
# --------------------------------------------------------------------------


def picos_solver_options(name: str) -> dict[str, Any]:
    """PICOS ``solve`` options that select a solver by name.

    Parameters
    ----------
    name
        ``"clarabel"`` or the name of an available PICOS solver
        (:func:`picos.available_solvers`), e.g. ``"cvxopt"``, ``"mosek"``.

    Returns
    -------
    dict
        ``{"ad_hoc_solver": ClarabelSolver}`` for ``"clarabel"``, otherwise
        ``{"solver": name}``.

    Raises
    ------
    lpvtool.errors.UsageError
        If ``name`` is neither ``"clarabel"`` nor an available PICOS solver,
        or Clarabel is requested but not installed; the message lists the
        available names.
    """
    available = sorted({*picos.available_solvers(), CLARABEL})
    clarabel_ok = ClarabelSolver.available()
    if not clarabel_ok:
        available.remove(CLARABEL)
    if name == CLARABEL and clarabel_ok:
        return {"ad_hoc_solver": ClarabelSolver}
    if name != CLARABEL and name in available:
        return {"solver": name}
    if name == CLARABEL:
        problem = "is not available: the Python package 'clarabel' is missing"
        hint = "pip install clarabel"
    elif name in picos.solvers.all_solvers():
        problem = "is known to PICOS but not available on this system"
        hint = "install its Python package (and licence), or choose another"
    else:
        problem = "is not a solver that PICOS or lpvtool knows"
        hint = "check the spelling"
    raise UsageError(
        f"Solver '{name}' {problem}. Available solvers: {', '.join(available) or 'none'}; {hint}."
    )


def solve_with(problem: picos.Problem, *, solver: str = CLARABEL, **options: Any) -> Solution:
    """Solve a PICOS problem with a solver chosen by name.

    Parameters
    ----------
    problem
        The PICOS problem; its variables receive the solution as usual.
    solver
        ``"clarabel"`` or an available PICOS solver name; see
        :func:`picos_solver_options`.
    **options
        Further PICOS solve options, e.g. ``primals=None`` to receive
        non-optimal or infeasible outcomes instead of a
        :exc:`picos.SolutionFailure`, ``verbosity=1``, ``max_iterations=50``.

    Returns
    -------
    picos.Solution
        As returned by :meth:`picos.Problem.solve`. With Clarabel,
        ``solution.info["clarabel_status"]`` holds Clarabel's own status.
    """
    selection = picos_solver_options(solver)
    # PICOS 2.6.2 keeps the last strategy and, on the next solve with a named
    # solver, asks its registry for the ad-hoc solver's name (LookupError).
    # Strategies ending in an ad-hoc solver are never reused anyway.
    strategy = problem.strategy
    if strategy is not None and isinstance(strategy.solver, ClarabelSolver):
        del problem.strategy
    return problem.solve(**selection, **options)
