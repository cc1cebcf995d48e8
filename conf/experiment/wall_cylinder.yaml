# @package _global_
# Thesis 1.6 (Fig. 1.15): a Khepera with only its six front IR sensors tells a small cylinder from the
# walls of a 40 x 40 cm arena and stays near it; six networks x 10 runs, 5 trials x 500 steps.
#   embodied experiment=wall_cylinder runner.runs=2 learner.generations=10
defaults:
  - override /robot: khepera
  - override /world: wall_cylinder_arena
  - override /controller: mlp
  - override /learner: ga_wall_cylinder   # conf/learner/ga_wall_cylinder.yaml: any learner=... swaps it
  - override /task: wall_cylinder
  - override /runner: evolve
name: wall_cylinder
robot:
  sensors:
    ir:
      channels: [0, 1, 2, 3, 4, 5]   # "only six frontal infrared sensors"
    light: null
    ground: null
runner:
  runs: 10
  controllers:
    mlp5: {plugin: mlp, hidden: [5]}
    mlp10: {plugin: mlp, hidden: [10]}
    elman5: {plugin: elman, hidden: 5}
    elman10: {plugin: elman, hidden: 10}
    rbf5: {plugin: rbf, units: 5}
    rbf10: {plugin: rbf, units: 10}
  reference:
    source: Fig. 1.15 (left)
    fitness:
      mlp5: {mean: 2326.1, std: 57.8, min: 2185.5, max: 2390.0}
      mlp10: {mean: 2331.4, std: 86.6, min: 2089.0, max: 2391.5}
      elman5: {mean: 2250.8, std: 147.7, min: 1954.5, max: 2382.5}
      elman10: {mean: 2027.8, std: 204.3, min: 1609.5, max: 2301.5}
      rbf5: {mean: 1986.6, std: 230.2, min: 1604.0, max: 2343.0}
      rbf10: {mean: 2079.4, std: 94.5, min: 2077.5, max: 2359.5}
    note: >-
      Fitness = the sum over 5 trials x 500 steps of 1 per step near the cylinder and 0.5 near a wall
      (at most 2500). The thesis' RBF-10 row cannot be right as printed: a minimum of 2077.5 and a
      maximum of 2359.5 over 10 runs give a mean of at least 2105.7, not 2079.4; we copy it unchanged.
      Not tuned to a thesis number, chosen where the thesis gives none: the GA's 100 generations of 50
      (conf/learner/ga_wall_cylinder.yaml; every network its own operators, mutation probability 1.0
      per chromosome, the RBF by three-step learning), task.wall_distance 0.04 m (about the IR range),
      the cylinder's radius and place and the 8 cm reward zone (conf/world/wall_cylinder_arena.yaml).
