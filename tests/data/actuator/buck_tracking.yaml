# The buck converter of specs/buck.yaml at a fixed load R = 3 Ω, with the input voltage
# E ∈ [20, 40] V: x_d = [15, 5] (i_d = v_d / R) is then an equilibrium at every E, with
# u_d(E) = 15 / E ∈ [0.375, 0.75] inside the duty cycle's range [0, 1]. Used by the
# test under actuator limits (tests/unit/test_actuator.py).
name: buck_tracking
constants: {C: 47e-6, L: 0.01, R: 3}
parameters:
  E: [20, 40]
states: [v_c, i_L]
inputs: [u]
input_bounds: {u: [0, 1]}
state_bounds: {v_c: [0, 30], i_L: [0, 10]}
model:
  A: [["-1/(R*C)", "1/C"], ["-1/L", 0]]
  B: [[0], ["E/L"]]
design: {method: lqr, Q: identity, R: 1}
simulations:
  tracking:
    t_final: 0.01
    x0: [15.5, 5]
    parameters: {E: "30 + 10*sin(400*t)"}
    plant: true
    scheduling: measured
    controller: tracking2
    reference: {x_d: [15, 5]}
  far:
    t_final: 0.01
    x0: [0, 0]
    parameters: {E: "30"}
    plant: true
    scheduling: measured
    controller: tracking2
    reference: {x_d: [15, 5]}
