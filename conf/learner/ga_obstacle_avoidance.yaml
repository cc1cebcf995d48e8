# The GA of experiment 1 (thesis 1.4.1, conf/experiment/obstacle_avoidance_rbf.yaml): 200 generations of 100.
defaults:
  - base_ga
  - _self_
plugin: ga
# generations: the schema's 200 (thesis: "each run lasted 200 generations")
# The thesis gives no population size; 100 (the schema has 50) because one generation is a single
# batched world of 100 x 2 episodes, about as cheap per robot-step as 50, and a larger population
# makes a 10/10 success rate over 10 runs more likely within 200 generations.
population: 100
# Tuned (not in the thesis, which gives no probabilities): the mutation probability per chromosome.
# With 0.1, 90 of 100 children are pure recombinations, and roulette on near-equal fitness is near
# uniform, so runs tend to keep the first tour found. When it was tuned (before motor commands were
# scaled by task.full_speed and before three-step learning) 0.1 gave 8 of 10 runs successful, 2 ending
# with a controller that crashed into a corner in every trial, and 0.5 gave 10 of 10. At the full
# budget today (same seeds): 0.5 gives 10/10 by the thesis' definition, 8/10 re-evaluated on fresh
# noise, 10/10 bests without a crash step in the test maze and a mean best fitness of 7.807; 0.1 gives
# 10/10, 9/10, 6/10 and 7.736. It does not rescue a maze whose zones are out of reach (the training
# maze's notes).
mutation_probability: 0.5
# 1.1.3: "The learning algorithm that we use for RBF networks": centres by k-means, widths covering the
# input space, the output weights by the GA (learner.three_step=false: Alg. 4-5 on whole units instead).
three_step: true
