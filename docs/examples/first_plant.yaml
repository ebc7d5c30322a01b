# The plant of docs/tutorial.md: a mass on a spring whose stiffness k and damping c
# change with the operating point. Both are scheduling parameters, measured online.
name: first_plant
description: Mass on a spring with varying stiffness and damping (docs/tutorial.md)

constants:
  m: 1.5                # mass [kg]

parameters:             # θ = (k, c), in this order: k varies fastest in the vertex order
  k: [1, 4]             # spring stiffness [N/m]
  c: [0.2, 1]           # viscous damping [N·s/m]

states: [x, v]          # position [m], velocity [m/s]
inputs: [F]             # force on the mass [N]
input_bounds: {F: [-5, 5]}

model:
  A: [[0, 1], ["-k/m", "-c/m"]]
  B: [[0], ["1/m"]]
  C: [[1, 0], [0, 0]]   # z = (x, F): position error and control effort
  D: [[0], [0.1]]

design:
  method: lqr
  Q: [[10, 0], [0, 1]]
  R: 1

analysis:
  gamma: 2              # the L2 gain to certify, from w (entering like F) to z

simulations:
  units: {t: s, x: m, v: m/s, F: N, k: N/m, c: N·s/m}
  release:
    description: released from x = 1 m, v = 0.5 m/s, while k and c drift
    t_final: 10
    x0: [1, 0.5]
    parameters: {k: "2.5 + 1.5*sin(t)", c: "0.6 + 0.4*cos(3*t)"}
