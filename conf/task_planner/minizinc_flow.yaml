# MiniZinc + Gecode: the thesis' network-flow model searched as 3.2.1 states (needs `apt-get install
# minizinc`); resolution 1e5.
defaults:
  - base_minizinc_flow
  - _self_
plugin: minizinc_flow
