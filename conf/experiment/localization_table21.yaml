# @package _global_
# Thesis Table 2.1 (section 2.5): the E-puck in the 100 x 75 cm localization arena with three landmarks,
# 30 runs along the planned path of Fig. 2.6 (world.arena.route, driven there and back). Mean error (cm)
# of dead reckoning, MCL with IR bumpers only, MCL with bumpers + camera bearings, and the EKF, each
# filter reset to the uniform belief ("unknown": the thesis' protocol) and/or at the true start ("known"):
#   embodied experiment=localization_table21        (table.md beside the thesis' 4.9 / 3.75 / 1.43 cm)
defaults:
  - override /robot: epuck_measured_odometry
  - override /world: localization_arena
  - override /runner: localization
name: localization_table21
world:
  start: listed
robot:
  sensors:
    # Stronger than Fig. 2.2's (conf/robot/epuck_measured_odometry.yaml: 0.1 % / 1 % / 0.5 mm), chosen so
    # that dead reckoning lands near the thesis' 4.9 cm on this route; still plausible for an E-puck:
    # 0.4 % of the 41 mm wheels is 0.16 mm of tyre, 2 % of the 53 mm axle is 1 mm of contact width.
    odometry:
      diameter_mismatch: 0.004
      axle_error: 0.02
      random_error: 0.001
runner:
  # Mapped first, as the thesis' robot: experiment map_localization_arena's walk (the runner's map_* defaults:
  # 8 Braitenberg random walks of 4000 steps, the IR at the true poses, 5 % motor noise) into 1 cm cells;
  # the MCL and EKF rows then weigh readings against that map, and again against the true arena (table.md's
  # last column). runner.mapper=null: the true arena only.
  mapper: {plugin: occupancy, resolution: 0.01}
  tuned:
    robot.sensors.odometry: >-
      diameter_mismatch 0.004, axle_error 0.02, random_error 0.001 (Fig. 2.2's are 0.001 / 0.01 / 0.0005):
      chosen so that dead reckoning gives the thesis' 4.9 cm on this route
  passes: 2           # the route is ~1 m: there and back, turning on the spot at the goal
  # One full turn on the spot at the start (135 steps x 32 ms at 1.46 rad/s, the follower's 0.3 command):
  # the camera sweeps all three landmarks, so the uniform belief can converge before the drive. The thesis
  # does not say how its robot localized ("after several steps, it relocated the particles"); the error
  # counts from the end of the turn, over the drive along the route.
  look_around: 135
  settle_steps: 135
  # the first protocol is the row compared with the thesis: bumpers alone cannot localize globally on
  # this route (the thesis: "localization without landmarks would not be feasible"), so its 3.75 cm is
  # compared with tracking from the known start; the unknown-start row is reported beside it
  starts:
    mcl_no_landmarks: [known, unknown]
    mcl_landmarks: [unknown, known]
    ekf: [known]      # an EKF cannot localize globally
  localizers:
    mcl_no_landmarks: {plugin: mcl, measurements: {camera: null}}
    # global start: up to 30000 particles while the belief is wide (10000 are too sparse in the ~10^5 KLD
    # bins of this arena: many runs took the whole first pass to converge), KLD-sampling
    # shrinks them to the thesis' 2000 once localized. The landmark model's negative information (a
    # landmark in view that the camera does not report) skips landmarks a wall hides (its visibility table):
    # without that the box, which hides the blue landmark from the start, pushed the belief off the true
    # pose during the look-around (30 runs: one never found its pose, mean 2.98 cm; with it: 1.29, worst 2.4).
    # No augmented MCL (alpha_slow/alpha_fast): the mean likelihood is lower whenever a landmark is in view
    # than when none is, so w_fast/w_slow would inject random particles into a correct belief at every sighting
    mcl_landmarks:
      plugin: mcl
      particles: 30000
      kld_epsilon: 0.05
      min_particles: 2000
    ekf: {plugin: ekf}
