"""Pure random search as a ``Learner``: the baseline a search algorithm has to beat.

Each generation evaluates ``population`` fresh vectors ``initial_params() + U(-init_scale,
init_scale)`` (independent of everything evaluated before) and keeps the best one found. The samples
are drawn exactly as the GA draws its initial population, so with the same generator and
``init_scale`` its first generation is the GA's generation 0, and at equal ``population`` and
``generations`` both spend the same number of evaluations.

The ``fit`` contract and the state: ``plugins.learners.generational``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from framework.interfaces import Controller, Task
from framework.schema import bounded
from plugins.learners.generational import GenerationalLearner


@dataclass
class RandomSearchConfig:
    population: int = bounded(50, ge=1)  # the GA's: equal generations are then equal evaluations
    generations: int = bounded(200, ge=1)  # the GA's
    init_scale: float = bounded(1.0, ge=0, lt=math.inf)  # the GA's initial genes: initial_params() + U(-s, s)


class RandomSearch(GenerationalLearner):
    """Uniform random sampling around ``initial_params()``; parameters in ``RandomSearchConfig``."""

    name = "random_search"

    def __init__(
        self,
        *,
        population: int,
        generations: int,
        init_scale: float,
        rng: np.random.Generator | None = None,
        checkpoint: Callable[[int, RandomSearch], None] | None = None,
    ):
        self.population, self.generations, self.init_scale = int(population), int(generations), float(init_scale)
        self._centre: np.ndarray | None = None
        super().__init__(rng, checkpoint)

    def start(self, controller: Controller, rng: np.random.Generator, task: Task | None = None) -> None:
        self._centre = np.asarray(controller.initial_params(), dtype=float).reshape(int(controller.n_params))

    def propose(self, rng: np.random.Generator) -> np.ndarray:
        return self._centre + rng.uniform(-self.init_scale, self.init_scale, (self.population, len(self._centre)))
