# @package _global_
# Thesis Fig. 3.6: 50 instances of 20 wastes + 3 collectors (cap 7), pure CP (network flow) versus
# LNS over the same model (path of 5 arcs, 1 s repairs); `embodied -m experiment=routing_lns`.
defaults:
  - override /task_planner: cpsat_flow
  - override /runner: routing_lns
name: routing_lns
runner: {n_wastes: 20, n_collectors: 3, cap: 7, instance_seed: 0, time_limit: 30, oracle_max_wastes: 0}
hydra:
  sweeper:
    params:
      task_planner: cpsat_flow,lns
      runner.instance_seed: range(50)
