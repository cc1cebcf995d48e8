# @package _global_
# Thesis 3.3.3: the automaton model with and without LNS on 40 + 3 (cap 7), besides the fastest exact
# planner, each given the thesis' "2 minutes runtime" (runner.time_limit 120 s; `runner.time_limit=1` for a
# quick look); `embodied -m experiment=routing_large`. To show the scale, run it again on 100 + 5 (cap 10):
# add `runner.n_wastes=100 runner.n_collectors=5 runner.cap=10`.
defaults:
  - override /task_planner: cpsat_automaton
  - override /runner: routing_large
name: routing_large
runner: {n_wastes: 40, n_collectors: 3, cap: 7, instance_seed: 0, time_limit: 120, oracle_max_wastes: 0}
hydra:
  sweeper:
    params:
      task_planner: cpsat_automaton,lns_automaton,hybrid
      runner.instance_seed: range(5)
