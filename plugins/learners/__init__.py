"""Learners: the thesis' genetic algorithm (``ga``, chapter 1, Algorithms 1-5)."""

from framework.hookspecs import hookimpl
from plugins.learners.ga import GAConfig, GeneticAlgorithm
from plugins.learners.qlearning import QLearning, QLearningConfig


@hookimpl
def register_components(register):
    register("learner", "ga", GeneticAlgorithm, GAConfig,
             "genetic algorithm (thesis Alg. 1): roulette selection, elites, one-point crossover, "
             "additive mutation; RBF block operators (Alg. 4-5) for controllers with `blocks`")
    register("learner", "qlearning", QLearning, QLearningConfig, "tabular Q-learning (thesis Alg. 7), batched over independent tables")
