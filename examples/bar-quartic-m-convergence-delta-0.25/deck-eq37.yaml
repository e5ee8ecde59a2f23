# Prudhomme & Diehl (2020), Section 6.3, Table 5 and Fig. 16: VHM m-convergence at delta = 0.25, h = delta/m.
# The stated definition: the peridynamic load with eq. 37's delta_v at every node.
problem: bar
bar:
  method: vhm
  horizon: 0.25
  m: 2
  load: "x^2 + delta_v^2/12"      # eq. 37: delta_v = min(x, length - x, delta)
  left:  {type: dirichlet, value: 0}
  right: {type: neumann, value: 1}
exact: "x*(16-x^3)/12"
study:
  vary: m
  values: [2, 4, 8, 16, 32]
output: {dir: out/bar-quartic-m-convergence-delta-0.25-eq37}
