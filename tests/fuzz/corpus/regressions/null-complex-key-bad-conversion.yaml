problem: bar
bar:
  method: edm
  m: 2 
  horizon: .5
  load: "1"
  left: {type: dirichlet,value: 0}
  right: {type: neumann,value: 1}
? :