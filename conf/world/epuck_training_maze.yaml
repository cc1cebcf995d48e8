# E-puck training maze, 100 x 60 cm (thesis section 1.4, Fig. 1.5 left), with three hidden reward
# zones the robot cannot sense, and two start poses at opposite ends of the maze.
# The thesis gives only the size; the walls are ours, drawn so that what it reports is possible:
# - An S of two inner walls, point-symmetric about the centre, as are the starts and the zones: a
#   controller meets the same maze in both trials (a half turn keeps left and right, so the thesis'
#   left-hand wall follower would do; ours evolve to drive straight and turn off the walls). The
#   earlier drawing, a serpentine of three walls with 30 cm wide end chambers, left a robot out of
#   sensor range at the start: evolved robots took 300-535 steps to the first zone 40 cm away and none
#   reached all three from the bottom-left start in 800 steps (1.64 m at the quantised top speed,
#   500 steps/s = 6.4 cm/s, x 25.6 s): 0 of 10 runs successful, 0 of 4 with mutation probability 0.5.
# - Walls 2 cm thick (boxes): the IR cones miss the end of a zero-width wall, so a robot rounding it
#   stuck there commanding full speed unpenalised (i ~ 0) and the GA kept such controllers (this S
#   with zero-width walls, 4 runs: 1 successful, 3 pinned at a wall end for 220-300 steps; 2 cm: 3).
# - The zones lie on the route between the ends, in point-symmetric pairs: by the first wall's end
#   and by the second's (where a robot from either end passes them, one early in its trial and one
#   late) and in the middle corridor. The shortest tour from either start is 73 cm (planner, 4.5 cm
#   clearance), 44 % of the budget; evolved robots mostly finish it by step ~550. Zones spanning the gaps
#   (at the wall ends' x) were tried too: robots that cut the corner diagonally missed one in 14 % of
#   fresh-noise re-evaluations (8/10 runs successful against 10/10 here).
# - Starts 8 cm from the top-left and bottom-right corners, facing along the wall: the left sensors
#   feel that wall from the first step (a robot that sees nothing only turns, thesis Appendix 2).
# The rest is the schema's defaults (plugins/worlds WorldConfig): engine batched (world.engine=box2d
# switches it), dt 32 ms (thesis 1.4: one step took 32 ms), collision stop, start listed (trial j
# starts at start pose j).
defaults:
  - base_batched
  - _self_
plugin: ${.engine}
name: epuck_training_maze
arena:
  units: cm
  size: [100, 60]
  note: walls drawn to allow what Fig. 1.5 (left) reports; the thesis gives only the size
  boxes:               # [x, y, w, h]: the two inner walls, 2 cm thick, leaving 20 cm gaps
    - [39, 0, 2, 40]   # from the bottom wall, gap at the top
    - [59, 20, 2, 40]  # from the top wall, gap at the bottom
  zones:               # hidden reward zones (not on the floor: no sensor sees them)
    - {name: zone1, center: [37, 47], radius: 7}   # left of the first wall's end, on the top-wall run
    - {name: zone2, center: [50, 30], radius: 7}   # the middle corridor
    - {name: zone3, center: [63, 13], radius: 7}   # right of the second wall's end, on the bottom-wall run
  start_poses:
    - [8, 52, 0]       # the left end, heading east along the top wall
    - [92, 8, 180]     # the right end, heading west along the bottom wall
