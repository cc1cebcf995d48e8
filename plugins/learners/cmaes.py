"""CMA-ES (Hansen's covariance matrix adaptation evolution strategy) as a ``Learner``, through the
``cma`` package's ask/tell interface.

Each generation ``ask`` samples ``population`` vectors from ``N(mean, sigma^2 C)``, the task evaluates
them in one ``task.evaluate``, and ``tell`` updates mean, step size and covariance from the ranking.
The search starts at ``controller.initial_params()`` with step size ``sigma0``. Fitness is maximised
and ``cma`` minimises, so it is told the negated fitness. ``cma``'s own termination criteria are not
consulted: a fit lasts ``generations`` generations, as the GA's does, so that budgets compare.

Determinism: ``cma`` draws its normal samples with ``np.random.randn`` (numpy's global state) unless
its option ``randn`` names another function, and it reseeds the global state at construction unless
``randn`` is replaced or ``seed`` is NaN. Here ``randn`` is a ``GeneratorNormal`` that draws from
``fit``'s generator (the one also handed to ``task.evaluate``) and ``seed`` is NaN (else ``cma`` warns
that the seed goes unused), so a fit neither reads nor changes ``np.random``'s global state, and all
its randomness is one stream, continued exactly after a restore. (Seeding and restoring the global
state around every ``ask`` would work too, but is not thread-safe and adds a second stream to
checkpoint.)

``state_dict()`` (``plugins.learners.generational``) adds ``strategy`` (the pickled
``cma.CMAEvolutionStrategy`` as bytes, None before the first generation: mean, step size, covariance,
evolution paths and every counter, restored exactly by unpickling; its ``GeneratorNormal`` is pickled
without its generator). A checkpoint restores with the same ``cma`` version it was written with.
``cma`` is imported when a strategy is first made (it takes seconds, and every ``embodied`` start
loads this module to register the learner).
"""

from __future__ import annotations

import math
import pickle
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import Controller
from plugins.learners.generational import GenerationalLearner, check_budget


@dataclass
class CMAESConfig:
    # The GA's population (50) and generations (200): the same number of generations is then the same
    # number of evaluations, so curves and results compare generation by generation. 50 is well above
    # cma's default popsize for the RBF controller's 32 parameters (4 + 3 ln 32 = 14), which also
    # averages out more of the noise in the fitness.
    population: int = 50
    generations: int = 200
    # Initial step size, the half-width of the GA's initial range (init_scale 1.0). Motor commands are
    # quantised, so small weights leave the robot standing still: on obstacle_avoidance (RBF, 32
    # parameters, 100-800 steps, 120-1000 evaluations, 3-5 seeds) 1.0 found controllers about as good
    # as 0.5 did or better at every budget tried.
    sigma0: float = 1.0


class GeneratorNormal:
    """``cma``'s ``randn`` option: ``randn(lam, n)`` standard normals from ``generator``.

    Pickled without its generator (the learner keeps that generator's state itself and attaches the
    continued generator again after unpickling), so the strategy's bytes hold no second copy of it.
    """

    def __init__(self):
        self.generator: np.random.Generator | None = None

    def __call__(self, *shape: int) -> np.ndarray:
        if self.generator is None:
            raise RuntimeError("learner 'cmaes': the strategy sampled before a generator was attached")
        return self.generator.standard_normal(shape)

    def __reduce__(self):
        return GeneratorNormal, ()


class CMAES(GenerationalLearner):
    """CMA-ES through ``cma``'s ask/tell; parameters in ``CMAESConfig``; the ``fit`` contract of
    ``plugins.learners.generational``."""

    name = "cmaes"

    def __init__(self, *, population: int, generations: int, sigma0: float,
                 rng: np.random.Generator | None = None,
                 checkpoint: Callable[[int, CMAES], None] | None = None):
        check_budget("cmaes", population, generations, smallest_population=2)   # CMA-ES ranks its samples
        if not (math.isfinite(float(sigma0)) and float(sigma0) > 0):
            raise ConfigError(f"learner 'cmaes': sigma0 must be finite and > 0, got {sigma0}")
        self.population, self.generations, self.sigma0 = int(population), int(generations), float(sigma0)
        self._strategy: Any = None
        self._solutions: list | None = None
        super().__init__(rng, checkpoint)

    def extra_state(self) -> dict[str, Any]:
        return {"strategy": None}

    def new_strategy(self, start: np.ndarray):
        """A ``cma.CMAEvolutionStrategy`` at ``start`` with ``sigma0``, sampling through a
        ``GeneratorNormal``, silent and writing no files."""
        import cma

        options = {"popsize": self.population, "randn": GeneratorNormal(), "seed": math.nan,
                   "verbose": -9, "verb_disp": 0, "verb_log": 0}
        return cma.CMAEvolutionStrategy(start, self.sigma0, options)

    def start(self, controller: Controller, rng: np.random.Generator) -> None:
        n, saved = int(controller.n_params), self.state["strategy"]
        if saved is None:
            strategy = self.new_strategy(np.asarray(controller.initial_params(), dtype=float).reshape(n))
        else:
            strategy = pickle.loads(saved)
        if (strategy.N, strategy.popsize) != (n, self.population):
            raise ValueError(f"learner 'cmaes': the state's strategy has {strategy.N} parameters and population "
                             f"{strategy.popsize}, expected {n} (the controller's n_params) and {self.population}")
        strategy.opts["randn"].generator = rng
        self._strategy = strategy

    def propose(self, rng: np.random.Generator) -> np.ndarray:
        self._solutions = self._strategy.ask()
        return np.array(self._solutions, dtype=float)

    def learn(self, population: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> None:
        self._strategy.tell(self._solutions, (-fitness).tolist())
        self.state["strategy"] = pickle.dumps(self._strategy)
