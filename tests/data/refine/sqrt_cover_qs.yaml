name: sqrt_cover_qs
description: >-
  The covering example with less damping: on the true curve the first entry is
  1.05 − (s + 1/s) ≤ −0.95, but the covering box of (s, 1/s) holds points where it is
  +0.03, so today's covering cannot even prove quadratic stability; cells of p can.
parameters:
  p: [0, 1.9]
states: [x1, x2, x3, x4]
inputs: [u]
outputs: [z]
disturbances: [w]
model:
  A:
    - ["1.05 - sqrt(2 - p) - 1/sqrt(2 - p)", 1, 0, 0]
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
