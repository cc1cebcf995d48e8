# CP-SAT: the thesis' network-flow model (eq. 3.1-3.12), lazy sub-tour cuts, searched as 3.2.1 states
# (each edge at 1 first: the nearest waste, else the nearest collector; CP-SAT follows only that order).
# Schema defaults (plugins/task_planners/cpsat_base.py): search thesis (portfolio: CP-SAT's own search,
# the option cpsat_flow_portfolio), num_workers 1 (deterministic up to the time limit), resolution 1e5
# (the longest arc in integer units), log false (CP-SAT's search log).
defaults:
  - base_cpsat_flow
  - _self_
plugin: cpsat_flow
