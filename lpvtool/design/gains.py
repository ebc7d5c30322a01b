"""All vertices: one design per vertex (lqr, place or given gains) → :class:`VertexGains`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from lpvtool.design.checks import check_plant, fmt_poles, is_hurwitz, sorted_poles
from lpvtool.design.discrete import is_schur
from lpvtool.design.lqr import lqr_gain
from lpvtool.design.place import place_gain
from lpvtool.design.results import DEFAULT_OPTIONS, DesignOptions, GainResult, VertexGains
from lpvtool.errors import DesignError
from lpvtool.numerics.arrays import real_matrix
from lpvtool.plant.time import CONTINUOUS, TimeDomain, require_domain
from lpvtool.spec.types import DesignSpec

__all__ = ["design_at_vertices", "design_gains"]


# ---------------------------------------------------------------------------
# given gains


def _given_gain(
    A: np.ndarray,
    B: np.ndarray,
    K: npt.ArrayLike,
    *,
    label: str,
    options: DesignOptions,
    domain: TimeDomain,
) -> GainResult:
    require_domain(
        domain, supported=("continuous", "discrete"), what=f"{label}: the given gains' check"
    )
    A, B = check_plant(A, B, label)
    n, m = B.shape
    shape = np.shape(np.asarray(K, dtype=object))
    if shape != (m, n):
        raise DesignError(
            f"{label}: expected the given gain K_i of shape {(m, n)} (m×n, inputs × states), "
            f"found {shape}."
        )
    K_ = real_matrix(K, "K_i", label, error=DesignError)
    A_cl = A - B @ K_
    poles = sorted_poles(np.linalg.eigvals(A_cl))
    note = None
    if domain.is_continuous and not is_hurwitz(A_cl, options):
        note = f"{label}: A_cl,i is not Hurwitz (poles {fmt_poles(poles)})"
    if not domain.is_continuous and not is_schur(A_cl, options):
        note = f"{label}: A_cl,i is not Schur stable (poles {fmt_poles(poles)})"
    return GainResult(K=K_, P=None, poles_requested=None, poles_achieved=poles, note=note)


# ---------------------------------------------------------------------------
# all vertices


def design_at_vertices(model: Any, design: DesignSpec) -> VertexGains:
    """:func:`design_gains` on an LPV model's vertex matrices (A_i, B_i), labels and domain."""
    return design_gains(
        model.at_vertices("A"),
        model.at_vertices("B"),
        design,
        vertex_labels=model.polytope.labels,
        domain=model.domain,
    )


def _given_matrices(design: DesignSpec, N: int, m: int, n: int) -> list[npt.ArrayLike]:
    """The K_i of ``method: gains`` (checked: one per vertex), or N zeros for ``none``."""
    if design.method == "none":
        return [np.zeros((m, n))] * N
    if design.gains is None:
        raise DesignError(
            f"design: method gains needs {N} matrices K_i ({m}×{n}, one per vertex), "
            "found none. Try adding design.gains."
        )
    if len(design.gains) != N:
        raise DesignError(
            f"design: method gains expected {N} matrices K_i (one per vertex, in vertex "
            f"order), found {len(design.gains)}."
        )
    return list(design.gains)


def design_gains(
    A: np.ndarray,
    B: np.ndarray,
    design: DesignSpec,
    *,
    vertex_labels: Sequence[str],
    options: DesignOptions = DEFAULT_OPTIONS,
    domain: TimeDomain = CONTINUOUS,
) -> VertexGains:
    """Design the vertex gains K_i of u = −K(θ) x.

    Parameters
    ----------
    A, B
        The plant at the N vertices, shapes (N, n, n) and (N, n, m).
    design
        The method and its data (Q, R / poles / gains).
    vertex_labels
        N human labels such as ``"vertex 3 (E=0, R=0.1)"``, used in every
        message and note.
    options
        Tolerances of the checks.
    domain
        The plant's time domain: lqr is the CARE or the DARE (dlqr), place and given
        gains check Hurwitz or Schur stability.

    Returns
    -------
    VertexGains
        One :class:`GainResult` per vertex, in vertex order, with ``domain``.

    Raises
    ------
    DesignError
        If the shapes do not agree, the method's data are missing, or a
        vertex cannot be designed (see :func:`lqr_gain`, :func:`place_gain`).
    UnsupportedDomain
        If ``domain`` is not continuous (named by the method that cannot handle it).
    """
    if np.iscomplexobj(A) or np.iscomplexobj(B):
        raise DesignError("design: expected real vertex matrices A_i, B_i, found complex ones.")
    A_ = np.asarray(A, dtype=np.float64)
    B_ = np.asarray(B, dtype=np.float64)
    if A_.ndim != 3 or A_.shape[1] != A_.shape[2]:
        raise DesignError(
            f"design: expected A of shape (N, n, n) (one n×n matrix per vertex), found {A_.shape}."
        )
    N, n, _ = A_.shape
    if B_.ndim != 3 or B_.shape[:2] != (N, n):
        raise DesignError(
            f"design: expected B of shape ({N}, {n}, m) to match A {A_.shape}, found {B_.shape}."
        )
    m = B_.shape[2]
    labels = tuple(str(s) for s in vertex_labels)
    if len(labels) != N:
        raise DesignError(
            f"design: expected {N} vertex labels (one per vertex), found {len(labels)}."
        )
    if N == 0:
        raise DesignError("design: expected at least one vertex, found none.")

    results: list[GainResult] = []
    if design.method == "lqr":
        if design.Q is None or design.R is None:
            missing = " and ".join(
                name for name, v in (("Q", design.Q), ("R", design.R)) if v is None
            )
            raise DesignError(
                f"design: method lqr needs Q ({n}×{n}) and R ({m}×{m}), found no {missing}. "
                "Try adding them under design."
            )
        for i in range(N):
            results.append(
                lqr_gain(
                    A_[i],
                    B_[i],
                    design.Q,
                    design.R,
                    label=labels[i],
                    options=options,
                    domain=domain,
                )
            )
    elif design.method == "place":
        if design.poles is None:
            raise DesignError(
                f"design: method place needs {n} poles, found none. Try adding design.poles."
            )
        for i in range(N):
            results.append(
                place_gain(
                    A_[i], B_[i], design.poles, label=labels[i], options=options, domain=domain
                )
            )
    elif design.method in ("gains", "none"):  # none: no feedback, A_cl,i = A_i as given
        given = _given_matrices(design, N, m, n)
        for i in range(N):
            results.append(
                _given_gain(A_[i], B_[i], given[i], label=labels[i], options=options, domain=domain)
            )
    else:
        raise DesignError(
            f"design: expected method lqr, place, gains or none, found {design.method!r}."
        )
    return VertexGains(method=design.method, gains=tuple(results), labels=labels, domain=domain)
