# The buck converter of specs/buck.yaml (paper, Section 4, eq. 31), run on a processor:
# the plant is discretised by a zero-order hold at Ts = 10 µs (a 100 kHz control loop),
# with LPV control 3 (integral action, eq. 35) for tracking. docs/examples.md walks
# through what `lpvtool check` reports for it, beside the continuous check.
name: buck_zoh
description: Buck converter (paper, Section 4), zoh-discretised at Ts = 1e-5 s

constants: {C: 47e-6, L: 0.01}
parameters:
  E: [0, 40]
  R: [0.1, 3]
states: [v_c, i_L]
inputs: [u]
outputs: [z1, z2]
disturbances: [w]

model:
  A: [["-1/(R*C)", "1/C"], ["-1/L", 0]]
  B: [[0], ["E/L"]]
  C: [[1, 0], [0, 1]]
  D: [[0], [0]]
  Bw: [[0], ["E/L"]]
  Dw: [[0], [0]]

design: {method: lqr, Q: identity, R: 1}   # dlqr on the discrete plant, same Q and R
analysis: {gamma: 0.01, Pi: identity}

# Degree 3 in R and 16 cells: 1/R on [0.1, 3] needs the cells (docs/theory.md).
discretize: {sample_time: 1.0e-5, method: zoh, degree: 3, cells: 16}

simulations:
  tracking3:
    description: "LPV control 3, eqs. (35)-(36), in discrete time"
    t_final: 20
    x0: [0, 0]
    parameters: {E: "15 - 2*step(t - 10)", R: "3 - 0.5*step(t - 10)"}
    plant: true
    scheduling: measured
    controller: tracking3
    epsilon: 1e-3
    reference: {x_d: [15, 5]}
