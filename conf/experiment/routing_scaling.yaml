# @package _global_
# Thesis Fig. 3.4 / 3.7 / 3.8: seconds to prove optimality over wastes x collectors (cap 3), 15
# instances per size, for the network-flow and the automaton model; `embodied -m experiment=routing_scaling`.
# An instance not proven within runner.time_limit seconds is a timeout (shown as such in the figures).
# Each model is searched as the thesis states (task_planner.search: thesis, both options' schema
# default): the flow model's edges at 1 first in the nearest-waste order, the automaton's Node
# variables by min-dom. The thesis ran the flow model on Choco and the automaton on SICStus; here both
# run on CP-SAT, so the difference is the formulation's alone. CP-SAT's own search instead (a variant):
# add `task_planner.search=portfolio`; the same on Gecode: `task_planner=minizinc_flow,minizinc_automaton`.
defaults:
  - override /task_planner: cpsat_flow
  - override /runner: routing_scaling
name: routing_scaling
runner: {n_wastes: 5, n_collectors: 3, cap: 3, instances: 15, time_limit: 10}
hydra:
  sweeper:
    params:
      task_planner: cpsat_flow,cpsat_automaton
      runner.n_collectors: 1,2,3,4,5
      runner.n_wastes: 2,3,4,5,6,7,8
