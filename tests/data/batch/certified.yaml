# A copy of specs/mass_spring.yaml (certified).
# Source: "LPV control for LPV systems: A vertex design approach", Example 1,
# eq. (15): a damped mass-spring system whose spring coefficient theta varies.
# The paper's gains (16), K_1 = [m-1, 2m-b] and K_2 = [m-3, 2m-b], place the
# poles of both vertex closed loops at -1, -1 (characteristic polynomial
# s^2 + 2s + 1, eq. (17)); this spec asks for the same placement.
name: mass_spring
description: Damped mass-spring system (paper, Example 1, eq. 15)

constants:
  m: 2        # mass (numeric value chosen here; the paper keeps m symbolic)
  b: 0.5      # viscous friction coefficient (likewise)

parameters:
  theta: [1, 3]   # spring coefficient

states: [z, z_dot]    # position of the mass and its velocity
inputs: [u]           # external force on the mass

model:
  A: [[0, 1], ["-theta/m", "-b/m"]]
  B: [[0], ["1/m"]]

design:
  method: place
  poles: [-1, -1]     # s^2 + 2s + 1 at every vertex, as K_1, K_2 of eq. (16)
