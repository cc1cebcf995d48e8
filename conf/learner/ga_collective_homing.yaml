# The GA of experiment 4 (thesis 1.4.5, conf/experiment/collective_homing.yaml): 500 generations of 50.
defaults:
  - base_ga
  - _self_
plugin: ga
generations: 500          # "The evolutionary algorithm was stopped after the 500th generation"
# population: the schema's 50 (not in the thesis, as experiments 3 and 5)
# Not in the thesis. Every individual meets fresh noise each generation, so an elite stays only while it
# keeps scoring in the top E; with 5 (not the GA's default 2) robust teams survive: the final population's
# 8 best, re-evaluated on 20 fresh trial sets, averaged ~2450 (elites 2: ~1690), one 500-generation run each.
elites: 5
