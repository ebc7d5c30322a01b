# Source: lpvtool's own example (README, "Where the paper needs more").
# A scalar plant whose input gain b(θ) = 1 − 2θ changes sign inside the box.
# The vertex closed loops are A_cl,1 = 1 − 1·2 = −1 and A_cl,2 = 1 − (−1)(−2) = −1:
# both stable, so the paper's vertex test (11) passes with Q = 1. But with
# K(θ) = α_1 K_1 + α_2 K_2 = 2 − 4θ the true closed loop is
#   A(θ) − B(θ) K(θ) = 1 − 2 (1 − 2θ)²,  which is +1 at θ = 0.5: unstable.
# B depends on θ, so the proof needs the pairwise conditions of Tanaka, Ikeda
# and Wang: G_12 + G_21 = 3 + 3 > 0 fails them, and lpvtool does not certify.
name: vertex_trap
description: Vertex test passes, the closed loop is unstable at θ = 0.5

parameters:
  theta: [0, 1]

states: [x]
inputs: [u]

model:
  A: [[1]]
  B: [["1 - 2*theta"]]

design:
  method: gains
  gains:
    - [[2]]      # K_1, at theta = 0
    - [[-2]]     # K_2, at theta = 1
