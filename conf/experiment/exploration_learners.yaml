# @package _global_
# Beyond the thesis: experiment 3 (1.4.4, the Khepera exploration maze) with its best network, MLP-5,
# searched by the thesis' GA, by CMA-ES and by random search at equal evaluations.
#   embodied experiment=exploration_learners runner.runs=2 learner.generations=10
defaults:
  - exploration_nn_comparison
  - _self_
name: exploration_learners
runner:
  test_world: null
  only: [mlp5+ga, mlp5+cmaes, mlp5+random_search]   # Table 1.4's networks are inherited; keep MLP-5
  learners:
    ga: {plugin: ga, population: "${learner.population}", generations: "${learner.generations}"}
    cmaes: {plugin: cmaes, population: "${learner.population}", generations: "${learner.generations}"}
    random_search: {plugin: random_search, population: "${learner.population}", generations: "${learner.generations}"}
  reference:
    source: Table 1.4 (the GA only)
    fitness:
      mlp5+ga: {mean: 4.29, std: 0.08, min: 4.20, max: 4.44}
    note: The thesis uses the GA alone; the others get the same number of evaluations.
