# @package _global_
# A Braitenberg vehicle in the khepera_test_arena arena (thesis Fig. 1.9 right); writes figures/trajectory.png.
defaults:
  - override /robot: khepera
  - override /world: khepera_test_arena
  - override /controller: braitenberg_khepera
  - override /runner: simulate
name: khepera_test_arena_braitenberg

