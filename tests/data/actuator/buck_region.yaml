# tests/data/actuator/buck_tracking.yaml with design: {method: synthesis, objective:
# actuator_region}: gains whose certified region under u ∈ [0, 1] contains the x0 of both
# scenarios around x_d = [15, 5], "far" (x0 = 0) included, which the LQR gains miss.
# Used by tests/unit/test_actuator_synthesis.py.
name: buck_region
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
design: {method: synthesis, objective: actuator_region}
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
