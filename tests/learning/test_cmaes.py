"""The CMA-ES and random-search learners (plugins/learners/cmaes.py, random_search.py): conformance,
determinism without numpy's global random state, interrupted fits resumed bit for bit, config errors,
and both against the GA on the obstacle-avoidance task."""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np
import pytest

from framework import checkpoints
from framework.build import build, resolve
from framework.errors import ConfigError
from framework.testing import check_learner
from plugins.learners.cmaes import CMAES, CMAESConfig
from plugins.learners.ga import GAConfig, GeneticAlgorithm
from plugins.learners.random_search import RandomSearch, RandomSearchConfig
from tests.fixtures.conformance_toys import ConstantController, TargetTask
from tests.learning.builders import obstacle_avoidance


def rng(seed=0):
    return np.random.default_rng(seed)


def cmaes(**kwargs):
    return CMAES(**{"population": 8, "generations": 6, "sigma0": 0.5, **kwargs})


def random_search(**kwargs):
    return RandomSearch(**{"population": 8, "generations": 6, "init_scale": 1.0, **kwargs})


LEARNERS = pytest.mark.parametrize("make", [cmaes, random_search], ids=["cmaes", "random_search"])


class RecordingController(ConstantController):
    """A ConstantController that keeps every population loaded into it."""

    def __init__(self):
        self.loaded = []
        super().__init__()
        self.loaded.clear()  # the constructor's own placeholder row

    def load(self, params):
        super().load(params)
        self.loaded.append(self.params.copy())


# ------------------------------------------------------------------------------------- the contract
@LEARNERS
def test_check_learner(make):
    check_learner(make, TargetTask(), ConstantController)
    check_learner(
        lambda: make(population=3),
        TargetTask(target=np.linspace(-1, 1, 7)),
        lambda: ConstantController(n_outputs=7),
        seed=4,
    )


@pytest.mark.parametrize("cls, schema", [(CMAES, CMAESConfig), (RandomSearch, RandomSearchConfig)])
def test_constructor_takes_exactly_the_schema_fields_without_defaults(cls, schema):
    parameters = inspect.signature(cls).parameters
    fields = [f.name for f in dataclasses.fields(schema)]
    assert list(parameters) == [*fields, "rng", "checkpoint"]
    assert all(
        parameters[f].kind is inspect.Parameter.KEYWORD_ONLY and parameters[f].default is inspect.Parameter.empty
        for f in fields
    )


@LEARNERS
def test_one_evaluation_per_generation_callback_checkpoint_and_history(make):
    rows = []

    class Counting(TargetTask):
        def evaluate(self, controller, g):
            rows.append(controller.rows)
            return super().evaluate(controller, g)

    seen, saved = [], []
    learner = make(generations=5)
    result = learner.fit(
        Counting(),
        ConstantController(),
        rng(),
        callback=lambda g, s: seen.append((g, s)),
        checkpoint=lambda g, lrn: saved.append((g, lrn.state_dict()["generation"])),
    )
    assert rows == [8] * 5 and [g for g, _ in seen] == list(range(5))
    assert saved == [(g, g + 1) for g in range(5)]
    assert all(
        set(s) == {"best", "mean", "min", "best_ever"} and s["min"] <= s["mean"] <= s["best"] <= s["best_ever"]
        for _, s in seen
    )
    assert [h["generation"] for h in result.history] == list(range(5))
    assert result.best_fitness == max(s["best"] for _, s in seen) == result.history[-1]["best_ever"]


def test_cmaes_maximises_the_fitness():
    # cma minimises: told the fitness itself (not its negation) it would run away from the target.
    target = np.array([0.5, -1.0, 2.0, 1.5, -0.5, 0.0])
    result = cmaes(population=10, generations=60).fit(
        TargetTask(target=target, noise=0.0), ConstantController(n_outputs=6), rng()
    )
    assert result.best_fitness > -1e-3
    assert np.abs(result.best_params - target).max() < 0.05


def test_cmaes_starts_from_the_initial_params_and_random_search_samples_around_them():
    class Offset(RecordingController):
        def initial_params(self):
            return np.full(3, 10.0)

    first = []
    for make in (cmaes, random_search):
        controller = Offset()
        make(generations=3).fit(TargetTask(), controller, rng())
        first.append(controller.loaded[0] - 10.0)
    assert abs(first[0].mean()) < 0.5 and np.abs(first[0]).max() < 2.5  # 24 x N(0, 0.5^2): 5 sd of the mean, of one
    assert 0.5 < np.abs(first[1]).max() <= 1.0  # 24 x U(-1, 1)


def test_built_from_their_configs_with_an_injected_generator():
    for node in (
        {"plugin": "cmaes", "population": 6, "generations": 3},
        {"plugin": "random_search", "population": 6, "generations": 3},
    ):
        learner = build("learner", node, seed=0)
        assert learner.rng is not None and learner.population == 6
        result = learner.fit(TargetTask(), ConstantController(), None)
        again = build("learner", node, seed=0).fit(TargetTask(), ConstantController(), None)
        assert np.array_equal(result.best_params, again.best_params)


# ------------------------------------------------------------------------------------ configuration
@pytest.mark.parametrize(
    "plugin, field, value",
    [
        ("cmaes", "sigma0", 0.0),
        ("cmaes", "sigma0", -0.5),
        ("cmaes", "sigma0", float("nan")),
        ("cmaes", "sigma0", float("inf")),
        ("cmaes", "population", 1),
        ("cmaes", "generations", 0),
        ("random_search", "init_scale", -1.0),
        ("random_search", "init_scale", float("nan")),
        ("random_search", "population", 0),
        ("random_search", "generations", 0),
    ],
)
def test_bad_parameters_are_one_line_config_errors(plugin, field, value):
    """Refused by the schema, when the config is checked: before any run folder or learner exists."""
    with pytest.raises(ConfigError) as error:
        resolve("learner", {"plugin": plugin, field: value})
    message = str(error.value)
    assert "\n" not in message and message.startswith(f"learner.{field}: must be") and str(value) in message


def test_bad_parameters_from_a_config_node():
    with pytest.raises(ConfigError, match="sigma0"):
        build("learner", {"plugin": "cmaes", "sigma0": -1.0}, seed=0)


# ------------------------------------------------------------------------------------- determinism
@LEARNERS
def test_same_seed_same_run_other_seed_other_run(make):
    def run(seed):
        controller = RecordingController()
        result = make().fit(TargetTask(noise=0.05), controller, rng(seed))
        return result, controller.loaded

    (a, loaded_a), (b, loaded_b), (c, _) = run(3), run(3), run(4)
    assert np.array_equal(a.best_params, b.best_params) and a.best_fitness == b.best_fitness
    assert a.history == b.history and all(np.array_equal(x, y) for x, y in zip(loaded_a, loaded_b))
    assert not np.array_equal(a.best_params, c.best_params)


@LEARNERS
def test_numpy_global_random_state_is_neither_used_nor_changed(make):
    np.random.seed(12345)
    before = np.random.get_state()
    first = make().fit(TargetTask(noise=0.05), ConstantController(), rng(1))
    after = np.random.get_state()
    assert after[0] == before[0] and np.array_equal(after[1], before[1]) and after[2:] == before[2:]
    np.random.seed(999)  # another global state: the same run
    second = make().fit(TargetTask(noise=0.05), ConstantController(), rng(1))
    assert np.array_equal(first.best_params, second.best_params) and first.history == second.history


# ------------------------------------------------------------------------------------- checkpoints
def plain(value) -> bool:
    """Only what any pickle holds without importing a class of ours or of a library."""
    if isinstance(value, dict):
        return all(isinstance(k, str) and plain(v) for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return all(plain(v) for v in value)
    if isinstance(value, np.ndarray):
        return value.dtype.kind in "biuf"
    return value is None or isinstance(value, (bool, int, float, str, bytes))


@LEARNERS
def test_state_is_plain_data(make):
    learner = make()
    learner.fit(TargetTask(), ConstantController(), rng())
    assert plain(learner.state_dict())


@LEARNERS
def test_interrupted_fit_resumed_from_a_checkpoint_file_is_bit_identical(make):
    task = TargetTask(noise=0.05)  # the noise comes from the generator handed to evaluate: it must continue too
    straight_controller = RecordingController()
    straight = make(generations=7).fit(task, straight_controller, rng(7))

    saved = []
    make(generations=4).fit(
        task,
        ConstantController(),
        rng(7),
        checkpoint=lambda g, learner: saved.append(checkpoints.dumps(learner.state_dict(), {})),
    )
    for g in (1, 4):  # killed after generation 1, and after the last one of a shorter run
        resumed, controller = make(generations=7), RecordingController()
        resumed.load_state_dict(checkpoints.loads(saved[g - 1])[1])  # no pickle: arrays and JSON
        calls = []
        # The generator given is ignored: the state's generator continues where it stopped.
        result = resumed.fit(task, controller, rng(999), callback=lambda g, s, calls=calls: calls.append(g))
        assert calls == list(range(g, 7))
        assert np.array_equal(result.best_params, straight.best_params)
        assert result.best_fitness == straight.best_fitness and result.history == straight.history
        assert all(np.array_equal(x, y) for x, y in zip(controller.loaded, straight_controller.loaded[g:]))


def test_a_state_for_another_controller_is_refused():
    learner = cmaes()
    learner.fit(TargetTask(), ConstantController(), rng())
    other = cmaes(generations=9)
    other.load_state_dict(learner.state_dict())
    with pytest.raises(ValueError, match="n_params"):
        other.fit(TargetTask(target=(1.0, 2.0)), ConstantController(n_outputs=2), rng())


# ------------------------------------------------------------------------- against random search
def test_ga_and_cmaes_beat_random_search_at_equal_evaluations():
    """120 evaluations each (population 20 x 6 generations, 2 trials of 100 steps), 5 seeds, every learner
    at its schema's defaults otherwise.

    The best found cannot tell them apart at this budget (in 100 steps the best any learner finds,
    even in 1500 evaluations, random search reaches too). What separates a learner from random search
    is where it samples after the same evaluations: the mean fitness of its last generation (measured
    on the training maze as drawn now: random search 0.44, GA 0.87, CMA-ES 0.74). Random search's is
    the mean of 20 samples of a fitness with a standard deviation of about 0.45, so its 5-seed average
    (100 samples) varies by about 0.045: a margin of 0.2 is over 4 of those, which a learner that
    ignores the fitness (or maximises its negation) does not pass by chance.
    """
    task, controller = obstacle_avoidance(steps=100)
    budget = {"population": 20, "generations": 6}
    learners = {
        "random_search": lambda: RandomSearch(**{**dataclasses.asdict(RandomSearchConfig()), **budget}),
        "ga": lambda: GeneticAlgorithm(**{**dataclasses.asdict(GAConfig()), **budget}),
        "cmaes": lambda: CMAES(**{**dataclasses.asdict(CMAESConfig()), **budget}),
    }
    final_mean = {
        name: np.mean([make().fit(task, controller, rng(seed)).history[-1]["mean"] for seed in range(5)])
        for name, make in learners.items()
    }
    for name in ("ga", "cmaes"):
        assert final_mean[name] > final_mean["random_search"] + 0.2, final_mean
