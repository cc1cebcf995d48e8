"""The genetic algorithm of the thesis (chapter 1, Algorithms 1-5) as a ``Learner``.

Algorithm 1 (the skeleton): a population of ``N`` floating-point chromosomes (one controller
parameter vector each, "direct floating-point encoding") is evaluated once per generation; the ``E``
best go unchanged into the next population; the selection operator (roulette wheel in all of the
thesis' experiments) chooses ``N - E`` parents ``P'``; the crossover step copies the first parent
unchanged into ``P''`` when ``P'`` is odd, then crosses consecutive pairs ``(C, D)`` (each pair with
``crossover_probability``); the mutation step mutates every chromosome of ``P''``. After ``G_max``
generations the best individual found is returned.

Operators, each a small pure function of numpy arrays and an explicit generator:

- ``one_point_crossover`` (Alg. 2): a cut point ``k`` in ``1..n-1`` (both parts non-empty), tails swapped.
- ``additive_mutation`` (Alg. 3): each gene, with ``mutation_probability``, gets ``delta ~ U(-s, s)``.
  The thesis gives the range only for the RBF version (Alg. 4: ``delta <- random(-1.0, 1.0)``), so
  ``mutation_scale`` is the half-width ``s`` of a *uniform* range (not a sigma), default 1.0.
- ``block_crossover`` (Alg. 5) and ``block_mutation`` (Alg. 4), used when ``block_operators`` is true
  and the controller has a ``blocks`` property (one slice of the parameter vector per RBF unit,
  ``B_k = (c_k, b_k, w_k)``): the cut falls between blocks ``k`` and ``k+1`` (``k`` in ``1..h-1``);
  mutation picks one block uniformly and adds ``U(-s, s)`` to every one of its genes. Alg. 4 mutates
  exactly one block, so there ``mutation_probability`` is the probability *per individual*. Every
  slice in ``blocks`` is one block: the RBF controller's ``blocks`` end with its output biases' slice
  (not in the thesis' eq. 1.7), which is then swapped and mutated whole like one more unit, so the
  biases evolve too and no unit is ever split. Genes outside every block stay with their parent and
  are not mutated.
- ``roulette_select``: probability proportional to fitness. The thesis' fitness is non-negative; a
  population with a negative fitness is shifted by its minimum (``w = f - min f``, so the worst gets
  weight 0), and all-zero weights (all fitness equal) give a uniform choice.
- ``tournament_select`` (not in the thesis, an option): the best of ``tournament_size`` drawn uniformly
  with replacement.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import Controller
from framework.schema import bounded
from plugins.learners.generational import GenerationalLearner

SELECTIONS = ("roulette", "tournament")


@dataclass
class GAConfig:
    # The thesis names N, E and G_max but gives no N, E or probabilities in its text; ours:
    population: int = bounded(50, ge=1)  # N: a common size for weight evolution; cheap with batched evaluation
    elites: int = bounded(2, ge=0)  # E: keeps the best two (the best ever survives noise-free tasks)
    generations: int = bounded(200, ge=1)  # G_max: the thesis' RBF exploration runs lasted 200 generations
    crossover_probability: float = bounded(0.8, ge=0, le=1)  # per pair: the usual 0.6-0.9 range of GA practice
    mutation_probability: float = bounded(0.1, ge=0, le=1)  # per gene (Alg. 3); per individual with block
    # operators (Alg. 4)
    mutation_scale: float = bounded(1.0, ge=0, lt=math.inf)  # half-width s of delta ~ U(-s, s): Alg. 4's
    # random(-1.0, 1.0)
    init_scale: float = bounded(1.0, ge=0, lt=math.inf)  # initial genes: initial_params() + U(-s, s)
    selection: str = "roulette"  # roulette (the thesis) | tournament
    tournament_size: int = bounded(3, ge=1)  # only for selection=tournament
    block_operators: bool = True  # Algorithms 4-5 when the controller exposes `blocks`

    def __post_init__(self):
        if self.elites > self.population:
            raise ConfigError(f"elites: must be at most population ({self.population}), got {self.elites}")
        if self.selection not in SELECTIONS:
            raise ConfigError(f"selection: one of {', '.join(SELECTIONS)}, got '{self.selection}'")


# ------------------------------------------------------------------------------------------ selection
def roulette_select(fitness: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """``k`` indices drawn with replacement, with probability proportional to fitness.

    Non-negative fitness is used as is; if any is negative all are shifted by the minimum (the worst
    individual gets weight 0). All weights zero (e.g. all fitness equal after the shift): uniform.
    """
    f = np.asarray(fitness, dtype=float)
    if f.ndim != 1 or len(f) == 0 or not np.all(np.isfinite(f)):
        raise ValueError(f"fitness must be a non-empty finite vector, got {f!r}")
    w = f - f.min() if f.min() < 0 else f
    total = w.sum()
    if not total > 0:
        return rng.integers(len(f), size=k)
    cumulative = np.cumsum(w)
    # side="right": a draw never lands on a zero-weight individual.
    idx = np.searchsorted(cumulative, rng.random(k) * cumulative[-1], side="right")
    return np.minimum(idx, len(f) - 1)


def tournament_select(fitness: np.ndarray, k: int, size: int, rng: np.random.Generator) -> np.ndarray:
    """``k`` winners, each the fittest of ``size`` individuals drawn uniformly with replacement."""
    f = np.asarray(fitness, dtype=float)
    entrants = rng.integers(len(f), size=(k, size))
    return entrants[np.arange(k), np.argmax(f[entrants], axis=1)]


def elite_indices(fitness: np.ndarray, e: int) -> np.ndarray:
    """The ``e`` fittest, best first (ties: the lower index first)."""
    return np.argsort(-np.asarray(fitness, dtype=float), kind="stable")[:e]


# ------------------------------------------------------------------------------------------ crossover
def one_point_crossover(a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Alg. 2: cut both at ``k`` in ``1..n-1``, swap the tails. ``n < 2``: copies."""
    a, b = np.array(a, dtype=float), np.array(b, dtype=float)
    if len(a) < 2:
        return a, b
    k = int(rng.integers(1, len(a)))
    return np.concatenate([a[:k], b[k:]]), np.concatenate([b[:k], a[k:]])


def _block_index(blocks: Sequence[slice], n: int) -> list[np.ndarray]:
    """Gene indices of each block; blocks must be disjoint and inside ``0..n``."""
    index = [np.arange(n)[s] for s in blocks]
    every = np.concatenate(index) if index else np.zeros(0, int)
    if len(np.unique(every)) != len(every):
        raise ValueError("controller blocks overlap")
    return index


def block_crossover(
    a: np.ndarray, b: np.ndarray, blocks: Sequence[slice], rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Alg. 5: ``k`` in ``1..h-1``; children keep blocks ``1..k`` of one parent and ``k+1..h`` of the
    other (genes outside every block stay with their parent). ``h < 2``: copies."""
    a, b = np.array(a, dtype=float), np.array(b, dtype=float)
    index = _block_index(blocks, len(a))
    if len(index) < 2:
        return a, b
    k = int(rng.integers(1, len(index)))
    tail = np.concatenate(index[k:])
    a2, b2 = a.copy(), b.copy()
    a2[tail], b2[tail] = b[tail], a[tail]
    return a2, b2


def crossover_population(
    parents: np.ndarray,
    probability: float,
    rng: np.random.Generator,
    crossover: Callable[[np.ndarray, np.ndarray, np.random.Generator], tuple] = one_point_crossover,
) -> np.ndarray:
    """Alg. 1's crossover step: an odd ``P'`` puts its first chromosome into ``P''`` unchanged; then the
    consecutive pairs ``(C, D)`` are crossed, each with ``probability`` (else copied)."""
    parents = np.asarray(parents, dtype=float)
    out = parents.copy()
    start = len(parents) % 2
    for i in range(start, len(parents) - 1, 2):
        if rng.random() < probability:
            out[i], out[i + 1] = crossover(parents[i], parents[i + 1], rng)
    return out


# ------------------------------------------------------------------------------------------- mutation
def additive_mutation(x: np.ndarray, probability: float, scale: float, rng: np.random.Generator) -> np.ndarray:
    """Alg. 3: every gene (of one chromosome or a population), with ``probability``, plus ``U(-scale, scale)``."""
    x = np.asarray(x, dtype=float)
    hit = rng.random(x.shape) < probability
    delta = rng.uniform(-scale, scale, x.shape)
    return np.where(hit, x + delta, x)


def block_mutation(
    population: np.ndarray, blocks: Sequence[slice], probability: float, scale: float, rng: np.random.Generator
) -> np.ndarray:
    """Alg. 4 per chromosome (row), with ``probability``: one block ``k`` chosen uniformly, every gene of
    it plus its own ``U(-scale, scale)``."""
    population = np.array(population, dtype=float, ndmin=2)
    n_rows, n = population.shape
    index = _block_index(blocks, n)
    hit = rng.random(n_rows) < probability
    chosen = rng.integers(len(index), size=n_rows) if index else np.zeros(n_rows, int)
    delta = rng.uniform(-scale, scale, population.shape)
    out = population.copy()
    for row in np.flatnonzero(hit):
        genes = index[chosen[row]]
        out[row, genes] += delta[row, genes]
    return out


# ------------------------------------------------------------------------------------------ the learner
class GeneticAlgorithm(GenerationalLearner):
    """The thesis' GA (Algorithm 1) with Algorithms 2-5; parameters in ``GAConfig``.

    ``fit(task, controller, rng, callback=None, checkpoint=None)`` runs until ``generations``
    populations have been evaluated in all (a restored learner continues from its state's generation),
    one ``task.evaluate`` per generation after ``controller.load(population)``. After each generation it
    calls ``callback(generation, {"best", "mean", "min", "best_ever"})`` (this generation's max, mean and
    min fitness, and the best so far), then ``checkpoint(generation, learner)``: a runner saves
    ``learner.state_dict()`` there (the constructor's ``checkpoint`` is the default). All randomness
    (initial genes, operators, and the generator handed to ``task.evaluate``) comes from ``fit``'s
    ``rng`` (or, when that is None, the one injected at construction); its bit-generator state is part
    of the state, so ``load_state_dict`` + ``fit`` continues bit for bit as an uninterrupted fit would.

    ``state_dict()`` (``plugins.learners.generational``) adds ``population`` and its ``fitness`` (the
    last evaluated; the initial, unevaluated one with ``fitness`` None at generation 0).
    """

    name = "ga"
    array_keys = ("population", "fitness")

    def __init__(
        self,
        *,
        population: int,
        elites: int,
        generations: int,
        crossover_probability: float,
        mutation_probability: float,
        mutation_scale: float,
        init_scale: float,
        selection: str,
        tournament_size: int,
        block_operators: bool,
        rng: np.random.Generator | None = None,
        checkpoint: Callable[[int, "GeneticAlgorithm"], None] | None = None,
    ):
        self.population, self.elites, self.generations = int(population), int(elites), int(generations)
        self.crossover_probability = float(crossover_probability)
        self.mutation_probability, self.mutation_scale = float(mutation_probability), float(mutation_scale)
        self.init_scale, self.selection = float(init_scale), str(selection)
        self.tournament_size, self.block_operators = int(tournament_size), bool(block_operators)
        self._blocks: list[slice] | None = None
        super().__init__(rng, checkpoint)

    def extra_state(self) -> dict[str, Any]:
        return {"population": None, "fitness": None}

    # ---------------------------------------------------------------------------------- one generation
    def blocks_of(self, controller: Controller) -> list[slice] | None:
        """The controller's RBF-unit blocks when block operators are on and it has them, else None."""
        if not self.block_operators:
            return None
        blocks = getattr(controller, "blocks", None)
        return None if blocks is None else list(blocks)

    def select(self, fitness: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
        if self.selection == "tournament":
            return tournament_select(fitness, k, self.tournament_size, rng)
        return roulette_select(fitness, k, rng)

    def next_population(
        self,
        population: np.ndarray,
        fitness: np.ndarray,
        rng: np.random.Generator,
        blocks: Sequence[slice] | None = None,
    ) -> np.ndarray:
        """Algorithm 1's creation of ``P(i+1)`` from ``P(i)`` and its fitness."""
        elites = population[elite_indices(fitness, self.elites)]
        parents = population[self.select(fitness, self.population - self.elites, rng)]
        if blocks is None:
            children = crossover_population(parents, self.crossover_probability, rng)
            children = additive_mutation(children, self.mutation_probability, self.mutation_scale, rng)
        else:
            children = crossover_population(
                parents, self.crossover_probability, rng, lambda a, b, r: block_crossover(a, b, blocks, r)
            )
            children = block_mutation(children, blocks, self.mutation_probability, self.mutation_scale, rng)
        return np.concatenate([elites, children.reshape(-1, population.shape[1])])

    # ------------------------------------------------------------------------------------ the loop's steps
    def start(self, controller: Controller, rng: np.random.Generator) -> None:
        s, n = self.state, int(controller.n_params)
        self._blocks = self.blocks_of(controller)
        if s["population"] is None:  # Alg. 1 "Start": P(0) random
            centre = np.asarray(controller.initial_params(), dtype=float).reshape(n)
            s["population"] = centre + rng.uniform(-self.init_scale, self.init_scale, (self.population, n))
            s["fitness"] = None
        if s["population"].shape != (self.population, n):
            raise ValueError(
                f"learner 'ga': the state's population is {list(s['population'].shape)}, "
                f"expected [{self.population}, {n}] (population, the controller's n_params)"
            )

    def propose(self, rng: np.random.Generator) -> np.ndarray:
        s = self.state
        if s["fitness"] is not None:
            s["population"] = self.next_population(s["population"], s["fitness"], rng, self._blocks)
        return s["population"]

    def learn(self, population: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> None:
        self.state["fitness"] = fitness
