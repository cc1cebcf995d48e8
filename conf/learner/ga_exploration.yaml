# The GA of experiment 3 (thesis 1.4.4, Table 1.4, conf/experiment/exploration_nn_comparison.yaml).
defaults:
  - base_ga
  - _self_
plugin: ga
# The thesis refers to its [71] for the EA's parameters ("different parameters of evolutionary
# algorithm were used") and says only that every case ran until learning plateaued; 100 generations
# of 50 (the schema's population) reach the plateau of Fig. 1.10-1.11 here (most of the gain within
# the first 30).
generations: 100
# Every network gets the schema's operators' probabilities (mutation 1.0 per chromosome: Alg. 1 mutates
# "every chromosome"; crossover 0.8 per pair); the RBF learns by 1.1.3's three-step learning ("the
# learning algorithm that we use for RBF networks"); three_step=false: Alg. 4-5 on whole units.
three_step: true
