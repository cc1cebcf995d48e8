# Khepera test arena, 100 x 100 cm (thesis section 1.4.4, Fig. 1.9 right), where an evolved agent
# followed the wall on its left. The obstacles are drawn to resemble the figure, not measured.
defaults:
  - base_batched
  - _self_
plugin: ${.engine}
name: khepera_test_arena
arena:
  units: cm
  size: [100, 100]
  note: obstacles drawn to resemble Fig. 1.9 (right); the thesis gives only the size
  walls:
    - [30, 0, 30, 40]
    - [0, 65, 35, 65]
    - [60, 100, 60, 70]
    - [70, 30, 100, 30]
  boxes:
    - [50, 45, 15, 10]
  start_poses:
    - [12, 12, 90]
    - [85, 85, 270]
