# @package _global_
# A Braitenberg vehicle in the khepera_exploration_maze arena (thesis Fig. 1.9 left); writes figures/trajectory.png.
defaults:
  - override /robot: khepera
  - override /world: khepera_exploration_maze
  - override /controller: braitenberg_khepera
  - override /runner: simulate
name: khepera_exploration_braitenberg

