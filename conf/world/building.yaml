# A building for the Pioneer-2 (thesis section 2.6): the Willow Garage office floor, a real ROS
# map_server occupancy grid (58.25 x 47.25 m at 5 cm; plugins/worlds/maps/README.md, BSD licence).
# Unknown cells count as walls.
defaults:
  - base_batched
  - _self_
plugin: ${.engine}
name: building
dt: 0.1
arena:
  map: willow-full-0.05.yaml
  unknown: occupied
  units: m
  start_poses:
    - [22.0, 17.4, 0]
