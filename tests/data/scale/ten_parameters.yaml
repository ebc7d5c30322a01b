# Ten parameters, two states, B constant: 1,024 vertex LMIs (tests/test_scale.py,
# tests/test_frozen_peak_scale.py). A depends affinely on every parameter.
name: ten
parameters:
  p0: [0, 1]
  p1: [0, 1]
  p2: [0, 1]
  p3: [0, 1]
  p4: [0, 1]
  p5: [0, 1]
  p6: [0, 1]
  p7: [0, 1]
  p8: [0, 1]
  p9: [0, 1]
states: [x1, x2]
inputs: [u]
model:
  A: [[0, 1], ["-1 - p0 - p1 - p2 - p3 - p4 - p5 - p6 - p7 - p8 - p9/10", "-1"]]
  B: [[0], [1]]
  Bw: [[0], [1]]
  C: [[1, 0]]
design: {method: lqr}
