# CP-SAT: the thesis' finite-state-automaton model (eq. 3.13-3.22), min-dom search, greedy first solution.
#   task_planner.fixed_search=true   only the thesis' min-dom search, no CP-SAT portfolio
# Schema defaults (plugins/task_planners/cpsat_base.py): num_workers 1, resolution 1e5, log false.
defaults:
  - base_cpsat_automaton
  - _self_
plugin: cpsat_automaton
