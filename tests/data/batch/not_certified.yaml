# A copy of specs/remark_3_1_2.yaml (not certified).
# Source: "LPV control for LPV systems: A vertex design approach", Remark 3.1.2:
# the counterexample showing that Hurwitz vertex closed loops do not imply
# quadratic stability. The vertex closed loops are
#   A_cl1 = [[0, 1], [-1, -2]]    and    A_cl2 = [[0, -2], [0.5, -2]],
# both Hurwitz, with B not depending on theta. Their sum
#   A_s = A_cl1 + A_cl2 = [[0, -1], [-0.5, -4]]
# is NOT Hurwitz (det A_s = -0.5 < 0), so condition (12) fails at the central point.
# Realised here with A = 0 and B = I, so that A - B K_i = -K_i = A_cl,i.
name: remark_3_1_2
description: Counterexample of Remark 3.1.2 (Hurwitz vertices, A_s not Hurwitz)

parameters:
  theta: [0, 1]

states: [x1, x2]
inputs: [u1, u2]

model:
  A: [[0, 0], [0, 0]]
  B: [[1, 0], [0, 1]]     # B = I, independent of theta

design:
  method: gains
  gains:                  # K_i = -A_cl,i, in vertex order
    - [[0, -1], [1, 2]]       # K_1 = -A_cl1
    - [[0, 2], [-0.5, 2]]     # K_2 = -A_cl2
