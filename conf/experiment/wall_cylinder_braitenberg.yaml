# @package _global_
# A Braitenberg vehicle in the wall_cylinder_arena arena (thesis section 1.6); writes figures/trajectory.png.
defaults:
  - override /robot: khepera
  - override /world: wall_cylinder_arena
  - override /controller: braitenberg_khepera
  - override /runner: simulate
name: wall_cylinder_braitenberg

