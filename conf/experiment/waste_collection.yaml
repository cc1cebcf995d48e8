# @package _global_
# Thesis 2.6 and chapter 3: the Pioneer-2 with its laser collects wastes in the Willow Garage building and
# empties them at collectors, never holding more than its capacity. MCL on the laser localizes it, the
# task planner (hybrid: the project's best, any task_planner=... works) orders the targets over geodesic
# distances on the map, the value-iteration field drives it, the laser Braitenberg layer avoids the boxes
# standing in the corridors (not on the map). When a box blocks the planned path (or the robot backs off
# from it again and again), the robot burns its laser hits into its planning grid, recomputes the fields
# and replans from where it is (grid_updates). A waste appears during the run and the robot replans.
# As a very first step (thesis 2.6) the robot maps the building: a guide leads it through the corridors and
# open areas within reach of the start (runner.tour, down the map file's value-iteration field, at the true
# poses) while the occupancy mapper integrates its laser; map.yaml + map.pgm in the run folder are that map,
# and the robot localizes, places its targets and plans on it (mapping_precision/recall in metrics.json).
# The boxes are set down after the mapping: they are not on the robot's map. runner.mapper=null plans on
# the map file itself.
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
  mapper: {plugin: occupancy, useful_range: 12.0}   # 5 cm cells, the map file's resolution
  tour:   # the guide's places, in order, then back to the start (about 160 m: east along the start's corridor,
          # the open area north-east, back west and up the corridor at x = 21 m, the open area north-west, then
          # the rooms south-west)
    - [33.0, 17.4]
    - [44.5, 17.4]
    - [42.0, 21.0]
    - [40.0, 13.0]
    - [21.0, 23.0]
    - [21.0, 29.0]
    - [15.0, 27.0]
    - [10.5, 27.0]
    - [17.5, 21.5]
    - [16.5, 12.0]
    - [19.0, 8.0]
    - [10.0, 12.5]
    - [10.0, 8.0]
    - [5.0, 14.0]
