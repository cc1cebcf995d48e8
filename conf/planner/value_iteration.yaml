# Value iteration on the occupancy grid (plugins/planners/value_iteration.py; thesis Algorithm 6, section 2.4).
# The clearance is the E-puck's radius (35 mm, plugins/robots/hardware.py) plus a 5 mm margin; for the
# Pioneer-2 (radius 0.219 m) in the building: planner=value_iteration_pioneer. An arena without a map is
# rasterised at 1 cm (the schema's resolution: the 100 x 75 cell grid of the thesis' 1 x 0.75 m arena).
#   planner.occupancy_weight=0     values are the shortest 8-connected distance (m) to the nearest goal
#   planner.fused=false            the plain numpy sweeps instead of the numba kernel (same converged values)
defaults:
  - base_value_iteration
  - _self_
plugin: value_iteration
clearance: 0.04
