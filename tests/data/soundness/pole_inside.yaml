name: pole_inside
# d(R,E) = (R-p)(E-q) - delta is -1e-28 at the corner (R,E) = (0.7, 0.3) and > 0 at the
# other three vertices: A has a pole inside the box.
constants: {p: "481036313167229063201470067/687194767360000000000000000", q: "824633648890087474058147443/2748779069440000000000000000", delta: "91347754140955009/100000000000000000000000000000000", s: "1/10**30"}
parameters:
  R: [0.7, 0.7000001]
  E: [0.3, 0.3000001]
states: [x]
inputs: [u]
model:
  A: [["-((R-p)*(E-q) - delta - s)/((R-p)*(E-q) - delta)"]]
  B: [[1]]
design: {method: gains, gains: [[[0]], [[0]], [[0]], [[0]]]}
