# @package _global_
# Thesis 2.6 and chapter 3: the Pioneer-2 with its laser collects wastes in the Willow Garage building and
# empties them at collectors, never holding more than its capacity. MCL on the laser localizes it, the
# task planner (hybrid: the project's best, any task_planner=... works) orders the targets over geodesic
# distances on the map, the value-iteration field drives it, the laser Braitenberg layer avoids the boxes
# standing in the corridors (not on the map). When a box blocks the planned path (or the robot backs off
# from it again and again), the robot burns its laser hits into its planning grid, recomputes the fields
# and replans from where it is (grid_updates). A waste appears during the run and the robot replans.
#   embodied experiment=waste_collection [seed=N] [task_planner=greedy] [runner.capacity=3]
defaults:
  - override /robot: pioneer2
  - override /world: building
  - override /localizer: mcl_laser_tracking   # any localizer=... swaps it
  - override /planner: value_iteration_pioneer
  - override /task_planner: hybrid
  - override /runner: waste_collection
name: waste_collection
world:
  arena:
    # two 0.5 m boxes [x, y, w, h] in the 2 m corridor (y 16.4..18.45, x 26..34) east of the start, not on the map
    boxes: [[27.0, 17.7, 0.5, 0.5], [33.0, 16.4, 0.5, 0.5]]
runner:
  known_start: true
  n_wastes: 6
  n_collectors: 2
  capacity: 2
  placement_radius: 20.0
  arrivals: [[30.0]]            # a new waste at t = 30 s, somewhere random
  steps: 5000
