# Prudhomme & Diehl (2020), Section 6.4, Table 8 under the text's definitions: u(0) = 0 and
# E_n = max over i = 1..n of |u(x_i) - u_i| (eq. 43 exact solution, eps = 0.01, m = 2).
problem: bar
bar:
  method: vhm
  m: 2
  n: 512
  load: "exp(-(1-x)/0.01)/(0.01^2*(1-exp(-1/0.01)))"
  left:  {type: dirichlet, value: 0}
  right: {type: neumann, value: "1 - 1/(0.01*(1-exp(-1/0.01)))"}
exact: "x - (exp(-(1-x)/0.01) - exp(-1/0.01))/(1-exp(-1/0.01))"
error: {metric: absolute, from: "1", to: "n"}
study:
  vary: n
  values: [512, 1024, 2048, 4096, 8192]
  methods: [llem, vhm]
output: {dir: out/bar-steep-gradient-eps-0.01-stated}
