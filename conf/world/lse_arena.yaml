# A small laboratory arena (4 x 3 m), a real ROS map_server occupancy grid
# (plugins/worlds/maps/README.md, BSD licence). Start poses are drawn in its free space.
defaults:
  - base_batched
  - _self_
plugin: ${.engine}
name: lse_arena
start: random
clearance: 0.05
arena:
  map: lse_arena.yaml
