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
  reference:
    source: 1.4.1 and Fig. 1.6
    runs_successful: 10   # "In all cases, the successful behavior was found"
    scale: 100            # Fig. 1.6 is rescaled to 0-800
    note: >-
      The thesis prints no per-run fitness: all 10 runs found a robot that explores the whole maze
      without crashing, and "a successful walk through the whole maze corresponds to the fitness 600
      and higher" on Fig. 1.6's 0-800 scale, 6 on ours (2 trials x (3 zones + mean T)).
