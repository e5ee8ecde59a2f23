# Prudhomme & Diehl (2020), Section 6.2, Table 4 and Figs. 13-15: EDM without correction, with the analytical
# factor of eqs. 18-19 (EDM I) and with the numerical factor 8/7 (EDM II), quartic solution, m = 2.
problem: bar
bar:
  method: edm
  m: 2
  n: 16
  load: "x^2"
  left:  {type: dirichlet, value: 0}
  right: {type: neumann, value: 1}
exact: "x*(16-x^3)/12"
study:
  vary: n
  values: [16, 32, 64, 128]
  methods: [edm, edm1, edm2]
output: {dir: out/bar-edm-correction}
