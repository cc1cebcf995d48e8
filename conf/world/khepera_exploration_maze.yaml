# Khepera exploration maze, 60 x 30 cm (thesis section 1.4.4, Fig. 1.9 left): the robot is rewarded
# for reaching a zone placed at random in every trial (it cannot sense it), from four start poses.
# The inner walls are drawn to resemble the figure, not measured from it.
defaults:
  - base_batched
  - _self_
plugin: ${.engine}
name: khepera_exploration_maze
arena:
  units: cm
  size: [60, 30]
  note: inner walls drawn to resemble Fig. 1.9 (left); the thesis gives only the size
  walls:
    - [20, 0, 20, 17]
    - [40, 30, 40, 13]
  zones:
    - {name: random_zone, radius: 5, random: true}
  start_poses:
    - [8, 8, 90]
    - [52, 22, 270]
    - [30, 7, 0]
    - [30, 23, 180]
