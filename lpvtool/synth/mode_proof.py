"""Where an uncontrollable vertex mode proves that no gain exists, and why it does not.

The argument "B(θ) = 0, so λ(A(θ)) is a pole of the frozen closed loop at θ for every
controller" (:mod:`lpvtool.synth.run`, :func:`mode_proof`) needs a θ that the plant
takes. On the plant's own box that is the vertex itself. On a covering ξ = f(θ) a corner
of the ξ box need not be reached by any θ; but when the plant box has a vertex θ_j whose
ξ(θ_j) *is* that corner (every corner is, for monotone one-parameter maps such as
ρ = 1/R), the argument is made at θ_j on the plant itself (its B and A there), which
needs no covering at all.
"""

from __future__ import annotations

import numpy as np

from lpvtool.plant.cover import Covering
from lpvtool.plant.model import LPVModel, admissible_point
from lpvtool.synth.types import Region, UncontrollableMode

__all__ = [
    "PBH_RTOL",
    "mode_proof",
    "not_proven_reason",
    "reaching_theta",
    "theta_text",
    "uncontrollable_vertex_modes",
    "unmovable_at",
]

#: A plant vertex reaches a covering corner when ξ(θ_j) is within this part of the box width.
CORNER_RTOL = 1e-9
#: PBH: [A − λI, B] is rank deficient when σ_min/σ_max ≤ this.
PBH_RTOL = 1e-9


def reaching_theta(plant: LPVModel, covering: Covering, corner: np.ndarray) -> np.ndarray | None:
    """A θ of the declared plant box whose ξ(θ) is the covering ``corner``, or None.

    The plant's vertices are tried (where monotone one-parameter maps reach every corner);
    the one found is moved into the declared box (:func:`admissible_point`).
    """
    vertices = np.asarray(plant.polytope.vertices, dtype=float)
    xi = np.asarray(covering.schedule(plant.parameter_names)(vertices), dtype=float)
    corner = np.asarray(corner, dtype=float)
    width = np.maximum(np.abs(xi.max(axis=0) - xi.min(axis=0)), np.abs(corner))
    close = np.all(np.abs(xi - corner) <= CORNER_RTOL * np.maximum(width, 1e-300), axis=1)
    if not np.any(close):
        return None
    return admissible_point(plant, vertices[int(np.flatnonzero(close)[0])])


def not_proven_reason(region: Region, mode: UncontrollableMode) -> str:
    """Why a mode outside the region proves nothing at a θ of the box: the true reason."""
    from dataclasses import replace

    if mode.ratio != 0:
        return (
            f"uncontrollable only to within rounding (PBH σ_min/σ_max = {mode.ratio:.1e}): "
            "a large enough gain may still move it"
        )
    if mode.eigenvalue.real < 0 and replace(region, damping=None).contains(mode.eigenvalue):
        return (
            "a stable mode that only the damping cone excludes: the proof (the inertia "
            "theorem) shows Re λ > 0, not a damping ratio below ζ"
        )
    return (
        "B_i is not exactly 0 on interval enclosures, or the mode lies within its error "
        "bound of the region's edge"
    )


def uncontrollable_vertex_modes(
    model: LPVModel, *, rtol: float = PBH_RTOL
) -> tuple[UncontrollableMode, ...]:
    """Modes λ of A_i with rank [A_i − λI, B_i] < n (PBH), at every vertex.

    Such a λ is an eigenvalue of A_i − B_i K for every K, so of the frozen closed loop at
    vertex i for any scheduled controller; every synthesis condition contains the term
    (i, i), so a region that excludes λ makes the synthesis infeasible.
    """
    A, B = model.at_vertices("A"), model.at_vertices("B")
    labels = model.polytope.labels
    n = A.shape[1]
    out: list[UncontrollableMode] = []
    for i in range(A.shape[0]):
        Ai, Bi = A[i], B[i]
        b_norm = float(np.linalg.norm(Bi, 2)) if Bi.size else 0.0
        a_norm = max(float(np.linalg.norm(Ai, 2)), 1.0)
        Bs = Bi * (a_norm / b_norm) if b_norm > 0 else Bi
        for lam in np.linalg.eigvals(Ai):
            if lam.imag < 0:
                continue
            if b_norm == 0:
                out.append(UncontrollableMode(i, labels[i], complex(lam), 0.0))
                continue
            s = np.linalg.svd(
                np.hstack([Ai - lam * np.eye(n), Bs.astype(complex)]), compute_uv=False
            )
            ratio = float(s[n - 1] / s[0]) if s[0] > 0 else 0.0
            if ratio <= rtol:
                out.append(UncontrollableMode(i, labels[i], complex(lam), ratio))
    return tuple(out)


def unmovable_at(
    model: LPVModel, region: Region, mode: UncontrollableMode, theta: np.ndarray
) -> bool:
    """Whether B(θ) = 0 exactly and A(θ) has an eigenvalue proven outside the region.

    A proof needs B(θ) = 0 exactly (its interval enclosure is the point 0): then the
    frozen closed loop at θ is A(θ) whatever the gain. An eigenvalue of A(θ) outside the
    region's closure is then proven by the inertia theorem on the enclosure of A(θ)
    (:func:`lpvtool.numerics.interval64.prove_unstable`), shifted so that "outside" reads
    Re λ > 0: A + aI for ``decay`` a (Re λ > −a), A − rI and −A − rI for ``max_speed`` r
    (|λ| ≥ |Re λ| > r), and A itself for ``damping`` (Re λ > 0 lies outside every damping
    cone). A lightly damped stable mode is outside a damping cone but cannot be proven so
    this way: that case is not proven. A mode that is uncontrollable only to within
    rounding (a small PBH ratio) is no proof either: a large enough gain may still move it.
    """
    from lpvtool.lmi.data import as_interval
    from lpvtool.numerics.interval64 import EPS, Interval, prove_unstable, up

    if mode.ratio != 0:
        return False
    point = np.asarray(theta, dtype=float)[None]
    B = as_interval(model.enclose_at("B", point)[0])  # the exact reading when there is one
    if np.any(B.mid != 0) or np.any(B.rad != 0):
        return False
    A = as_interval(model.enclose_at("A", point)[0])
    eye = np.eye(A.mid.shape[0])

    def shifted(sign: float, c: float) -> Interval:
        """sign·A + c·I, with the rounding of the shifted diagonal in the radius."""
        mid = sign * A.mid + c * eye
        return Interval(mid, A.rad + np.diag(up(EPS * np.abs(np.diag(mid)))))

    tries = []
    if region.decay is not None:
        tries.append(shifted(1.0, region.decay))
    if region.max_speed is not None:
        tries += [shifted(1.0, -region.max_speed), shifted(-1.0, -region.max_speed)]
    if region.damping is not None:
        tries.append(shifted(1.0, 0.0))
    return any(prove_unstable(T).proven for T in tries)


def theta_text(model: LPVModel, theta: np.ndarray) -> str:
    """θ as ``name=value`` pairs, every float in full (17 digits)."""
    names = model.parameter_names
    return ", ".join(f"{n}={float(v):.17g}" for n, v in zip(names, theta, strict=True))


def mode_proof(
    model: LPVModel,
    region: Region,
    mode: UncontrollableMode,
    covering: Covering | None,
    plant: LPVModel | None = None,
) -> tuple[bool, str]:
    """Whether the mode proves that no gain exists, with the θ of the proof or why not.

    The argument "B(θ) = 0, so λ(A(θ)) is a pole of the frozen closed loop at θ for every
    controller" needs θ to be a parameter value the plant takes: a vertex of the plant's
    own box (not of a covering, whose corners no θ need reach), inside the declared
    bounds (the box is rounded outward, so a vertex may lie an ulp outside them; it is
    then moved into the declared box, :func:`lpvtool.plant.model.admissible_point`, and the
    proof is redone there).
    """
    if covering is not None:
        corner = model.polytope.vertices[mode.vertex]
        theta = reaching_theta(plant, covering, corner) if plant is not None else None
        if plant is not None and theta is not None and unmovable_at(plant, region, mode, theta):
            return True, (
                f"{mode.label}, a corner of the covering box, is ξ(θ) at θ = "
                f"({theta_text(plant, theta)}) of the declared box, where the plant itself "
                "has B(θ) = 0 and this mode outside the region (mode_proof.py)"
            )
        coords = ", ".join(covering.coordinates)
        return False, (
            f"{mode.label} is a corner of the covering box ({coords}), which no θ need "
            "reach: the plant need not have this mode at any θ"
        )
    vertex = model.polytope.vertices[mode.vertex]
    theta = admissible_point(model, vertex)
    if theta is None:
        return False, f"{mode.label}: no float θ lies in the declared box"
    inside = bool(np.array_equal(theta, vertex))
    if unmovable_at(model, region, mode, theta):
        if inside:
            return True, f"{mode.label} is a θ of the declared box"
        return True, (
            f"{mode.label} lies on the outward-rounded bound, outside the declared box; the "
            f"proof holds at the nearest θ of the declared box ({theta_text(model, theta)})"
        )
    if inside or not unmovable_at(model, region, mode, vertex):
        return False, not_proven_reason(region, mode)
    return False, (
        f"{mode.label} lies on the outward-rounded bound, outside the declared box, and at "
        f"the nearest θ of the declared box ({theta_text(model, theta)}) the mode is not "
        "proven outside the region"
    )
