# A hostile expression: the safe parser must reject it (exit 2) and never run it.
# If it ran, it would create the file named below in the working folder.
name: hostile
parameters:
  theta: [1, 3]
states: [z, z_dot]
inputs: [u]
model:
  A: [[0, 1], ["__import__('os').system('touch LPVTOOL_PWNED')", -1]]
  B: [[0], [1]]
design:
  method: place
  poles: [-1, -1]
