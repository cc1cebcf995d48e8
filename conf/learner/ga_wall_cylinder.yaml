# The GA of experiment 5 (thesis 1.4.6, conf/experiment/wall_cylinder.yaml).
defaults:
  - base_ga
  - _self_
plugin: ga
# Not in the thesis (it refers to its [101]); as experiment 3: 100 generations of 50 (the schema's population).
generations: 100
