# The bar of the foundation issue solved by the EDM (odd extension, Dirichlet at both ends) on nodes x_i = i h,
# i = 0..n, h = 1/32, m = 2 (delta = 1/16), EA = 1, load f_b = x^2. Compared with deck.yaml / deck-trapezoid.yaml
# (FCBM steady solve on the same nodes) by tools/steady_bar_compare.sh.
problem: bar
bar:
  method: edm
  m: 2
  n: 32
  length: 1
  EA: 1
  load: "x^2"
  left:  {type: dirichlet, value: 0}
  right: {type: dirichlet, value: 0.5}
output: {dir: out/diffusion-1d-steady-bar/bar}
