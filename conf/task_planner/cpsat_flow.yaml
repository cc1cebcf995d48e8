# CP-SAT: the thesis' network-flow model (eq. 3.1-3.12), lazy sub-tour cuts.
# Schema defaults (plugins/task_planners/cpsat_base.py): num_workers 1 (deterministic up to the time
# limit), resolution 1e5 (the longest arc in integer units), log false (CP-SAT's search log).
defaults:
  - base_cpsat_flow
  - _self_
plugin: cpsat_flow
