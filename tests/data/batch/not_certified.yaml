# Not certified, and not refuted: the chosen LMI conditions are infeasible, the plant is fine.
# Source: issue 13, item 1. A = −1, B = 1 − 2θ, K = (5, −5): the true closed loop is
#   A − B K(θ) = −1 − 5 (1 − 2θ)² ≤ −1,
# so Q = 1 proves quadratic stability. The spec asks for the pairwise (Tanaka)
# conditions, and they fail: G_12 + G_21 = 8 > 0. lpvtool says "conditions infeasible"
# (verdict conditions_infeasible, exit 3), never that the closed loop fails. (The default,
# `auto`, refines the Bernstein conditions and certifies it.)
name: pairwise_conservative
description: Pairwise conditions infeasible for a quadratically stable closed loop

parameters:
  theta: [0, 1]

states: [x]
inputs: [u]

model:
  A: [[-1]]
  B: [["1 - 2*theta"]]

design:
  method: gains
  gains:
    - [[5]]      # K_1, at theta = 0
    - [[-5]]     # K_2, at theta = 1

analysis:
  conditions: pairwise   # the paper's pairwise test, to show an infeasible one
