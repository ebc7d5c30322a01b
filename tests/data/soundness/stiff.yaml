name: stiff
parameters: {r: [0, 1e12]}
states: [x]
inputs: [u]
model:
  A: [["-1 - r"]]
  B: [[1]]
design: {method: gains, gains: [[[0]], [[0]]]}
