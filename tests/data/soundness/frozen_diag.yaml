name: frozen_miss
parameters: {r: [0, 1]}
states: [x1, x2]
inputs: [u]
model:
  A: [["-10**13", 0], [0, "1 + r"]]
  B: [[0], [0]]
design: {method: gains, gains: [[[0, 0]], [[0, 0]]]}
