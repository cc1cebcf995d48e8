# CP-SAT: circuit over the wastes with best-collector reload arcs (the fastest exact CP model).
# Schema defaults (plugins/task_planners/cpsat_base.py): num_workers 1 (deterministic up to the time
# limit), resolution 1e5 (the longest arc in integer units), log false (CP-SAT's search log).
defaults:
  - base_cpsat_circuit
  - _self_
plugin: cpsat_circuit
