# @package _global_
# Thesis 1.4.4 (Table 1.4, Fig. 1.9-1.11): MLP, Elman and RBF networks with 5 and 10 units evolved by
# the GA to find a random zone in the Khepera 60 x 30 cm maze from four starts; 10 runs each; the
# best controllers re-evaluated in the 100 x 100 cm test arena.
#   embodied experiment=exploration_nn_comparison runner.runs=2 learner.generations=10
defaults:
  - /world@runner.test_world: khepera_test_arena   # the bigger maze (Fig. 1.9 right)
  - override /robot: khepera
  - override /world: khepera_exploration_maze
  - override /controller: mlp
  - override /learner: ga_exploration   # conf/learner/ga_exploration.yaml: any learner=... swaps it
  - override /task: exploration
  - override /runner: evolve
name: exploration_nn_comparison
runner:
  runs: 10                 # "ten different EA runs"
  controllers:             # Table 1.4's six networks
    mlp5: {plugin: mlp, hidden: [5]}
    mlp10: {plugin: mlp, hidden: [10]}
    elman5: {plugin: elman, hidden: 5}
    elman10: {plugin: elman, hidden: 10}
    rbf5: {plugin: rbf, units: 5}
    rbf10: {plugin: rbf, units: 10}
  success_fitness: 4        # the zone found in all four trials: the integer part of the fitness counts zones
  reference:
    source: Table 1.4
    # "every run ... ended in finding a successful network that was able to find the zone from each
    # trial. MLP networks and recurrent networks with 5 units fall into this group. The second group
    # ... typically, one out of ten runs of EA did not produce the optimal solution."
    runs_successful: {mlp5: 10, mlp10: 10, elman5: 10, elman10: about 9, rbf5: about 9, rbf10: about 9}
    success_definition: the run's best network found the zone from each of the four trials
    fitness:
      mlp5: {mean: 4.29, std: 0.08, min: 4.20, max: 4.44}
      mlp10: {mean: 4.32, std: 0.07, min: 4.24, max: 4.46}
      elman5: {mean: 4.24, std: 0.06, min: 4.14, max: 4.33}
      elman10: {mean: 3.97, std: 0.70, min: 2.24, max: 4.34}
      rbf5: {mean: 3.98, std: 0.90, min: 1.42, max: 4.36}
      rbf10: {mean: 4.00, std: 0.97, min: 1.23, max: 4.38}
    note: >-
      Fitness = zones reached in the four trials (integer part) + mean speed-and-avoidance term
      (fractional part); the thesis: "the most successful individuals could have achieved a fitness
      value in a range from 4 to 5". The test arena (Fig. 1.9 right) has no zone, so success there
      is not applicable. Not tuned to a thesis number: the GA's settings (conf/learner/ga_exploration.yaml:
      100 generations of 50, mutation probability 1.0 per chromosome for every network) and
      task.steps 500 (the thesis refers to its [71]).
