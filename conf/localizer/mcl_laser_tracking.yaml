# MCL on the laser, tracking from a known start (waste_collection: runner.known_start).
defaults:
  - mcl_laser
  - _self_
particles: 1000
# a belief around the start (known_start): tracking. A global start works (experiment=pioneer_building:
# 30000 particles, localized after ~45 s of wandering) but would spend that before the first waste
init_sigma: [0.2, 0.2, 0.1]
alpha_slow: 0                 # no uniform injection: 1000 particles over a building cannot re-find the robot
alpha_fast: 0
