# Six parameters, four states, B varying: the Bernstein target of issue 10 (goal 4:
# q = 6, n = 4, varying B, `--grid 0`, under 60 s CPU). docs/benchmarks.md, "Scale".
name: q6_varying_b
parameters:
  p0: [0, 1]
  p1: [0, 1]
  p2: [0, 1]
  p3: [0, 1]
  p4: [0, 1]
  p5: [0, 1]
states: [x1, x2, x3, x4]
inputs: [u]
model:
  A: [[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1],
      ["-1 - p0/10 - p1/10", "-4 - p2/10 - p3/50", "-6 - p4/10", "-4 - p5/50"]]
  B: [[0], [0], [0], ["1 + p0/10 + p5/10"]]
  Bw: [[0], [0], [0], [1]]
  C: [[1, 0, 0, 0]]
design: {method: lqr}
