# @package _global_
# Thesis 1.4.1: an RBF network 3-5-2 evolved by the GA to explore the E-puck training maze without
# crashing; 10 runs x 200 generations, the best of each re-evaluated in the test maze.
#   embodied experiment=obstacle_avoidance_rbf runner.runs=2 learner.generations=10 learner.population=20
defaults:
  - /world@runner.test_world: epuck_test_maze   # the test maze (Fig. 1.5 right)
  - override /robot: epuck
  - override /world: epuck_training_maze
  - override /controller: rbf   # 5 hidden Gaussian units (the schema's default)
  - override /learner: ga_obstacle_avoidance   # conf/learner/ga_obstacle_avoidance.yaml: any learner=... swaps it
  - override /task: obstacle_avoidance
  - override /runner: evolve
name: obstacle_avoidance_rbf
runner:
  runs: 10          # thesis: "repeated 10 times"
  success_fitness: 6  # Fig. 1.6: "a successful walk through the whole maze corresponds to the fitness 600 and higher"
  reference:
    source: 1.4.1 and Fig. 1.6
    runs_successful: 10   # "In all cases, the successful behavior was found"
    success_definition: Fig. 1.6's "successful walk through the whole maze" (600 on its 0-800 scale)
    scale: 100            # Fig. 1.6 is rescaled to 0-800
    note: >-
      The thesis prints no per-run fitness: all 10 runs found a robot that explores the whole maze
      without crashing ("the evolved robot was able to explore the whole maze without crashing into
      the walls": the re-evaluated test, all three zones in both trials and not one crash step), and
      "a successful walk through the whole maze corresponds to the fitness 600 and higher" on Fig.
      1.6's 0-800 scale, 6 on ours (2 trials x (3 zones + mean T), T in [0, 1] with 500 motor units as
      V = 1: task.full_speed). Tuned until the thesis' 10 of 10 appeared: learner.mutation_probability
      0.5 per chromosome (0.1 gave 8 of 10 at the full budget; conf/learner/ga_obstacle_avoidance.yaml).
      Chosen, not tuned: learner.population 100 (the thesis gives none). The RBF learns by the
      thesis' three-step learning (learner.three_step; 1.1.3); learner.three_step=false evolves whole
      units by Alg. 4-5 instead, the reading of Alg. 4-5's blocks (c, b, w). Rule 2 ("if the robot
      sees nothing, it rotates to the left", Appendix 2: 100, 500): with the text's motor levels
      [-500, -100, 200, 300, 500] 5 of the 10 full-budget bests rotate left when nothing is sensed (4
      on the spot, -500, 500; one -100, 500), 5 drive straight; with the tables' levels
      (task=obstacle_avoidance_appendix2: -500, -100, 100, 300, 500; 3 runs x 60 generations) 2 of 3
      rotate left on the spot and none chose the thesis' 100, 500. Neither reading reproduces the
      printed rule exactly; both reproduce its direction in part of the runs.
