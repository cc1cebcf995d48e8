# The GA of experiment 5 (thesis 1.4.6, conf/experiment/wall_cylinder.yaml).
defaults:
  - base_ga
  - _self_
plugin: ga
# Not in the thesis (it refers to its [101]); as experiment 3: 100 generations of 50 (the schema's population).
generations: 100
# Every network gets the schema's operators' probabilities (mutation 1.0 per chromosome: Alg. 1 mutates
# "every chromosome"; crossover 0.8 per pair); the RBF learns by 1.1.3's three-step learning ("the
# learning algorithm that we use for RBF networks"); three_step=false: Alg. 4-5 on whole units.
three_step: true
