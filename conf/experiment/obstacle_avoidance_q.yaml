# @package _global_
# Thesis 1.4.2: Q-learning of obstacle avoidance by an E-puck in the training maze; states are the
# Table 1.1 perceptions of the pairs (left, front, right), actions pairs of the 5 wheel levels.
# The thesis' budget (10000 episodes of at most 800 steps, 30 runs) is the runner's default.
#   embodied experiment=obstacle_avoidance_q runner.episodes=200 runner.runs=4      a reduced budget
defaults:
  - override /robot: epuck
  - override /world: epuck_training_maze
  - override /controller: qtable
  - override /learner: qlearning
  - override /runner: q_learning
name: obstacle_avoidance_q
world:
  start: random     # "moved to one from 5 randomly chosen positions": each run draws its 5 in free space
  clearance: 0.03   # m from the walls, so that no start is already CRASHED
