# The buck converter of specs/buck.yaml (the paper's Section 4, eq. 31), with
# scenarios that drive it with a disturbance w(t) (docs/simulation.md, "Disturbances").
# Everything above `simulations:` is specs/buck.yaml's, except the L2 bound tested.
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
input_bounds: {u: [0, 1]} # the duty cycle's range: simulate warns where u leaves it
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
  gamma: 25               # an L2 bound above the certified gamma_min (22.11)
  Pi: identity            # weight of the LQ criterion J = ∫ xᵀ Π x dt, Π = I

simulations:
  units: {t: s, v_c: V, i_L: A, u: "-", E: V, R: "Ω", w: "-"}
  # x0 = 0, measured α, the true plant, θ(t) inside the box: the loop that check's
  # l2_gain certifies, so its measured ‖z‖₂/‖w‖₂ must stay below the certified γ.
  gust:
    description: a 50 Hz duty-cycle ripple w(t) while E and R vary inside the box
    t_final: 0.05
    parameters: {E: "20 + 18*sin(40*pi*t)", R: "1.55 + 1.3*sin(40*pi*t)"}
    w: {w: "0.1*sin(100*pi*t)"}
  # A constant w from t = 0.01 s on, near the frozen θ* where check finds the largest
  # steady-state gain: the hand-written form of the l2_gain witness replay.
  dc_step:
    t_final: 1.5
    parameters: {E: 2, R: 0.1}
    w: ["step(t - 0.01)"]
