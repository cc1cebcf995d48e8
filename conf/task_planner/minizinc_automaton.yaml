# MiniZinc + Gecode: the thesis' automaton model, min-dom search (needs `apt-get install minizinc`); resolution 1e5.
defaults:
  - base_minizinc_automaton
  - _self_
plugin: minizinc_automaton
