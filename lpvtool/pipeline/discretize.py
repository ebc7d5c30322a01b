"""``discretize:`` in the pipeline: the continuous plant becomes its zoh discretisation.

:func:`discretize_spec` runs :func:`lpvtool.plant.discretize.discretize_zoh` with the
spec's options and turns what can go wrong into one located :class:`SpecError` (exit 2):
a plant the discretisation cannot take, and a remainder too large to certify with.

"Too large" is decided on the cells' remainder on A_d (the tightest the discretisation
gives; a family that proves cell by cell uses it, see
:meth:`~lpvtool.plant.discretize.ZohDiscretisation.cell_models`):

- **impossible**: a remainder whose every diagonal entry is ≥ 1. The set it describes
  then holds A_cl(θ) + σI for σ = ±1 whatever the gain K, and one sign moves an
  eigenvalue λ of A_cl to |λ ± 1| ≥ 1: no certificate of Schur stability can exist;
- **above the limit**: a largest entry above ``discretize.max_remainder`` (default 1e-3,
  a documented threshold: the Schur margins of sampled loops are of the order of the
  slowest pole times Ts, and a remainder beside them leaves nothing to prove with).
"""

from __future__ import annotations

import numpy as np

from lpvtool.errors import ModelError, SpecError
from lpvtool.plant.discretize import ZohDiscretisation, discretize_zoh
from lpvtool.plant.model import LPVModel
from lpvtool.spec.types import Spec

__all__ = ["discretize_spec"]


def discretize_spec(spec: Spec, path: str, plant: LPVModel) -> ZohDiscretisation:
    """The zoh discretisation of ``plant`` that ``spec.discretize`` asks for.

    Raises
    ------
    SpecError
        Located at ``discretize``: the plant cannot be discretised, or the remainder is too
        large to certify with (the message suggests more cells or a smaller Ts).
    """
    options = spec.discretize
    assert options is not None
    if spec.scheduling:
        raise _error(
            spec,
            path,
            "discretize",
            "discretize with declared scheduling variables is not supported yet: the "
            "covering of a discretised plant needs the remainder carried through it",
        )
    try:
        result = discretize_zoh(
            plant, options.sample_time, degree=options.degree, cells=options.cells
        )
    except ModelError as exc:
        raise _error(
            spec,
            path,
            "discretize",
            f"cannot discretise the plant: {exc}; try more cells or a smaller sample_time",
        ) from exc
    cell_bound = max(
        (np.asarray(cell.bounds["A"], dtype=float) for cell in result.cells),
        key=lambda b: float(np.max(b, initial=0.0)),
    )
    largest = float(np.max(cell_bound, initial=0.0))
    worst_diagonal = [np.diag(np.asarray(c.bounds["A"], dtype=float)) for c in result.cells]
    impossible = any(d.size and float(np.min(d)) >= 1.0 for d in worst_diagonal)
    if impossible or largest > options.max_remainder:
        what = (
            "so large that no certificate can exist (every diagonal entry ≥ 1: the set holds "
            "A_cl ± I, and one sign is not Schur)"
            if impossible
            else f"above discretize.max_remainder = {options.max_remainder:g}"
        )
        raise _error(
            spec,
            path,
            "discretize.sample_time",
            f"the zoh remainder at Ts = {options.sample_time:g} s, degree "
            f"{options.degree}, {len(result.cells)} cell"
            f"{'s' if len(result.cells) != 1 else ''} is too large to certify: its largest "
            f"entry on A_d is {largest:.3g}, {what}; try more cells (discretize.cells), a "
            "higher degree (discretize.degree) or a smaller sample_time",
        )
    return result


def _error(spec: Spec, path: str, key: str, message: str) -> SpecError:
    line, column = spec.where(key)
    if line is None:
        line, column = spec.where("discretize")
    return SpecError(message, file=path, path=key, line=line, column=column)
