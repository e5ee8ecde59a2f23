# Prudhomme & Diehl (2020), Section 6.1, Table 1 and Fig. 8: quadratic solution, delta-convergence with m = 2.
problem: bar
bar:
  length: 1.0
  EA: 1.0
  method: edm                # the study below runs every method of Table 1
  m: 2                       # delta = 2h; n = m * length / delta is derived per run
  horizon: 0.5
  load: "1"                  # f_b(x) = 1
  left:  {type: dirichlet, value: 0}
  right: {type: neumann, value: 1}   # EA u'(1) = g = 1
exact: "x*(4-x)/2"
error: {metric: relative, from: "1", to: "n"}   # the paper's E_n, max over i = 1..n
study:
  vary: horizon
  values: [0.5, 0.25, 0.125, 0.0625]
  methods: [llem, edm, vhm]
output: {dir: out/bar-quadratic-delta-convergence}
