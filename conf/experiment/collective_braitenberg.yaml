# @package _global_
# A Braitenberg vehicle in the collective_arena arena (thesis Fig. 1.12: three Khepera, robot 0 carries the bulb); writes figures/trajectory.png.
defaults:
  - override /robot: khepera
  - override /world: collective_arena
  - override /controller: braitenberg_khepera
  - override /runner: simulate
name: collective_braitenberg
robot: {light_bulb: [0]}
runner: {n_robots: 3, stop_on_crash: false}
