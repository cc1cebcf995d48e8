"""Learners: the thesis' genetic algorithm (``ga``, chapter 1, Algorithms 1-5), CMA-ES (``cmaes``), the
random-search baseline (``random_search``) and tabular Q-learning (``qlearning``)."""

from framework.hookspecs import hookimpl
from plugins.learners.cmaes import CMAES, CMAESConfig
from plugins.learners.ga import GAConfig, GeneticAlgorithm
from plugins.learners.qlearning import QLearning, QLearningConfig
from plugins.learners.random_search import RandomSearch, RandomSearchConfig


@hookimpl
def register_components(register):
    register(
        "learner",
        "ga",
        GeneticAlgorithm,
        GAConfig,
        "genetic algorithm (thesis Alg. 1): roulette selection, elites, one-point crossover, additive "
        "mutation of one gene (Alg. 2-3); RBF block operators (Alg. 4-5) and three-step learning (1.1.3)",
    )
    register(
        "learner",
        "cmaes",
        CMAES,
        CMAESConfig,
        "CMA-ES (the `cma` package's ask/tell) from the controller's initial parameters",
    )
    register(
        "learner",
        "random_search",
        RandomSearch,
        RandomSearchConfig,
        "random search baseline: fresh uniform samples around the initial parameters, keeps the best",
    )
    register(
        "learner",
        "qlearning",
        QLearning,
        QLearningConfig,
        "tabular Q-learning (thesis Alg. 7), batched over independent tables",
    )
