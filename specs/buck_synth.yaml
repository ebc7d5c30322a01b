# Source: "LPV control for LPV systems: A vertex design approach", Section 4, eq. (31),
# the buck converter of specs/buck.yaml with the paper's gamma = 0.01, but with gains
# found by synthesis (design and certificate from one convex problem) instead of LQR.
# The LQR design of buck.yaml cannot reach gamma = 0.01 at all (its frozen H-infinity
# bound is 8.02). Here the synthesis LMIs of Theorem 3.2 eq. (23) with Y_i = K_i Q
# (Gahinet-Apkarian-Chilali 1996) find gains |K_i| of about 5e5 to 1e6 that reach it,
# and `lpvtool check` certifies them like any given gains.
#
# Scheduled on (E, rho = 1/R) as specs/buck_inv_r.yaml: the plant is then multi-affine and
# B depends on E, so the synthesis groups the pairwise terms into 9 Bernstein coefficient
# LMIs (10 pairwise ones). On (E, R) the all-pairs
# conditions also reach gamma = 0.0099 in synthesis, but the check's solver cannot settle
# the resulting stiff closed loop (poles from -10 to -5.5e9).
name: buck_synth
description: Buck converter (paper, Section 4) with vertex gains from LMI synthesis at gamma = 0.01

constants: {C: 47e-6, L: 0.01}
parameters:
  E: [0, 40]
  R: [0.1, 3]
scheduling:
  rho: "1/R"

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

design:
  method: synthesis
  objective: l2_gain      # with gamma: gains that reach this gamma, as small as found
  gamma: 0.01             # no max_gain: the gains it takes are part of the answer

analysis:
  gamma: 0.01
  Pi: identity
