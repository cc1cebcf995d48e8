"""The genetic algorithm learner (plugins/learners/ga.py): each operator alone, the GA as a Learner,
its block operators (thesis Alg. 4-5) and an interrupted fit resumed bit for bit."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

from framework.build import build
from framework.errors import ConfigError
from framework.testing import check_learner
from plugins.learners.ga import (
    GAConfig,
    GeneticAlgorithm,
    additive_mutation,
    block_crossover,
    block_mutation,
    crossover_population,
    elite_indices,
    one_point_crossover,
    roulette_select,
    tournament_select,
)
from tests.fixtures.conformance_toys import ConstantController, TargetTask


def make_ga(**changes) -> GeneticAlgorithm:
    """A GA with the schema's defaults but ``changes``."""
    return GeneticAlgorithm(**{**dataclasses.asdict(GAConfig()), **changes})


# Proportions from K draws have a standard deviation of at most sqrt(0.25 / K) (0.0011 for K = 200000);
# a tolerance of 0.006 is over 5 of them: a correct operator never fails (and every draw is seeded).
K = 200_000
TOL = 0.006


def rng(seed=0):
    return np.random.default_rng(seed)


def frequencies(indices, n):
    return np.bincount(indices, minlength=n) / len(indices)


# ------------------------------------------------------------------------------------------ selection
def test_roulette_picks_in_proportion_to_fitness():
    f = np.array([1.0, 2.0, 3.0, 4.0])
    assert np.abs(frequencies(roulette_select(f, K, rng()), 4) - f / f.sum()).max() < TOL


def test_roulette_shifts_negative_fitness_by_the_minimum():
    got = frequencies(roulette_select(np.array([-3.0, -1.0, 1.0]), K, rng()), 3)
    assert got[0] == 0.0  # the worst has weight 0 after the shift
    assert np.abs(got - [0.0, 1 / 3, 2 / 3]).max() < TOL


@pytest.mark.parametrize("f", [[-2.0, -2.0, -2.0, -2.0], [0.0, 0.0, 0.0, 0.0], [5.0, 5.0, 5.0, 5.0]])
def test_roulette_with_equal_fitness_is_uniform(f):
    assert np.abs(frequencies(roulette_select(np.array(f), K, rng()), 4) - 0.25).max() < TOL


def test_roulette_never_picks_zero_fitness_and_refuses_nan():
    assert set(roulette_select(np.array([0.0, 1.0, 0.0, 2.0]), 10_000, rng())) == {1, 3}
    with pytest.raises(ValueError):
        roulette_select(np.array([1.0, np.nan]), 3, rng())


def test_tournament_winner_distribution():
    # Fitness ranks 0..3, two entrants with replacement: P(winner = i) = ((i+1)^2 - i^2) / 16.
    got = frequencies(tournament_select(np.array([0.0, 1.0, 2.0, 3.0]), K, 2, rng()), 4)
    assert np.abs(got - np.array([1, 3, 5, 7]) / 16).max() < TOL
    assert set(tournament_select(np.array([3.0, 9.0, 1.0]), 500, 60, rng())) == {1}


def test_elite_indices_are_the_best_first():
    assert elite_indices(np.array([0.1, 5.0, -2.0, 3.0]), 2).tolist() == [1, 3]
    assert elite_indices(np.array([1.0, 2.0]), 0).tolist() == []


# ------------------------------------------------------------------------------------------ crossover
def test_one_point_crossover_swaps_tails_and_preserves_genes():
    a, b = np.arange(10.0), 100 + np.arange(10.0)
    g = rng()
    cuts = set()
    for _ in range(500):
        c, d = one_point_crossover(a, b, g)
        assert np.array_equal(np.sort(np.concatenate([c, d])), np.sort(np.concatenate([a, b])))
        assert np.array_equal(c + d, a + b)  # position by position, the two genes are kept
        k = int(np.argmax(c >= 100))
        assert 1 <= k <= 9 and np.array_equal(c, np.concatenate([a[:k], b[k:]]))
        assert np.array_equal(d, np.concatenate([b[:k], a[k:]]))
        cuts.add(k)
    assert cuts == set(range(1, 10))  # every cut point inside the chromosome occurs


def test_crossover_respects_its_probability():
    parents = np.stack([np.full(6, float(i)) for i in range(4000)])
    for p in (0.0, 0.3, 1.0):
        out = crossover_population(parents, p, rng())
        changed = (out != parents).any(axis=1)[::2]
        assert abs(changed.mean() - p) < 0.05  # sd of the rate over 2000 pairs <= 0.011
        assert np.array_equal(np.sort(out, axis=0), np.sort(parents, axis=0))


def test_odd_population_keeps_the_first_parent_and_pairs_the_rest():
    parents = np.stack([np.full(5, float(i)) for i in range(5)])
    out = crossover_population(parents, 1.0, rng())
    assert np.array_equal(out[0], parents[0])
    for i in (1, 3):  # pairs (1, 2) and (3, 4) were crossed with each other only
        assert set(np.unique(out[i : i + 2])) == {float(i), float(i + 1)}
        assert (out[i] != parents[i]).any()


# ------------------------------------------------------------------------------------------- mutation
def test_additive_mutation_changes_one_gene_per_chromosome_with_its_probability():
    x = np.zeros((20000, 10))
    out = additive_mutation(x, 0.2, 0.5, rng())
    hit = out != 0
    rows = hit.any(axis=1)
    assert abs(rows.mean() - 0.2) < TOL  # the probability is per chromosome (Alg. 1's mutation step)
    assert (hit.sum(axis=1) <= 1).all()  # Alg. 3: one gene
    assert np.abs(frequencies(np.argmax(hit[rows], axis=1), 10) - 0.1).max() < 0.02  # chosen uniformly
    delta = out[hit]
    assert np.abs(delta).max() <= 0.5 and np.abs(delta).max() > 0.49
    assert abs(np.abs(delta).mean() - 0.25) < 0.01  # |U(-s, s)| has mean s / 2
    assert abs(delta.mean()) < 0.01
    assert np.array_equal(additive_mutation(x, 0.0, 0.5, rng()), x)
    only = additive_mutation(x, 1.0, 0.5, rng(), genes=np.array([2, 7]))
    assert (only != 0).any(axis=1).all() and not (only[:, [0, 1, 3, 4, 5, 6, 8, 9]] != 0).any()


def test_every_network_gets_the_same_mutation_probability_per_chromosome():
    """Table 1.4 and Fig. 1.15 compare networks: an RBF's block mutation and an MLP's gene mutation hit a
    chromosome with the same probability (not per gene for one and per chromosome for the other)."""
    x = np.zeros((20000, 12))
    flat = (additive_mutation(x, 0.3, 1.0, rng(1)) != 0).any(axis=1).mean()
    blocked = (block_mutation(x, BLOCKS_OF_4, 0.3, 1.0, rng(2)) != 0).any(axis=1).mean()
    assert abs(flat - 0.3) < TOL and abs(blocked - 0.3) < TOL


BLOCKS_OF_4 = [slice(0, 4), slice(4, 8), slice(8, 12)]


# ----------------------------------------------------------------------------------- block operators
BLOCKS = [slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12)]


class BlockController(ConstantController):
    """A ConstantController whose 12 parameters are 4 'RBF units' of 3 (centre, width, weight)."""

    def __init__(self):
        super().__init__(n_inputs=1, n_outputs=12)

    @property
    def blocks(self):
        return list(BLOCKS)


def test_block_crossover_cuts_only_on_block_boundaries():
    a, b = np.arange(12.0), 100 + np.arange(12.0)
    g = rng()
    cuts = set()
    for _ in range(300):
        c, d = block_crossover(a, b, BLOCKS, g)
        assert np.array_equal(c + d, a + b)
        k = int(np.argmax(c >= 100))
        assert k in (3, 6, 9) and np.array_equal(c, np.concatenate([a[:k], b[k:]]))
        cuts.add(k)
    assert cuts == {3, 6, 9}


def test_block_crossover_of_non_contiguous_blocks_moves_whole_units():
    blocks = [slice(0, 4, 2), slice(1, 4, 2), slice(4, 6)]  # genes {0, 2}, {1, 3}, {4, 5}
    a, b = np.zeros(6), np.ones(6)
    for seed in range(50):
        c, _ = block_crossover(a, b, blocks, rng(seed))
        for s in blocks:
            assert len(set(c[s])) == 1


def test_block_mutation_changes_one_whole_block():
    pop = np.zeros((2000, 12))
    out = block_mutation(pop, BLOCKS, 0.5, 1.0, rng())
    changed = out != 0
    rows = changed.any(axis=1)
    assert abs(rows.mean() - 0.5) < 0.05  # the probability is per individual (Alg. 4)
    for row in changed[rows]:
        whole = [row[s].all() for s in BLOCKS]
        assert sum(whole) == 1 and row.sum() == 3
    assert np.abs(out).max() <= 1.0


def test_the_ga_uses_block_operators_for_a_controller_with_blocks():
    population = rng(1).standard_normal((9, 12))
    fitness = rng(2).standard_normal(9)
    ga = make_ga(population=9, elites=1, crossover_probability=1.0, mutation_probability=0.0)
    blocks = ga.blocks_of(BlockController())
    assert blocks == BLOCKS
    children = ga.next_population(population, fitness, rng(3), blocks)
    for child in children:
        for s in BLOCKS:  # every unit is some parent's unit, whole
            assert any(np.array_equal(child[s], parent[s]) for parent in population)
    flat = ga.next_population(population, fitness, rng(3), None)
    assert not all(any(np.array_equal(c[s], p[s]) for p in population) for c in flat for s in BLOCKS)
    assert make_ga(block_operators=False).blocks_of(BlockController()) is None


def test_ga_with_blocks_learns():
    target = np.linspace(-1.0, 1.0, 12)
    ga = make_ga(population=30, elites=2, generations=40, mutation_probability=0.5, mutation_scale=0.3)
    result = ga.fit(TargetTask(target=target, noise=0.0), BlockController(), rng())
    assert result.best_fitness > -0.5 and result.history[0]["best"] < result.best_fitness


# --------------------------------------------------------------------------------------- the learner
def small(**kwargs):
    return make_ga(**{"population": 12, "elites": 2, "generations": 6, **kwargs})


def test_check_learner():
    check_learner(small, TargetTask(), lambda: ConstantController())
    check_learner(lambda: small(selection="tournament", population=7, elites=0), TargetTask(), ConstantController)


def test_built_from_its_config_with_an_injected_generator():
    ga = build("learner", {"plugin": "ga", "population": 8, "generations": 3}, seed=0)
    assert isinstance(ga, GeneticAlgorithm) and ga.population == 8 and ga.rng is not None
    result = ga.fit(TargetTask(), ConstantController(), None)
    again = build("learner", {"plugin": "ga", "population": 8, "generations": 3}, seed=0)
    assert np.array_equal(result.best_params, again.fit(TargetTask(), ConstantController(), None).best_params)
    with pytest.raises(ConfigError, match=r"^learner.elites: must be at most population \(4\), got 5"):
        build("learner", {"plugin": "ga", "population": 4, "elites": 5}, seed=0)
    with pytest.raises(ConfigError, match=r"^learner.selection: one of roulette, tournament, got 'rank'"):
        build("learner", {"plugin": "ga", "selection": "rank"}, seed=0)


def test_one_evaluation_per_generation_callback_and_elites():
    class Counting(TargetTask):
        calls = 0

        def evaluate(self, controller, g):
            Counting.calls += 1
            assert controller.rows == 12
            return super().evaluate(controller, g)

    seen = []
    result = small(generations=8).fit(
        Counting(noise=0.0), ConstantController(), rng(), callback=lambda g, s: seen.append((g, s))
    )
    assert Counting.calls == 8 and [g for g, _ in seen] == list(range(8))
    assert all({"best", "mean", "min"} <= set(s) and s["min"] <= s["mean"] <= s["best"] for _, s in seen)
    best = [s["best"] for _, s in seen]
    assert best == sorted(best)  # noise-free: the elites survive, so the best never gets worse
    assert result.best_fitness == max(best) and len(result.history) == 8


def test_elites_are_copied_unchanged():
    population = rng(1).standard_normal((10, 5))
    fitness = rng(2).standard_normal(10)
    ga = make_ga(population=10, elites=3, crossover_probability=1.0, mutation_probability=1.0)
    new = ga.next_population(population, fitness, rng(3))
    assert np.array_equal(new[:3], population[elite_indices(fitness, 3)])
    assert new.shape == (10, 5) and not any(np.array_equal(c, p) for c in new[3:] for p in population)


def random_search_best(n_evals, n_params, scale, task, g):
    samples = g.uniform(-scale, scale, (n_evals, n_params))
    controller = ConstantController(n_outputs=n_params)
    controller.load(samples)
    return float(task.evaluate(controller, g).max())


def test_ga_beats_pure_random_search_at_equal_evaluations():
    target = np.array([0.5, -1.0, 2.0, 1.5, -0.5, 0.0])
    task = TargetTask(target=target, noise=0.0)
    for seed in range(5):
        ga = make_ga(
            population=20, elites=2, generations=20, init_scale=3.0, mutation_probability=0.2, mutation_scale=0.5
        )
        got = ga.fit(task, ConstantController(n_outputs=6), rng(seed)).best_fitness
        assert got > random_search_best(400, 6, 3.0, task, rng(seed)), seed


def test_resume_from_state_dict_is_bit_identical():
    task, make = TargetTask(noise=0.05), lambda n: make_ga(population=9, elites=1, generations=n)
    straight = make(6).fit(task, ConstantController(), rng(7))

    saved = []
    first = make(3)
    first.fit(task, ConstantController(), rng(7), checkpoint=lambda g, learner: saved.append(learner.state_dict()))
    assert [s["generation"] for s in saved] == [1, 2, 3]
    state = pickle.loads(pickle.dumps(first.state_dict()))  # plain data: survives a file
    resumed = make(6)
    resumed.load_state_dict(state)
    calls = []
    # The generator given is ignored: the state's generator continues where it stopped.
    result = resumed.fit(task, ConstantController(), rng(999), callback=lambda g, s: calls.append(g))
    assert calls == [3, 4, 5]
    assert np.array_equal(result.best_params, straight.best_params)
    assert result.best_fitness == straight.best_fitness and result.history == straight.history
    # the last generation evaluated (what the evolve runner reselects from) is restored as well
    assert straight.final_population.shape == (9, 3) and straight.final_fitness.shape == (9,)
    assert np.array_equal(result.final_population, straight.final_population)
    assert np.array_equal(result.final_fitness, straight.final_fitness)
    assert straight.final_fitness.max() == straight.history[-1]["best"]
    finished = make(6)
    finished.load_state_dict(
        {
            k: v
            for k, v in pickle.loads(pickle.dumps(resumed.state_dict())).items()
            if k not in ("last_population", "last_fitness")
        }
    )  # a checkpoint from before they were kept
    assert finished.fit(task, ConstantController(), rng(0)).final_population is None

    # From an earlier checkpoint (after generation 1) too.
    again = make(6)
    again.load_state_dict(saved[0])
    assert np.array_equal(again.fit(task, ConstantController(), rng(0)).best_params, straight.best_params)


def test_block_operators_with_the_rbf_controller():
    rbf = pytest.importorskip("plugins.controllers.rbf")
    controller = rbf.RBF(rbf.RBFConfig(units=3), n_inputs=2, n_outputs=2)
    ga = make_ga(population=8, elites=0, crossover_probability=1.0, mutation_probability=0.0)
    blocks = ga.blocks_of(controller)
    assert blocks[:3] == controller.unit_blocks
    population = rng(1).standard_normal((8, controller.n_params))
    children = ga.next_population(population, np.arange(8.0), rng(2), blocks)
    for child in children:
        for s in controller.unit_blocks:
            assert any(np.array_equal(child[s], parent[s]) for parent in population)


def test_only_the_free_genes_are_crossed_and_mutated():
    population = rng(1).standard_normal((9, 12))
    population[:, :6] = np.arange(6.0)  # genes 0-5 fixed, the same in every chromosome
    ga = make_ga(population=9, elites=1, crossover_probability=1.0, mutation_probability=1.0)
    free = np.arange(6, 12)
    children = ga.next_population(population, np.arange(9.0), rng(2), [np.array([0, 1, 2]), np.array([3, 4, 5])], free)
    assert np.array_equal(children[:, :6], population[:, :6])
    changed = ~np.isclose(children[1:, None, 6:], population[None, :, 6:]).all(axis=2).any(axis=1)
    assert changed.all()  # every child's free part differs from every parent's (each was mutated)


def test_three_step_learning_fixes_kmeans_centres_and_widths_and_evolves_the_output_weights():
    """Thesis 1.1.3: centres by k-means on the inputs the robot meets, widths covering them, the GA on
    the output weights only: every individual keeps the same centres and widths (those of
    ``three_step`` on the sampled inputs), and the output weights evolve."""
    from tests.learning.builders import obstacle_avoidance

    task, controller = obstacle_avoidance(steps=40, fused=False)  # the generic loop: no kernel to compile
    ga = make_ga(population=8, elites=1, generations=3, three_step=True)
    result = ga.fit(task, controller, rng(0))
    final = result.final_population
    fixed = np.setdiff1d(np.arange(controller.n_params), controller.output_indices)
    assert np.allclose(final[:, fixed], final[0, fixed]) and np.allclose(result.best_params[fixed], final[0, fixed])
    centres = final[0].reshape(-1)[: controller.units * controller.block_size].reshape(controller.units, -1)[:, :3]
    assert len(np.unique(centres.round(9), axis=0)) == controller.units  # k-means: distinct centres
    assert np.ptp(final[:, controller.output_indices], axis=0).max() > 0  # the weights vary and evolve
    assert not np.allclose(final[0, fixed], controller.initial_params()[fixed])
