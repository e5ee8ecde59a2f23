# Prudhomme & Diehl (2020), Section 6.1, Table 3 and Figs. 10-11: quartic solution, delta-convergence, m = 2.
# This is the deck `make demo` runs.
problem: bar
bar:
  method: vhm
  m: 2
  horizon: 0.5
  load: "x^2"
  left:  {type: dirichlet, value: 0}
  right: {type: neumann, value: 1}
exact: "x*(16-x^3)/12"
study:
  vary: horizon
  values: [0.5, 0.25, 0.125, 0.0625]
  methods: [llem, edm, vhm]
output: {dir: out/bar-quartic-delta-convergence}
