"""Vertex gains K_i of a gain-scheduled state feedback u = -K(θ) x.

The plant is given at the N = 2^q vertices of the parameter box as stacks
``A`` (N, n, n) and ``B`` (N, n, m). One LTI design is done per vertex, with
one of three methods (``DesignSpec.method``):

``lqr``
    K_i = R⁻¹ B_iᵀ P_i with P_i the stabilising solution of the CARE
    A_iᵀP + PA_i − PB_iR⁻¹B_iᵀP + Q = 0 (``scipy.linalg.solve_continuous_are``).
    Before solving, (A_i, B_i) is checked to be stabilisable (PBH test) and
    (Q^{1/2}, A_i) to have no unobservable mode on the imaginary axis, which
    together are necessary and sufficient for the stabilising solution to
    exist when R ≻ 0 and Q ⪰ 0. After solving, A_cl,i = A_i − B_iK_i is checked
    to be Hurwitz. A vertex with B_i = 0 and A_i Hurwitz gets K_i = 0 and
    P_i from the Lyapunov equation A_iᵀP + PA_i + Q = 0.
``place``
    eig(A_i − B_iK_i) = the requested poles. (A_i, B_i) must be controllable.
    Poles repeated at most rank(B_i) times go to ``scipy.signal.place_poles``
    (Kautsky–Nichols–Van Dooren / Tits–Yang). Poles repeated more often than
    that are placed with Ackermann's formula: directly for m = 1, and for
    m > 1 through a single-input projection (A_i − B_iF, B_iv) that is
    controllable (Heymann's lemma), K_i = F + v kᵀ, with F and v drawn from a
    fixed-seed generator so that the result is reproducible. The achieved
    poles are checked against the requested ones.
``gains``
    K_i given; the closed-loop poles are computed and a vertex whose A_cl,i is
    not Hurwitz is recorded in the note (not an error: the LMI analysis later
    reports such a design as not certified).

Every check runs in float64; the tolerances travel in :class:`DesignOptions`.

Each takes the plant's time domain (``domain``, :mod:`lpvtool.plant.time`). On a discrete
plant x[k+1] = A x[k] + B u[k], ``lqr`` is the discrete LQR (the DARE, with the spec's Q and R:
:mod:`lpvtool.design.discrete`, which also says why its gains tend to the continuous ones as
Ts → 0), ``place`` takes poles inside the unit disc, and "stable" means Schur (ρ < 1), not
Hurwitz.
"""

from lpvtool.design.checks import closed_loop_poles
from lpvtool.design.gains import design_at_vertices, design_gains
from lpvtool.design.lqr import lqr_gain
from lpvtool.design.place import place_gain
from lpvtool.design.results import DEFAULT_OPTIONS, DesignOptions, GainResult, VertexGains

__all__ = [
    "DEFAULT_OPTIONS",
    "DesignOptions",
    "GainResult",
    "VertexGains",
    "closed_loop_poles",
    "design_at_vertices",
    "design_gains",
    "lqr_gain",
    "place_gain",
]
