"""Implementation realism of synthesised gains (issue 23 §4): a warning with the numbers.

Without ``max_gain`` the synthesis takes whatever gains its LMIs allow; on the buck
converter they reach ‖K_i‖₂ ≈ 10⁶ and move a closed-loop pole to about −4·10⁹, four
orders of magnitude faster than any mode of the plant. That is a valid certificate and an
unrealistic controller (actuator range, sampling, unmodelled dynamics). The warning is
scale-free: it compares the fastest closed-loop pole over the vertices with the fastest
open-loop mode, and is shown when the ratio exceeds :data:`SPEED_RATIO`.
"""

from __future__ import annotations

import numpy as np

from lpvtool.plant.model import LPVModel

__all__ = ["SPEED_RATIO", "implementation_warnings"]

#: The closed loop is "much faster than the plant" beyond this ratio of pole magnitudes.
SPEED_RATIO = 1e3


def implementation_warnings(model: LPVModel, K: np.ndarray) -> tuple[str, ...]:
    """One warning when max|λ(A_i − B_i K_i)| > SPEED_RATIO · max|λ(A_i)| (else none)."""
    vertices = np.asarray(model.polytope.vertices, dtype=float)
    A, B = model.evaluate("A", vertices), model.evaluate("B", vertices)
    K = np.asarray(K, dtype=float)
    closed = [np.linalg.eigvals(a - b @ k) for a, b, k in zip(A, B, K, strict=True)]
    fast = [float(np.max(np.abs(e))) for e in closed]
    plant = max(float(np.max(np.abs(np.linalg.eigvals(a)))) for a in A)
    i = int(np.argmax(fast))
    if not (np.isfinite(fast[i]) and fast[i] > SPEED_RATIO * max(plant, 1e-300)):
        return ()
    norms = [float(np.linalg.norm(k, 2)) for k in K]
    j = int(np.argmax(norms))
    pole = closed[i][int(np.argmax(np.abs(closed[i])))]
    return (
        f"the synthesised gains are large (‖K_i‖₂ up to {norms[j]:.3g}, vertex {j + 1}) and "
        f"put a closed-loop pole at {pole.real:.3g}{'' if pole.imag == 0 else f'{pole.imag:+.3g}j'}"
        f" (vertex {i + 1}), {fast[i] / max(plant, 1e-300):.3g} times faster than the "
        f"plant's fastest mode ({plant:.3g} /s): an implementation needs actuators and "
        "sampling to match; max_gain: bounds ‖K_i‖₂",
    )
