# @package _global_
# Beyond the thesis: experiment 1 (1.4.1, RBF 3-5-2 in the E-puck maze) searched by the thesis' GA, by
# CMA-ES and by random search at equal evaluations (the same population and generations each).
#   embodied experiment=obstacle_avoidance_learners runner.runs=2 learner.generations=10
defaults:
  - obstacle_avoidance_rbf
  - _self_
name: obstacle_avoidance_learners
runner:
  test_world: null
  learners:
    ga: {plugin: ga, population: "${learner.population}", generations: "${learner.generations}"}
    cmaes: {plugin: cmaes, population: "${learner.population}", generations: "${learner.generations}"}
    random_search: {plugin: random_search, population: "${learner.population}", generations: "${learner.generations}"}
  reference:
    source: 1.4.1 (the GA only)
    runs_successful: {ga: 10}
    note: >-
      The thesis uses the GA alone; CMA-ES and random search get the same number of evaluations
      (learner.population x learner.generations, both overridable for all three at once).
