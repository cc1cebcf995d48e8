# Tabular Q-learning (thesis Alg. 7, plugins/learners/qlearning.py); every default is the schema's
# (QLearningConfig), none given by the thesis:
# - alpha 0.1, gamma 0.9 (gamma makes a state's value about ten steps' reward, Table 1.3's scale).
# - reward: signed sum of the wheel speeds in motor units x straightness, crash -40000 (Table 1.3's
#   Q-values imply about +600 a step and -4.0e4 for a crash).
# - epsilon 0.1 falling linearly to epsilon_final 0 at a run's last episode, ties among equal best
#   Q-values broken at random. With a constant epsilon (0.1 or 0.02) the epsilon-greedy training episodes
#   got shorter over learning (the greedy policy drives at full speed past walls, where a random action
#   crashes: Q-learning values the greedy policy, not the exploring one), against Fig. 1.7's rise;
#   with the first of equal values (action 0, full reverse) a naive agent backs off every new state
#   and its first episodes already last ~650 of 800 steps.
defaults:
  - base_qlearning
  - _self_
plugin: qlearning
