# A small laboratory arena (4 x 3 m), a real ROS map_server occupancy grid
# (plugins/worlds/maps/README.md, BSD licence). Start poses are drawn in its free space.
plugin: ${.engine}
engine: batched
name: lse_arena
dt: 0.032
collision: stop
start: random
clearance: 0.05
arena:
  map: lse_arena.yaml
