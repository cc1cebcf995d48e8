# @package _global_
# Thesis 1.4.1: an RBF network 3-5-2 evolved by the GA to explore the E-puck training maze without
# crashing; 10 runs x 200 generations, the best of each re-evaluated in the test maze.
#   embodied experiment=obstacle_avoidance_rbf runner.runs=2 learner.generations=10 learner.population=20
defaults:
  - /world@runner.test_world: epuck_test_maze   # the test maze (Fig. 1.5 right)
  - override /robot: epuck
  - override /world: epuck_training_maze
  - override /controller: rbf
  - override /learner: ga
  - override /task: obstacle_avoidance
  - override /runner: evolve
name: obstacle_avoidance_rbf
controller:
  units: 5          # 5 hidden Gaussian units (the schema's default, stated here: it is the experiment)
learner:
  generations: 200  # thesis: "each run lasted 200 generations"
  # The thesis gives no population size; 100 (the schema has 50) because one generation is a single
  # batched world of 100 x 2 episodes, about as cheap per robot-step as 50, and a larger population
  # makes a 10/10 success rate over 10 runs more likely within 200 generations.
  population: 100
  # The thesis gives no mutation probability; with Alg. 4 it is per individual. The schema's 0.1 leaves
  # 90 of 100 children pure recombinations, and roulette on fitness 6.4-6.9 is near uniform, so runs
  # kept the first tour found: at the full budget 2 of 10 ended with a controller that crashes into a
  # corner in every trial (8/10 successful, best fitness 6.888 mean); 0.5 gave 10/10 (6.924), same
  # seeds and maze. It does not rescue a maze whose zones are out of reach (the training maze's notes).
  mutation_probability: 0.5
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
