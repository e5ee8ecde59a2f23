# Prudhomme & Diehl (2020), Section 6.1, Table 2 and Fig. 9: cubic solution, delta-convergence with m = 2.
# The printed LLEM and VHM columns exclude x = 1 from the maximum (i = 1..n-1): that is `error.to: n-1`.
# Over i = 1..n (summary key max_relative_error, the stated definition) LLEM and VHM give exactly h^2/4.
problem: bar
bar:
  method: edm
  m: 2
  horizon: 0.5
  load: "x"
  left:  {type: dirichlet, value: 0}
  right: {type: neumann, value: 1}
exact: "x*(3-x)*(3+x)/6"
error: {metric: relative, from: "1", to: "n-1"}   # the authors' convention for this table
study:
  vary: horizon
  values: [0.5, 0.25, 0.125, 0.0625]
  methods: [llem, edm, vhm]
output: {dir: out/bar-cubic-delta-convergence}
