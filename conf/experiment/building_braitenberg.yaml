# @package _global_
# A Braitenberg vehicle in the building arena (the Willow Garage map, a Pioneer-2 on 8 laser beams); writes figures/trajectory.png.
defaults:
  - override /robot: pioneer2
  - override /world: building
  - override /controller: braitenberg_laser
  - override /runner: simulate
name: building_braitenberg
runner:
  steps: 1500
  inputs: [laser]
  preprocess:   # 8 of the 180 beams (-75, -45, -25, -10, 10, 25, 45, 75 deg), range -> closeness
    - {plugin: pairing, groups: [[15], [45], [65], [80], [99], [114], [134], [164]]}
    - {plugin: proximity, range: 1.5}
