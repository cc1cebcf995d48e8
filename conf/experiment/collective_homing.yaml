# @package _global_
# Thesis 1.5 (Fig. 1.12-1.14): three Kheperas guided by one evolved network find a random home area;
# the leader carries a light the others follow. 10 trials x 500 steps, 500 generations; the best
# controller re-run without the light (the light-off test of Fig. 1.14 right).
#   embodied experiment=collective_homing learner.generations=20 learner.population=20
defaults:
  - override /robot: khepera
  - override /world: collective_arena
  - override /controller: mlp   # the thesis does not give the network; an MLP 17-5-2 (the schema's hidden [5]) as in 1.4.4
  - override /learner: ga_collective_homing   # conf/learner/ga_collective_homing.yaml: any learner=... swaps it
  - override /task: collective_homing
  - override /runner: evolve
name: collective_homing
robot:
  light_bulb: [0]           # the team leader carries the bulb
  # The network's +-1 maps to the Khepera's full +-127 units (~1 m/s, 3.3 cm per 32 ms step). Halving it
  # (max_wheel_speed=64) cut crashes (followers ramming the leader) from ~17 % to 2-6 % of trials, but the
  # evolved leader then crept (12 cm/s) and found home in only 62-78 % of trials, so the full range stays.
task:
  # "The starting position of robots was randomly chosen": every robot uniform in the arena (the literal
  # reading; both followers then start within the light's 20 cm in ~4 % of trials). task.group_start=0.2
  # starts the followers within 20 cm of the leader instead (an easier reading, not the default).
  group_start: null
  # M = 1 - dist / 200 mm "in the interval <0, 1>": dist between the bodies, since two touching 70 mm
  # Kheperas' centres are 70 mm apart (M <= 0.65, a parked team <= ~211 per trial, not the thesis' 400)
  measure: surfaces
runner:
  runs: 1                   # the thesis shows "a typical EA run"
  # Each individual meets fresh noise every generation, so the best-ever is the luckiest single evaluation
  # (its leader homed in all ten trials of 35-45 % of 20 fresh trial sets). The final population's 8
  # fittest are compared with it on 20 fresh sets by how often they succeed (by mean fitness, the
  # luckiest of them won again: its leader misses home in 8 % of trials). Not in the thesis.
  reselect: {candidates: 8, trial_sets: 20, by: success}
  # "able to find the target area in all ten trials": judged on 20 fresh sets of ten trials, not on one draw
  success_sets: 20
  reference:
    source: 1.5 and Fig. 1.13
    note: >-
      The thesis prints no table: from about generation 200 the best teams found the home, from 300
      in all ten trials; trial scores above 400 (of 1000) mean "well trained individuals, in which
      the grouping behavior is clearly present"; without the light "no group behavior was present".
      Ours: the fitness is the sum of the ten trial scores (so 4000 = 400 per trial).
      What caps the trial score (issue 22 point 7): with T = L x M1 x M2, a team parked in the home
      area scores L = Z = 1 (V = 0) times M1 x M2, M = 1 - gap / 200 mm between the bodies, so 0.90
      a step at 1 cm gaps (touching ends the trial): at most about 451 of 1000 for a team parked at
      home from the first step, and "above 400" needs the team grouped and home within about the
      first 50 of the 500 steps. Moving inside the 10 cm home adds V (1 - sqrt dV)(1 - i), small
      while turning in a small circle next to the followers. With the literal random starts both
      followers begin beyond the light's 20 cm in about 96 % of trials, where T is 0 until they
      group: in 60-generation probes (population 30, the per-chromosome GA) the best-ever fitness was
      280 (28 a trial) with uniform starts against 1337 (134 a trial) with task.group_start=0.2. So
      the literal reading keeps the average trial score well below 400. At the full budget (500
      generations of 50, the thesis' one-gene mutation per chromosome, 2026-12-24) the best-ever was
      2243 (224 a trial), the reselected team scored 153 a trial re-evaluated and homed in all ten
      trials of 30 % of 20 fresh sets, and its fitness was still rising at generation 500; with
      task.group_start=0.2 the best-ever was 2312 (231 a trial), 110 re-evaluated, 0 % of sets. So
      neither reading reaches 400 in the thesis' budget here; the thesis' level is within reach only
      of trials that start grouped near home, or if Fig. 1.13's "trial score" is not one trial's S_j. Chosen, not in the thesis: task.measure
      surfaces (so M spans the thesis' [0, 1]). Tuned: learner.elites 5 (robust teams survive the
      fresh noise: the final population's 8 best averaged about 2450 against 1690 with 2); the
      reselection and the 20 fresh trial sets of success are ours.
