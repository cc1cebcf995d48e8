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
      The thesis prints no per-run fitness. In all 10 runs "the successful behavior was found, i.e. the
      evolved robot was able to explore the whole maze without crashing into the walls", and "a
      successful walk through the whole maze corresponds to the fitness 600 and higher" on Fig. 1.6's
      0-800 scale: 6 on ours (2 trials x (3 zones + mean T), T in [0, 1] with 500 motor units as V = 1:
      task.full_speed), reached by a run's best-ever fitness. Our re-evaluation is stricter: each run's
      best on fresh noise, every zone in both trials and not one crash step; at the full budget 8 of the
      10 pass it (runs 3 and 6 miss a zone, in one trial and in both). Tuned: learner.mutation_probability
      0.5 per chromosome (conf/learner/ga_obstacle_avoidance.yaml has the numbers of 0.1 beside it).
      Chosen, not tuned: learner.population 100 (the thesis gives none). The RBF learns by the
      thesis' three-step learning (learner.three_step; 1.1.3); learner.three_step=false evolves whole
      units by Alg. 4-5 instead, the reading of Alg. 4-5's blocks (c, b, w). Rule 2 ("if the robot
      sees nothing, it rotates to the left", Appendix 2: 100, 500): with the text's motor levels
      [-500, -100, 200, 300, 500] 5 of the 10 full-budget bests rotate left when nothing is sensed (4
      on the spot, -500, 500; one -100, 500), 5 drive straight; with the tables' levels
      (task=obstacle_avoidance_appendix2: -500, -100, 100, 300, 500; 3 runs x 60 generations) 2 of 3
      rotate left on the spot and none chose the thesis' 100, 500. Neither reading reproduces the
      printed rule exactly; both reproduce its direction in part of the runs.
    test_note: >-
      Of the test maze the thesis says that the evolved robot "behaved in a consistent manner, using
      the same rules, demonstrating generalization of the behavior trained in the former maze"
      (1.4.1); it counts no successes there, so the runs without a crash step are the comparison. The
      task's test (every zone in both trials) cannot pass in our drawing of that maze within the 800
      steps: the shortest tour through its three zones is 236 cm from the first start and 157 cm from
      the second (a grid search with 3.6 cm clearance, the E-puck's radius plus 1 mm; the first zone
      lies behind an 8 cm gap), and 800 steps at the top speed cover 164 cm.
