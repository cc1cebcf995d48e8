# Tabular Q-learning (thesis Alg. 7, plugins/learners/qlearning.py); every default is the schema's
# (QLearningConfig): alpha 0.1, gamma 0.9, epsilon 0.1, reward forward speed x straightness, crash -10.
defaults:
  - base_qlearning
  - _self_
plugin: qlearning
