# @package _global_
# Beyond the thesis (its future work): the task layer aware of the localizer's uncertainty against the
# blind one, on the same seeds (wastes, collectors and noise are drawn from the seed). Aware: when the
# belief's position std exceeds 0.3 m the robot first drives towards the nearest place where a laser scan
# fixes the position best (plugins/waste/localizability.py), then replans.
# The uncertainty comes from two glass-walled stretches of corridor (runner.dark_zones): there the laser's
# returns match nothing on the map, the localizer gets no scan and dead-reckons, so its belief spreads
# with the motion model. The zones are straight corridor only, clear of doors, junctions and the boxes:
# with a few decimetres of error the robot jams in a doorway whatever the task layer does. Two of the
# wastes appear inside them (arrivals), the others are random as in waste_collection.
# The encoders get systematic errors of the size Borenstein & Feng report for uncalibrated differential
# drives (UMBmark, IEEE Trans. Robotics and Automation 12(6), 1996; the E-puck's terms,
# conf/robot/epuck_measured_odometry.yaml): the Pioneer's pneumatic tyres 0.5 % apart in diameter (0.4 mm
# on its 165 mm wheels), its effective wheelbase 2 % off (6 mm of the 321 mm axle: the width of a tyre's
# contact patch), and 3 mm of random error per sqrt(m) of wheel travel. Tracking on the laser absorbs them
# (the default waste_collection); in a dark zone they make dead reckoning drift.
#   embodied -m experiment=waste_collection_uncertainty hydra/launcher=joblib   -> summary.md, comparison.md
defaults:
  - /experiment/waste_collection
name: waste_collection_uncertainty
robot:
  sensors:
    odometry:
      plugin: odometry
      diameter_mismatch: 0.005
      axle_error: 0.02
      random_error: 0.003
runner:
  gif_frames: 0
  steps: 4000
  arrivals: [[30.0], [60.0, 13.95, 21.4], [90.0, 30.0, 17.4]]  # the two last appear in the dark zones
  dark_zones:
    - [12.9, 19.6, 2.1, 3.6]    # the corridor north from the start's corridor, clear of its two ends
    - [28.0, 16.4, 4.0, 2.2]    # the start's corridor east of the start, between the boxes
hydra:
  sweeper:
    params:
      runner.uncertainty_bound: null,0.3
      seed: 0,1,2,3,4
