# E-puck test maze, 110 x 100 cm (thesis section 1.4, Fig. 1.5 right): "a more complex (previously
# unseen) environment". The walls are drawn to resemble the figure, not measured from it. Its zones
# measure how far a robot gets. The shortest tour through all three is 236 cm from the first start and
# 157 cm from the second (a grid search with 3.6 cm clearance; the first zone lies behind an 8 cm
# gap), and experiment 1's 800 steps cover 164 cm at the top speed: the first trial cannot enter them all.
defaults:
  - base_batched
  - _self_
plugin: ${.engine}
name: epuck_test_maze
arena:
  units: cm
  size: [110, 100]
  note: walls drawn to resemble Fig. 1.5 (right); the thesis gives only the size
  boxes:               # [x, y, w, h]: walls 2 cm thick, as in the training maze (an IR cone misses
                       # the end of a zero-width wall); the last one is the 12 cm block
    - [24, 0, 2, 63]
    - [24, 61, 25, 2]
    - [0, 81, 41, 2]
    - [49, 79, 2, 21]
    - [49, 19, 2, 20]
    - [49, 37, 30, 2]
    - [77, 37, 2, 26]
    - [67, 79, 26, 2]
    - [91, 61, 2, 20]
    - [87, 0, 2, 23]
    - [60, 10, 12, 12]
  zones:
    - {name: zone1, center: [12, 92], radius: 6}
    - {name: zone2, center: [63, 50], radius: 7}
    - {name: zone3, center: [100, 40], radius: 7}
  start_poses:
    - [12, 10, 90]
    - [100, 90, 225]
