# Section 5.3 (Figs. 10-12) on a quarter of the cube: examples/diffusion-3d-cube-cutout with its two symmetry planes
# x = 0 and y = 0 as zero-flux Neumann faces. The data (faces, penny cutout, u0 = 0) are even in x and y and the planes
# lie on node layers of the full deck's grid, so the nearest mirror reflects nodes onto nodes and this run is the full
# run's discrete solution on x, y >= 0 to round-off (tests/regression/test_symmetry.cpp), at about a third of its FFT
# points. The periodic box keeps the full deck's nodes: box lo = -1.1 + 14 h with h = 2.2/32 (the full box [-1.1, 1.1]
# on 32 cells); any multiple of [20, 20, 32] cells keeps them (128^3 equivalent: [80, 80, 128]).
problem: diffusion
diffusivity: 10
horizon: 0.1
kernel:
  type: inverse_square     # 9 / (2 pi delta^3 |xi|^2), mu(0) = 0
  normalize: continuum
domain:
  omega: {lo: [0, 0, -1], hi: [1, 1, 1]}
  box: {lo: [-0.1375, -0.1375, -1.1], hi: [1.2375, 1.2375, 1.1]}
  cutouts:
    - shape: cylinder      # crosses the symmetry planes x = 0 and y = 0, symmetric about both
      center: [0, 0, 0]
      radius: 0.7
      half_length: 0.1
      axis: z
      boundary:
        top: {type: neumann, value: 0}
        bottom: {type: neumann, value: 0}
boundary:
  mirror: nearest
  x-: {type: neumann, value: 0}   # symmetry plane
  x+: {type: neumann, value: 0}
  y-: {type: neumann, value: 0}   # symmetry plane
  y+: {type: neumann, value: 0}
  z-: {type: dirichlet, value: 0}
  z+: {type: dirichlet, value: 1}
discretization:
  cells: [20, 20, 32]
  operator: fft
constraint:
  method: ec
time:
  dt: auto
  t_final: 0.1
  integrator: euler
initial: 0
probes: [[0, 0, 0.5], [0, 0, -0.5], [0.9, 0, 0], [0, 0, 0.15], [0, 0, -0.15]]
reference: null
output:
  dir: out/diffusion-3d-cube-cutout-quarter
  every: 100
