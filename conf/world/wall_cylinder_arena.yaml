# Wall-and-cylinder arena, 40 x 40 cm (thesis section 1.6, after Nolfi): a Khepera must tell the
# walls from a small cylinder and stay near it; the reward zone is a larger disc around the
# cylinder (Fig. 1.15 right). Cylinder radius and position are our choices (the thesis gives neither);
# the reward zone radius (8 cm) is our estimate from the figure.
defaults:
  - base_batched
  - _self_
plugin: ${.engine}
name: wall_cylinder_arena
start: choice          # five trials from different start poses
arena:
  units: cm
  size: [40, 40]
  circles:
    - [27, 26, 1.2]
  zones:
    - {name: cylinder_zone, center: [27, 26], radius: 8}
  start_poses:
    - [8, 8, 45]
    - [32, 8, 135]
    - [8, 32, -45]
    - [20, 10, 90]
    - [10, 20, 0]
