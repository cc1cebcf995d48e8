# @package _global_
# Thesis 2.6 (Figs. 2.8-2.10): the Pioneer-2 with its 180-degree laser in the Willow Garage building
# localizes from an unknown start (global MCL on the laser likelihood field, KLD-adaptive: many particles
# while lost, few once localized), then drives to each goal down the value-iteration planner's field, the
# laser Braitenberg layer avoiding what comes within 0.6 m. Goals: free places ~20 m apart along the
# building's corridors (picked on the map; any [[x, y], ...] via runner.goals).
defaults:
  - override /robot: pioneer2
  - override /world: building
  - override /localizer: mcl_laser
  - override /planner: value_iteration_pioneer
  - override /runner: navigate
name: pioneer_building
runner:
  goals: [[39.2, 18.1], [46.3, 33.8]]
  steps: 3000
