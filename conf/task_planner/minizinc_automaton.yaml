# MiniZinc + Gecode: the thesis' automaton model (needs `apt-get install minizinc`).
plugin: minizinc_automaton
resolution: 100000
