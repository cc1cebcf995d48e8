# E-puck training maze, 100 x 60 cm (thesis section 1.4, Fig. 1.5 left), with three hidden reward
# zones the robot cannot sense, and two start poses at opposite ends of the maze.
# The thesis does not give the walls: these are drawn to resemble the figure (a corridor maze with
# three inner walls), not measured from it. The rest is the schema's defaults (plugins/worlds WorldConfig):
# engine batched (world.engine=box2d switches it), dt 32 ms (thesis 1.4: one step took 32 ms),
# collision stop, start listed (trial j starts at start pose j: the two ends).
defaults:
  - base_batched
  - _self_
plugin: ${.engine}
name: epuck_training_maze
arena:
  units: cm
  size: [100, 60]
  note: walls drawn to resemble Fig. 1.5 (left); the thesis gives only the size
  walls:
    - [30, 0, 30, 38]
    - [55, 60, 55, 22]
    - [78, 0, 78, 36]
    - [0, 38, 14, 38]
  zones:               # hidden reward zones (not on the floor: no sensor sees them)
    - {name: zone1, center: [42, 12], radius: 7}
    - {name: zone2, center: [66, 48], radius: 7}
    - {name: zone3, center: [89, 12], radius: 7}
  start_poses:
    - [10, 10, 90]
    - [90, 50, 180]
