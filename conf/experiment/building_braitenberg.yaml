# @package _global_
# A Braitenberg vehicle in the building arena (the Willow Garage map, a Pioneer-2 on 8 laser sectors); writes figures/trajectory.png.
defaults:
  - override /robot: pioneer2
  - override /world: building
  - override /controller: braitenberg_laser
  - override /runner: simulate
name: building_braitenberg
runner:
  steps: 1500
  inputs: [laser]
  preprocess:   # the 180 beams as closeness (1 at contact, 0 beyond 1.5 m), nearest per 22.5-degree sector
    - {plugin: proximity, range: 1.5}
    - {plugin: pairing, sectors: 8, reduce: max}
