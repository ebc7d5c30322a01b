name: nocq
description: every frozen closed loop is stable, but no common Q exists (the convex pair A(0), A(1) has no common quadratic Lyapunov function)
parameters:
  theta: [0, 1]
states: [x1, x2]
inputs: [u]
outputs: [z]
disturbances: [w]
model:
  A: [["-3.02 + 0.73*theta", "-5.4 + 0.92*theta"], ["2.76 - 2.98*theta", "2.8 - 8.13*theta"]]
  B: [["theta"], [0]]
  C: [[1, 0]]
  D: [[0]]
  Bw: [[1], [0]]
  Dw: [[0]]
design:
  method: gains
  gains:
    - [[0, 0]]      # K_1, at theta = 0
    - [[0.01, 0]]   # K_2, at theta = 1: B(θ)K(θ) = θ²·(0.01, 0), degree 2
