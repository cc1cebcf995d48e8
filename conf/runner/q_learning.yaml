# Thesis 1.4.2 (plugins/runners/q_learning.py); every default is the schema's: 10000 episodes of at most
# 800 steps, 30 runs side by side, 5 random starts per run, Table 1.1 perceptions of the sensor pairs.
defaults:
  - base_q_learning
  - _self_
plugin: q_learning
