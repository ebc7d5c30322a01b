name: sqrt_cover
description: >-
  Issue 19's covering example: one parameter p, entries in s = √(2 − p) and 1/s.
  On the true curve s + 1/s ≥ 2; the covering box of (s, 1/s) holds points with s + 1/s
  near 1, where the loop is barely damped, so the covering proves a γ far above the
  common-Q value on the curve.
parameters:
  p: [0, 1.9]
states: [x1, x2, x3, x4]
inputs: [u]
outputs: [z]
disturbances: [w]
model:
  A:
    - ["0.9 - sqrt(2 - p) - 1/sqrt(2 - p)", 1, 0, 0]
    - [0, -2, 1, 0]
    - [0, 0, -2, 1]
    - [0, 0, 0, -2]
  B: [[0], [0], [0], [1]]
  C: [[1, 0, 0, 0]]
  D: [[0]]
  Bw: [[1], [0], [0], [0]]
  Dw: [[0]]
design:
  method: gains
  gains:
    - [[0, 0, 0, 0]]
    - [[0, 0, 0, 0]]
    - [[0, 0, 0, 0]]
    - [[0, 0, 0, 0]]
