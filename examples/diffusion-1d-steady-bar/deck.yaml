# Steady FCBM route to the bar statics of bar.yaml (issue 6): L u + r = 0 with mu = kappa/|xi|, kappa = 2 EA/delta^2
# (EA = 1, nu = 1), r = the bar load, Dirichlet u(0) = 0, u(1) = 0.5 through fictitious nodes (the interpolating mirror is
# the odd extension u(-s) = 2 u_b - u(s), as in the EDM). Box nodes x_i = -0.25 + i/32 coincide with the bar's nodes.
# Omega is [1e-10, 1 - 1e-10] so that the end nodes x = 0 and x = 1 are Gamma nodes (value = the Dirichlet data up to
# O(1e-10)), as the bar's prescribed end values; with Omega = [0, 1] they would be unknowns of the FCBM equation.
# One-point quadrature (FCBM): the node at |xi| = delta gets the full weight kappa h/delta; see deck-trapezoid.yaml.
problem: diffusion
diffusivity: 1
horizon: 0.0625
kernel:
  type: expression
  mu: "2/(delta^2*r)"      # mu(0) = 0 (singular kernel)
domain:
  omega: {lo: [1e-10], hi: [0.9999999999]}
  box: {lo: [-0.25], hi: [1.25]}
boundary:
  mirror: interpolate
  x-: {type: dirichlet, value: 0}
  x+: {type: dirichlet, value: 0.5}
discretization:
  cells: [48]
  operator: fft
constraint:
  method: ec
time:
  mode: steady
source: "x^2"
output:
  dir: out/diffusion-1d-steady-bar/fcbm
