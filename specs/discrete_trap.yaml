# Source: lpvtool's own example (issue 20, "a discrete trap"); the discrete-time twin
# of vertex_trap.yaml. A scalar sampled plant x[k+1] = 1.5 x[k] + b(θ) u[k] whose input
# gain b(θ) = 1 − 2θ changes sign inside the box. The vertex closed loops are
#   A_cl,1 = 1.5 − 1·1.5 = 0   and   A_cl,2 = 1.5 − (−1)(−1.5) = 0,
# both Schur stable (deadbeat). But with K(θ) = α_1 K_1 + α_2 K_2 = 1.5 − 3θ the true
# closed loop is A(θ) − B(θ) K(θ) = 1.5 (1 − (1 − 2θ)²), which is 1.5 at θ = 0.5:
# spectral radius 1.5 > 1, unstable. check proves it on interval enclosures and
# refutes (exit 1), naming θ.
name: discrete_trap
description: Every vertex is Schur stable, the frozen loop at θ = 0.5 is not

time: {domain: discrete, sample_time: 0.1}   # x[k+1] = A x[k] + B u[k], Ts = 0.1 s

parameters:
  theta: [0, 1]

states: [x]
inputs: [u]

model:
  A: [[1.5]]
  B: [["1 - 2*theta"]]

design:
  method: gains
  gains:
    - [[1.5]]    # K_1, at theta = 0
    - [[-1.5]]   # K_2, at theta = 1
