# Prudhomme & Diehl (2020), Section 6.4, Table 7 and Fig. 19: steep-gradient solution (eq. 43), eps = 0.1,
# LLEM and VHM with m = 2 (delta = 2/n: the table's delta column is misprinted).
# The printed numbers follow the authors' code, not the text: the right end is Neumann, the load vector's
# row 0 holds f_b(0) in a matrix whose Dirichlet row is 1 before the whole matrix is multiplied by the
# paper's factor (so u_0 = f_b(0) / paper_factor), and E_n is |max over i = 1..n-2 of the signed relative
# error (u_i - u(x_i)) / u(x_i)|. deck-stated.yaml is the same study with u_0 = 0 and the stated E_n
# (max over i = 1..n of |u(x_i) - u_i|, summary key max_absolute_error).
problem: bar
bar:
  method: vhm
  m: 2
  n: 32
  load: "exp(-(1-x)/0.1)/(0.1^2*(1-exp(-1/0.1)))"
  left:  {type: dirichlet, value: "exp(-1/0.1)/(0.1^2*(1-exp(-1/0.1))) / paper_factor"}
  right: {type: neumann, value: "1 - 1/(0.1*(1-exp(-1/0.1)))"}   # g = EA u'(1)
exact: "x - (exp(-(1-x)/0.1) - exp(-1/0.1))/(1-exp(-1/0.1))"
error: {metric: signed_relative, from: "1", to: "n-2"}
study:
  vary: n
  values: [32, 64, 128, 256, 512]
  methods: [llem, vhm]
output: {dir: out/bar-steep-gradient-eps-0.1}
