problem: diffusion
diffusivity: 2
horizon: 2
kernel:
 type: conic
domain:
 omega: {lo: [-1],hi: [1]}
boundary:
  x-: {type: dirichlet,value: 1}
  x+: {type: dirichlet,value: 1}
discretization:
 cells: [52]
time: .