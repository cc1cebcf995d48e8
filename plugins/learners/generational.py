"""``GenerationalLearner``: what the population-based learners (GA, CMA-ES, random search) share.

One generation: ``propose(rng)`` gives ``population`` parameter vectors, the controller is loaded with
them, ``task.evaluate`` scores them (with the same generator), ``learn(population, fitness, rng)``
updates the search. The skeleton keeps the best vector ever evaluated, a history entry per
generation (``{"generation", "best", "mean", "min", "best_ever"}``), calls ``callback(generation,
stats)`` and then ``checkpoint(generation, learner)`` (the constructor's ``checkpoint`` is the
default; a runner saves ``learner.state_dict()`` there).

All randomness comes from ``fit``'s ``rng`` (or, when that is None, the one injected at
construction); the generator's state is part of the learner's state, so ``load_state_dict`` + ``fit``
continues bit for bit as an uninterrupted fit would. ``state_dict()`` holds ``generation``
(populations evaluated), ``best_params``, ``best_fitness``, ``history``, ``rng`` (the bit generator's
state dict), ``last_population`` and ``last_fitness`` (the last generation evaluated: the result's
``final_population`` and ``final_fitness``) and the subclass' own keys (``extra_state``): numbers,
strings, numpy arrays and lists and dicts of them, what ``framework.checkpoints`` stores (no pickles).
``check_state(n_params)`` says, before a fit, whether a loaded state fits this learner and a controller
of ``n_params`` parameters (a ``ValueError`` naming what does not).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from framework.errors import ComponentError
from framework.interfaces import Controller, EpisodicLearner, LearnResult, Task

BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")  # numpy's; a state names one of them


def generator_from_state(state: dict[str, Any]) -> np.random.Generator:
    """A generator continuing exactly where the one whose ``bit_generator.state`` this is stopped."""
    name = state.get("bit_generator") if isinstance(state, dict) else None
    if name not in BIT_GENERATORS:
        raise ValueError(f"a generator state names bit generator {name!r}, not one of numpy's {list(BIT_GENERATORS)}")
    bit_generator = getattr(np.random, name)()
    bit_generator.state = copy.deepcopy(state)
    return np.random.Generator(bit_generator)


class GenerationalLearner(EpisodicLearner):
    """The generation loop; subclasses set ``name``, ``population``, ``generations`` and implement
    ``start``, ``propose`` and ``learn`` (see the module docstring)."""

    name = "learner"
    population: int
    generations: int
    array_keys: tuple[str, ...] = ()  # the subclass' state keys holding arrays (restored as float arrays)
    last_keys = ("last_population", "last_fitness")  # absent from checkpoints written before they were kept

    def __init__(self, rng: np.random.Generator | None, checkpoint: Callable[[int, Any], None] | None):
        self.rng, self.checkpoint = rng, checkpoint
        self.state: dict[str, Any] = self._fresh_state()

    # --------------------------------------------------------------------------- what differs
    def extra_state(self) -> dict[str, Any]:
        """The subclass' own state keys with their values before the first generation."""
        return {}

    def start(self, controller: Controller, rng: np.random.Generator, task: Task | None = None) -> None:
        """Prepare ``fit`` (fresh or continued from ``self.state``) for ``controller`` on ``task``."""

    def propose(self, rng: np.random.Generator) -> np.ndarray:
        """This generation's ``float[population, n_params]``."""
        raise NotImplementedError

    def learn(self, population: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> None:
        """Update the search from this generation's evaluated population."""

    # ---------------------------------------------------------------------------------- the loop
    def _fresh_state(self) -> dict[str, Any]:
        return {
            "generation": 0,
            "best_params": None,
            "best_fitness": -math.inf,
            "history": [],
            "rng": None,
            **dict.fromkeys(self.last_keys),
            **self.extra_state(),
        }

    def fit(
        self,
        task: Task,
        controller: Controller,
        rng: np.random.Generator | None = None,
        callback: Callable[[int, dict[str, float]], None] | None = None,
        checkpoint: Callable[[int, Any], None] | None = None,
    ) -> LearnResult:
        s = self.state
        checkpoint = checkpoint if checkpoint is not None else self.checkpoint
        if s["rng"] is not None:  # continuing: the generator exactly where it stopped
            rng = generator_from_state(s["rng"])
        elif rng is None:
            rng = self.rng
        if rng is None:
            raise ValueError(f"learner '{self.name}': fit needs a generator (rng=) or one given at construction")
        n = int(controller.n_params)
        if s["best_params"] is not None and s["best_params"].shape != (n,):
            raise ValueError(
                f"learner '{self.name}': the state's best has {s['best_params'].size} parameters, "
                f"expected {n} (the controller's n_params)"
            )
        self.start(controller, rng, task)
        while s["generation"] < self.generations:
            g = s["generation"]
            population = np.asarray(self.propose(rng), dtype=float)
            controller.load(population)
            fitness = np.asarray(task.evaluate(controller, rng), dtype=float)
            if fitness.shape != (self.population,) or not np.all(np.isfinite(fitness)):
                got = f"shape {list(fitness.shape)}" if fitness.shape != (self.population,) else "non-finite values"
                raise ComponentError(
                    f"task {type(task).__name__}: evaluate must return a finite float[{self.population}], got {got}"
                )
            self.learn(population, fitness, rng)
            s["last_population"], s["last_fitness"] = population.copy(), fitness.copy()
            i = int(np.argmax(fitness))
            if fitness[i] > s["best_fitness"]:
                s["best_params"], s["best_fitness"] = population[i].copy(), float(fitness[i])
            stats = {
                "best": float(fitness[i]),
                "mean": float(fitness.mean()),
                "min": float(fitness.min()),
                "best_ever": s["best_fitness"],
            }
            s["history"].append({"generation": g, **stats})
            s["generation"] = g + 1
            s["rng"] = copy.deepcopy(rng.bit_generator.state)
            if callback is not None:
                callback(g, dict(stats))
            if checkpoint is not None:
                checkpoint(g, self)
        if s["best_params"] is None:
            raise ValueError(
                f"learner '{self.name}': nothing evaluated (the state is already at its last "
                "generation but holds no best)"
            )
        last = [None if s[key] is None else s[key].copy() for key in self.last_keys]
        return LearnResult(
            best_params=s["best_params"].copy(),
            best_fitness=s["best_fitness"],
            history=copy.deepcopy(s["history"]),
            final_population=last[0],
            final_fitness=last[1],
        )

    # ---------------------------------------------------------------------------------- checkpoints
    def state_dict(self) -> dict[str, Any]:
        return copy.deepcopy(self.state)

    def load_state_dict(self, state: dict[str, Any]) -> None:
        missing = set(self._fresh_state()) - set(state) - set(self.last_keys)
        if missing:
            raise ValueError(f"learner '{self.name}': state lacks {sorted(missing)}")
        state = {**dict.fromkeys(self.last_keys), **copy.deepcopy(dict(state))}
        for key in ("best_params", *self.last_keys, *self.array_keys):
            if state[key] is not None:
                state[key] = np.asarray(state[key], dtype=float)
        state["generation"], state["best_fitness"] = int(state["generation"]), float(state["best_fitness"])
        self.state = state

    def check_state(self, n_params: int) -> None:
        """A ``ValueError`` naming what of the loaded state does not fit this learner (its budget and
        population) and a controller of ``n_params`` parameters; nothing when it fits."""
        s, n, p = self.state, int(n_params), self.population
        g = s["generation"]
        if not 0 <= g <= self.generations:
            raise ValueError(
                f"learner '{self.name}': the state is at generation {g}, this learner runs {self.generations}"
            )
        if not isinstance(s["history"], list) or len(s["history"]) != g:
            raise ValueError(f"learner '{self.name}': the state's history does not have its {g} generations")
        shapes = {"best_params": (n,), "last_population": (p, n), "last_fitness": (p,)}
        for key in self.array_keys:
            shapes.setdefault(key, {"population": (p, n), "fitness": (p,)}.get(key))
        for key, shape in shapes.items():
            value = s.get(key)
            if value is None:
                if g > 0 and key == "best_params":
                    raise ValueError(f"learner '{self.name}': the state is at generation {g} but holds no {key}")
                continue
            if shape is not None and value.shape != shape:
                raise ValueError(
                    f"learner '{self.name}': the state's {key} has shape {list(value.shape)}, expected "
                    f"{list(shape)} (population {p}, the controller's n_params {n})"
                )
            if not np.all(np.isfinite(value)):
                raise ValueError(f"learner '{self.name}': the state's {key} holds non-finite values")
        if g > 0:
            generator_from_state(s["rng"])
