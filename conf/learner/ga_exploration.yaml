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
