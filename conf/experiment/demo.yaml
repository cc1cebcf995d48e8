# @package _global_
# `make run`: a Braitenberg E-puck in the E-puck training maze (thesis Fig. 1.5), 800 steps of 32 ms;
# writes metrics.json and figures/trajectory.png (runner.gif=true adds figures/episode.gif).
#   embodied experiment=demo world.engine=box2d      the same run on the Box2D engine
#   embodied experiment=demo world=epuck_test_maze   another arena
#   embodied experiment=demo +robot.sensors.ground={plugin:ground}   any registered sensor, by config alone
#   embodied experiment=demo runner.params=best.npy   the controller's parameters from a file
defaults:
  - override /robot: epuck
  - override /world: epuck_training_maze
  - override /controller: braitenberg
  - override /runner: simulate
name: demo
