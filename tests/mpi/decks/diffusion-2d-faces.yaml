# MPI test deck: 2D linear diffusion with local face conditions on every side of Omega and on a box cutout, so that
# at P = 2 and 4 ranks some fictitious nodes read mirror values held by the neighbouring slab (halo exchange).
problem: diffusion
diffusivity: 1
horizon: 0.15
kernel: {type: conic, c: 12/(pi*delta^4)}
domain:
  omega: {lo: [0, 0], hi: [1, 1]}
  cutouts:
    - shape: box
      lo: [0.4, 0.45]
      hi: [0.6, 0.55]
      boundary:
        x-: {type: neumann, value: 0}
        x+: {type: neumann, value: 0}
        y-: {type: dirichlet, value: 0.5}
        y+: {type: neumann, value: 0.1}
boundary:
  x-: {type: dirichlet, value: y}
  x+: {type: neumann, value: 0}
  y-: {type: dirichlet, value: sin(pi*x)*t}
  y+: {type: neumann, value: 1}
discretization: {cells: [24, 24], planner: estimate}
time: {t_final: 0.1, integrator: euler}
initial: x*(1-x)*y
source: x*y*exp(-t)
probes: [[0.5, 0.2], [0.1, 0.9]]
output: {dir: out/faces, every: 5}
