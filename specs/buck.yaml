# Source: "LPV control for LPV systems: A vertex design approach", Section 4,
# eq. (31): the LPV average model of a buck converter, with the regulation
# design of Section 4.1 (LQR at each vertex, Q = I, R = 1; gamma = 0.01).
name: buck
description: Average model of a buck converter (paper, Section 4, eq. 31)

# Circuit constants: C = 47e-6 F (capacitance), L = 0.01 H (inductance).
# 47e-6 is read exactly as 47/10^6 (YAML reads it as a string; that is intended).
constants: {C: 47e-6, L: 0.01}

# theta = [E_i, R]: input voltage E_i in [0, 40] V, load resistance R in [0.1, 3] Ohm.
# The order fixes the vertex order of eq. (8).
parameters:
  E: [0, 40]
  R: [0.1, 3]

states: [v_c, i_L]        # capacitor voltage, inductor current
inputs: [u]               # averaged switch command in [0, 1]
outputs: [z1, z2]         # regulated output z = x (C = I, D = 0)
disturbances: [w]         # the disturbance enters through B (Bw = B)

model:
  A: [["-1/(R*C)", "1/C"], ["-1/L", 0]]
  B: [[0], ["E/L"]]
  C: [[1, 0], [0, 1]]     # z = x: the whole state is regulated
  D: [[0], [0]]
  Bw: [[0], ["E/L"]]      # = B, as in the paper's L2 test (inequality (23))
  Dw: [[0], [0]]          # = D

design:
  method: lqr             # "lqr" in MATLAB at each vertex, J = ∫ (xᵀx + uᵀu) dt
  Q: identity             # state weight Q = I
  R: 1                    # input weight R = 1

analysis:
  gamma: 0.01             # the L2 bound tested in Section 4.1
  Pi: identity            # weight of the LQ criterion J = ∫ xᵀ Π x dt, Π = I
