# MiniZinc + Gecode: the thesis' network-flow model (needs `apt-get install minizinc`).
plugin: minizinc_flow
resolution: 100000
