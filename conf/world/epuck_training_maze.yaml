# E-puck training maze, 100 x 60 cm (thesis section 1.4, Fig. 1.5 left), with three hidden reward
# zones the robot cannot sense, and two start poses at opposite ends of the maze.
# The thesis does not give the walls: these are drawn to resemble the figure (a corridor maze with
# three inner walls), not measured from it. The zones lie where a wall follower passes within 800
# steps from either end: at the quantised top speed (500 steps/s = 6.4 cm/s) 800 steps of 32 ms cover
# 1.64 m, and evolved robots, weaving along the walls, cover about 1.45 m; an earlier drawing put the
# third zone 1.9 m down the serpentine path, where no controller could reach it in time. The rest is the schema's defaults (plugins/worlds WorldConfig):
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
    - [30, 0, 30, 32]
    - [52, 60, 52, 28]
    - [70, 0, 70, 32]
  zones:               # hidden reward zones (not on the floor: no sensor sees them)
    - {name: zone1, center: [41, 42], radius: 7}
    - {name: zone2, center: [61, 18], radius: 7}
    - {name: zone3, center: [62, 46], radius: 7}
  start_poses:
    - [10, 10, 90]
    - [90, 50, 180]
