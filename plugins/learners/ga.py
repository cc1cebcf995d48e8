"""The genetic algorithm of the thesis (chapter 1, Algorithms 1-5) as a ``Learner``.

Algorithm 1 (the skeleton): a population of ``N`` floating-point chromosomes (one controller
parameter vector each, "direct floating-point encoding") is evaluated once per generation; the ``E``
best go unchanged into the next population; the selection operator (roulette wheel in all of the
thesis' experiments) chooses ``N - E`` parents ``P'``; the crossover step copies the first parent
unchanged into ``P''`` when ``P'`` is odd, then crosses consecutive pairs ``(C, D)`` (each pair with
``crossover_probability``); the mutation step applies the mutation operator to every chromosome of
``P''``, each with ``mutation_probability`` ("both the crossover and mutation are applied with
certain probabilities only"). After ``G_max`` generations the best individual found is returned.

The operators depend on the network ("the exact form of these operators depends on the type of
neural network"), and every network gets its own with the same probabilities:

- a flat chromosome (MLP, Elman: 1.1.1-1.1.2, "one-point crossover (Algorithm 2) and additive
  mutation (Algorithm 3)"): ``one_point_crossover`` cuts at a gene ``k`` in ``1..n-1`` and swaps the
  tails; ``additive_mutation`` adds ``delta ~ U(-s, s)`` to one gene chosen uniformly. The body of
  Algorithm 3 is a figure missing from our copy of the thesis; this is Algorithm 4 with one-gene
  blocks, as Algorithm 5 is Algorithm 2 with cuts between blocks.
- an RBF network (1.1.3, the controller's ``blocks``, one per unit ``B_k = (c_k, b_k, w_k)``, eq.
  1.6-1.7): ``block_crossover`` (Alg. 5) cuts between blocks ``k`` and ``k+1`` (``k`` in
  ``1..h-1``); ``block_mutation`` (Alg. 4) picks one block uniformly and adds ``U(-s, s)`` to every
  one of its genes. Every slice in ``blocks`` is one block: the RBF controller's ``blocks`` end with
  its output biases' slice (not in the thesis' eq. 1.7), swapped and mutated whole like one more
  unit. ``block_operators: false`` gives an RBF the flat operators.

``mutation_scale`` is the half-width ``s`` of a *uniform* range (Alg. 4: ``delta <- random(-1.0,
1.0)``, default 1.0). With ``three_step`` an RBF controller learns as 1.1.3's "learning algorithm that
we use for RBF networks": its centres by k-means on the inputs the robot meets and its widths so that
the units cover them (``plugins.controllers.rbf.three_step``), fixed; the GA then evolves only the
output weights and biases (``RBF.output_indices``), each block restricted to them. The inputs are
those of one traced trial per start of ``trials`` random policies of ``P(0)``'s distribution.

``roulette_select``: probability proportional to fitness. The thesis' fitness is non-negative; a
population with a negative fitness is shifted by its minimum (``w = f - min f``, so the worst gets
weight 0), and all-zero weights (all fitness equal) give a uniform choice. ``tournament_select``
(not in the thesis, an option): the best of ``tournament_size`` drawn uniformly with replacement.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import Controller, EpisodicTask, Task
from framework.schema import bounded
from plugins.controllers.rbf import RBF, three_step
from plugins.learners.generational import GenerationalLearner

SELECTIONS = ("roulette", "tournament")


@dataclass
class GAConfig:
    # The thesis names N, E and G_max but gives no N, E or probabilities in its text; ours:
    population: int = bounded(50, ge=1)  # N: a common size for weight evolution; cheap with batched evaluation
    elites: int = bounded(2, ge=0)  # E: keeps the best two (the best ever survives noise-free tasks)
    generations: int = bounded(200, ge=1)  # G_max: the thesis' RBF exploration runs lasted 200 generations
    crossover_probability: float = bounded(0.8, ge=0, le=1)  # per pair: the usual 0.6-0.9 range of GA practice
    mutation_probability: float = bounded(1.0, ge=0, le=1)  # per chromosome, every network: Alg. 1 mutates
    # "every chromosome"
    mutation_scale: float = bounded(1.0, ge=0, lt=math.inf)  # half-width s of delta ~ U(-s, s): Alg. 4's
    # random(-1.0, 1.0)
    init_scale: float = bounded(1.0, ge=0, lt=math.inf)  # initial genes: initial_params() + U(-s, s)
    selection: str = "roulette"  # roulette (the thesis) | tournament
    tournament_size: int = bounded(3, ge=1)  # only for selection=tournament
    block_operators: bool = True  # Algorithms 4-5 when the controller exposes `blocks`
    three_step: bool = False  # an RBF's centres and widths from its inputs, the GA on its output weights (1.1.3);
    # other networks learn every parameter (a comparison's MLP and Elman variants share the node)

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


def _block_index(blocks: Sequence[slice | np.ndarray], n: int) -> list[np.ndarray]:
    """Gene indices of each block (a slice or an index array); blocks must be disjoint and inside ``0..n``."""
    index = [np.arange(n)[s] for s in blocks]
    every = np.concatenate(index) if index else np.zeros(0, int)
    if len(np.unique(every)) != len(every):
        raise ValueError("controller blocks overlap")
    return index


def block_crossover(
    a: np.ndarray, b: np.ndarray, blocks: Sequence[slice | np.ndarray], rng: np.random.Generator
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
def additive_mutation(
    population: np.ndarray, probability: float, scale: float, rng: np.random.Generator, genes: np.ndarray | None = None
) -> np.ndarray:
    """Alg. 3 per chromosome (row), with ``probability``: one gene chosen uniformly (of ``genes``, default
    all) plus ``U(-scale, scale)``: Alg. 4 with blocks of one gene."""
    population = np.array(population, dtype=float, ndmin=2)
    genes = np.arange(population.shape[1]) if genes is None else np.asarray(genes)
    return block_mutation(population, [genes[i : i + 1] for i in range(len(genes))], probability, scale, rng)


def block_mutation(
    population: np.ndarray,
    blocks: Sequence[slice | np.ndarray],
    probability: float,
    scale: float,
    rng: np.random.Generator,
) -> np.ndarray:
    """Alg. 4 per chromosome (row), with ``probability``: one block ``k`` chosen uniformly (a slice or the
    indices of its genes), every gene of it plus its own ``U(-scale, scale)``."""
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
        three_step: bool,
        rng: np.random.Generator | None = None,
        checkpoint: Callable[[int, "GeneticAlgorithm"], None] | None = None,
    ):
        self.population, self.elites, self.generations = int(population), int(elites), int(generations)
        self.crossover_probability = float(crossover_probability)
        self.mutation_probability, self.mutation_scale = float(mutation_probability), float(mutation_scale)
        self.init_scale, self.selection = float(init_scale), str(selection)
        self.tournament_size, self.block_operators = int(tournament_size), bool(block_operators)
        self.three_step = bool(three_step)
        self._blocks: list[slice | np.ndarray] | None = None  # in the coordinates of the evolved genes
        self._free: np.ndarray | None = None  # the genes the GA evolves (None: all)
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

    def operators(self, controller: Controller) -> str:
        """In words, what this GA does to ``controller``'s chromosomes (for reports)."""
        rbf_three_step = self.three_step and isinstance(controller, RBF)
        blocks = self.blocks_of(controller) is not None
        evolved = (
            "its output weights and biases only, centres by k-means and widths covering them (1.1.3's three-step learning)"
            if rbf_three_step
            else "every parameter"
        )
        crossover = "block crossover between units (Alg. 5)" if blocks else "one-point crossover (Alg. 2)"
        mutation = (
            "additive mutation of one unit's block (Alg. 4)" if blocks else "additive mutation of one gene (Alg. 3)"
        )
        return (
            f"the GA on {evolved}: {crossover} with probability {self.crossover_probability:g} per pair, "
            f"{mutation}, U(-{self.mutation_scale:g}, {self.mutation_scale:g}), with probability "
            f"{self.mutation_probability:g} per chromosome; population {self.population}, elites {self.elites}, "
            f"{self.selection} selection"
        )

    def select(self, fitness: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
        if self.selection == "tournament":
            return tournament_select(fitness, k, self.tournament_size, rng)
        return roulette_select(fitness, k, rng)

    def next_population(
        self,
        population: np.ndarray,
        fitness: np.ndarray,
        rng: np.random.Generator,
        blocks: Sequence[slice | np.ndarray] | None = None,
        free: np.ndarray | None = None,
    ) -> np.ndarray:
        """Algorithm 1's creation of ``P(i+1)`` from ``P(i)`` and its fitness. With ``free`` only those
        genes are crossed and mutated (``blocks`` then index into them); the others stay the parent's."""
        elites = population[elite_indices(fitness, self.elites)]
        parents = population[self.select(fitness, self.population - self.elites, rng)]
        genes = parents if free is None else parents[:, free]
        if blocks is None:
            genes = crossover_population(genes, self.crossover_probability, rng)
            genes = additive_mutation(genes, self.mutation_probability, self.mutation_scale, rng)
        else:
            genes = crossover_population(
                genes, self.crossover_probability, rng, lambda a, b, r: block_crossover(a, b, blocks, r)
            )
            genes = block_mutation(genes, blocks, self.mutation_probability, self.mutation_scale, rng)
        children = genes
        if free is not None:
            children = parents.copy()
            children[:, free] = genes
        return np.concatenate([elites, children.reshape(-1, population.shape[1])])

    # ------------------------------------------------------------------------------------ the loop's steps
    def start(self, controller: Controller, rng: np.random.Generator, task: Task | None = None) -> None:
        s, n = self.state, int(controller.n_params)
        self._blocks, self._free = self.blocks_of(controller), None
        if self.three_step and isinstance(controller, RBF):
            self._free = np.asarray(controller.output_indices)
            if self._blocks is not None:
                within = [np.flatnonzero(np.isin(self._free, np.arange(n)[b])) for b in self._blocks]
                self._blocks = [b for b in within if len(b)]
        if s["population"] is None:  # Alg. 1 "Start": P(0) random
            centre = np.asarray(controller.initial_params(), dtype=float).reshape(n)
            noise = rng.uniform(-self.init_scale, self.init_scale, (self.population, n))
            if self._free is not None:
                centre = self.centres_and_widths(task, controller, centre + noise, rng)
                noise[:, np.setdiff1d(np.arange(n), self._free)] = 0.0
            s["population"] = centre + noise
            s["fitness"] = None
        if s["population"].shape != (self.population, n):
            raise ValueError(
                f"learner 'ga': the state's population is {list(s['population'].shape)}, "
                f"expected [{self.population}, {n}] (population, the controller's n_params)"
            )

    def centres_and_widths(self, task: Task | None, controller: RBF, randoms: np.ndarray, rng) -> np.ndarray:
        """Steps 1-2 of the three-step learning: ``three_step`` on the inputs of one traced trial per start
        of the first ``trials`` random policies ``randoms`` (policy p traced in trial p mod trials)."""
        if not isinstance(task, EpisodicTask):
            raise ValueError("learner 'ga': three_step samples the inputs of an EpisodicTask (fit passes it)")
        policies = randoms[: task.trials]
        samples = []
        for p in range(len(policies)):
            controller.load(policies)
            traced = task.diagnostics(controller, rng, episode=p * task.trials + p % task.trials)
            samples.append(np.asarray(traced["inputs"]).reshape(-1, controller.n_inputs))
        return three_step(controller, np.concatenate(samples), rng)

    def propose(self, rng: np.random.Generator) -> np.ndarray:
        s = self.state
        if s["fitness"] is not None:
            s["population"] = self.next_population(s["population"], s["fitness"], rng, self._blocks, self._free)
        return s["population"]

    def learn(self, population: np.ndarray, fitness: np.ndarray, rng: np.random.Generator) -> None:
        self.state["fitness"] = fitness
