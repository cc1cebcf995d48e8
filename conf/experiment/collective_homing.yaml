# @package _global_
# Thesis 1.5 (Fig. 1.12-1.14): three Kheperas guided by one evolved network find a random home area;
# the leader carries a light the others follow. 10 trials x 500 steps, 500 generations; the best
# controller re-run without the light (the light-off test of Fig. 1.14 right).
#   embodied experiment=collective_homing learner.generations=20 learner.population=20
defaults:
  - override /robot: khepera
  - override /world: collective_arena
  - override /controller: mlp
  - override /learner: ga
  - override /task: collective_homing
  - override /runner: evolve
name: collective_homing
robot:
  light_bulb: [0]           # the team leader carries the bulb
controller:
  hidden: [5]               # the thesis does not give the network; an MLP 17-5-2 as in 1.4.4
learner:
  generations: 500          # "The evolutionary algorithm was stopped after the 500th generation"
  population: 50            # not in the thesis (as experiments 3 and 5)
runner:
  runs: 1                   # the thesis shows "a typical EA run"
  reference:
    source: 1.5 and Fig. 1.13
    note: >-
      The thesis prints no table: from about generation 200 the best teams found the home, from 300
      in all ten trials; trial scores above 400 (of 1000) mean "well trained individuals, in which
      the grouping behavior is clearly present"; without the light "no group behavior was present".
      Ours: the fitness is the sum of the ten trial scores (so 4000 = 400 per trial).
