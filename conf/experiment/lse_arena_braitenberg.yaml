# @package _global_
# A Braitenberg vehicle in the lse_arena arena (a real ROS map); writes figures/trajectory.png.
defaults:
  - override /robot: epuck
  - override /world: lse_arena
  - override /controller: braitenberg
  - override /runner: simulate
name: lse_arena_braitenberg

