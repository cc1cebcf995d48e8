# @package _global_
# Thesis 3.3.3: the automaton model with and without LNS on 40 + 3 (cap 7), and on 100 + 5 (cap 10)
# to show the scale, besides the fastest exact planner; `embodied -m experiment=routing_large`.
defaults:
  - override /task_planner: cpsat_automaton
  - override /runner: routing_large
name: routing_large
runner: {n_wastes: 40, n_collectors: 3, cap: 7, instance_seed: 0, time_limit: 30, oracle_max_wastes: 0}
hydra:
  sweeper:
    params:
      task_planner: cpsat_automaton,lns_automaton,hybrid
      runner.instance_seed: range(5)
