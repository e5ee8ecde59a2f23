# Prudhomme & Diehl (2020), Section 6.3, Table 5 and Fig. 16: VHM m-convergence at delta = 0.25, h = delta/m.
# The printed numbers come from a load that sets delta_v = delta/2 at x_1 and x_{n-1} and delta at every other
# node (right only for m = 2). deck-eq37.yaml is the same study with eq. 37's delta_v.
problem: bar
bar:
  method: vhm
  horizon: 0.25
  m: 2
  load: "x^2 + (((i == 1) || (i == n-1)) ? delta/2 : delta)^2/12"
  left:  {type: dirichlet, value: 0}
  right: {type: neumann, value: 1}
exact: "x*(16-x^3)/12"
study:
  vary: m
  values: [2, 4, 8, 16, 32]
output: {dir: out/bar-quartic-m-convergence-delta-0.25}
