# E-puck test maze, 110 x 100 cm (thesis section 1.4, Fig. 1.5 right): "a more complex (previously
# unseen) environment". The walls are drawn to resemble the figure, not measured from it.
defaults:
  - base_batched
  - _self_
plugin: ${.engine}
name: epuck_test_maze
arena:
  units: cm
  size: [110, 100]
  note: walls drawn to resemble Fig. 1.5 (right); the thesis gives only the size
  walls:
    - [25, 0, 25, 62]
    - [25, 62, 48, 62]
    - [0, 82, 40, 82]
    - [50, 100, 50, 80]
    - [50, 38, 50, 20]
    - [50, 38, 78, 38]
    - [78, 38, 78, 62]
    - [68, 80, 92, 80]
    - [92, 80, 92, 62]
    - [88, 0, 88, 22]
  boxes:
    - [60, 10, 12, 12]
  zones:
    - {name: zone1, center: [12, 92], radius: 6}
    - {name: zone2, center: [63, 50], radius: 7}
    - {name: zone3, center: [100, 40], radius: 7}
  start_poses:
    - [12, 10, 90]
    - [100, 90, 225]
