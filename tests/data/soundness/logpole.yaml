name: logpole
parameters: {R: [0, "1/3"]}
scheduling: {rho: "log(1/3 - R)"}
states: [x]
inputs: [u]
model:
  A: [["-1 + log(1/3 - R)/100"]]
  B: [[1]]
design: {method: gains, gains: [[[0]], [[0]]]}
