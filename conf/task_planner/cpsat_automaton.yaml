# CP-SAT: the thesis' finite-state-automaton model (eq. 3.13-3.22), greedy first solution, then branch
# and bound by the thesis' min-dom search alone (3.2.2; CP-SAT follows only that strategy).
# Schema defaults (plugins/task_planners/cpsat_base.py): search thesis (portfolio: CP-SAT's own search,
# the option cpsat_automaton_portfolio), num_workers 1, resolution 1e5, log false.
defaults:
  - base_cpsat_automaton
  - _self_
plugin: cpsat_automaton
