# @package _global_
# A Braitenberg vehicle in the epuck_test_maze arena (thesis Fig. 1.5 right); writes figures/trajectory.png.
defaults:
  - override /robot: epuck
  - override /world: epuck_test_maze
  - override /controller: braitenberg
  - override /runner: simulate
name: epuck_test_maze_braitenberg

