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
# With 0.1, 90 of 100 children were pure recombinations, and roulette on fitness 6.4-6.9 is near
# uniform, so runs kept the first tour found: at the full budget 2 of 10 ended with a controller that
# crashes into a corner in every trial (8/10 successful, best fitness 6.888 mean); 0.5 gave 10/10
# (6.924), same seeds and maze (both before motor commands were scaled by task.full_speed). It does not
# rescue a maze whose zones are out of reach (the training maze's notes).
mutation_probability: 0.5
# 1.1.3: "The learning algorithm that we use for RBF networks": centres by k-means, widths covering the
# input space, the output weights by the GA (learner.three_step=false: Alg. 4-5 on whole units instead).
three_step: true
