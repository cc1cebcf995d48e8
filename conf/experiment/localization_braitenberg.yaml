# @package _global_
# A Braitenberg vehicle in the localization_arena arena (thesis Fig. 2.5); writes figures/trajectory.png.
defaults:
  - override /robot: epuck
  - override /world: localization_arena
  - override /controller: braitenberg
  - override /runner: simulate
name: localization_braitenberg

