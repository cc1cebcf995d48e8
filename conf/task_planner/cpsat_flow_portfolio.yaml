# Beyond the thesis: the network-flow model searched by CP-SAT's own heuristics (clause learning,
# restarts) from the greedy hint instead of the thesis' edge order.
defaults:
  - base_cpsat_flow
  - _self_
plugin: cpsat_flow
search: portfolio
