# Large neighbourhood search (thesis 3.2.3) over a CP-SAT model (inner: cpsat_flow by default;
# cpsat_automaton or cpsat_circuit, with their parameters: task_planner.inner.num_workers=2).
# Schema defaults (plugins/task_planners/lns.py): path_length 5 arcs and slice_s 1 s per repair (as in
# the thesis), temperature 0.01 of the first cost, cooling 0.95, diversify true.
defaults:
  - base_lns
  - _self_
plugin: lns
