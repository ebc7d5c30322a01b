# Source: "LPV control for LPV systems: A vertex design approach", Section 4, eq. (31),
# as specs/buck.yaml, but with the controller scheduled on rho = 1/R instead of R:
# the fictitious parameter of Remark 2.1.1 ("convex polytopic covering").
# In (E, rho) the model is multi-affine: A = [[-rho/C, 1/C], [-1/L, 0]], B = [0; E/L],
# so the exact coordinates are the controller's own α and, since B depends on E,
# the pairwise conditions suffice (10 LMIs instead of the 16 all-pairs ones on (E, R)).
# The bounds of rho come from interval arithmetic: rho ∈ [1/3, 10].
name: buck_inv_r
description: Buck converter (paper, Section 4) scheduled on (E, 1/R)

constants: {C: 47e-6, L: 0.01}
parameters:
  E: [0, 40]
  R: [0.1, 3]
scheduling:
  rho: "1/R"            # the controller interpolates over (E, rho); R no longer appears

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
  method: lqr
  Q: identity
  R: 1

analysis:
  gamma: 0.01
  Pi: identity
