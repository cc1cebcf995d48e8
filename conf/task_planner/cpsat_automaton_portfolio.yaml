# Beyond the thesis: the automaton model searched by CP-SAT's own heuristics from the greedy hint
# instead of the thesis' min-dom branching.
defaults:
  - base_cpsat_automaton
  - _self_
plugin: cpsat_automaton
search: portfolio
