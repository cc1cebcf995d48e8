# @package _global_
# Solve one routing instance file and write plan.json into the run directory:
#   embodied experiment=route instance=conf/instances/fig3_1.json [task_planner=cpsat_flow] [time_limit=5]
#   embodied -m experiment=route instance=conf/instances/w7_c3.json,conf/instances/w20_c3_cap7.json
# Without task_planner= the fastest exact planner (hybrid: subset DP, else the CP-SAT circuit) solves it.
defaults:
  - override /task_planner: hybrid
  - override /runner: route
name: route
instance: ???
time_limit: 10
runner: {instance: "${oc.select:instance,''}", time_limit: "${time_limit}"}
