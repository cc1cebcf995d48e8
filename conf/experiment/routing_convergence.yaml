# @package _global_
# Thesis Fig. 3.5: route length over time on one 7 + 3 instance (cap 3), one job per planner;
# `embodied -m experiment=routing_convergence` (the DP optimum is drawn for reference).
defaults:
  - override /task_planner: cpsat_flow
  - override /runner: routing_convergence
name: routing_convergence
runner: {n_wastes: 7, n_collectors: 3, cap: 3, instance_seed: 7, time_limit: 20}
hydra:
  sweeper:
    params:
      task_planner: cpsat_flow,cpsat_automaton,cpsat_circuit,minizinc_flow,minizinc_automaton,lns
