"""Any role swaps by config: every learning experiment takes any episodic learner (built-in or a
third-party plugin), the localization and navigation experiments any localizer, and a runner that needs
a kind of component refuses another kind in one line."""

import json

import pytest
from hydra import compose, initialize_config_dir

from framework.config import check_run_config, registry_for
from tests.conftest import FIXTURE_PLUGINS, ROOT, run_cli

CONF = ROOT / "conf"
REGISTRY = registry_for(paths=[str(FIXTURE_PLUGINS)])  # stores learner/base_one_plus_lambda too

LEARNING = ["obstacle_avoidance_rbf", "exploration_nn_comparison", "collective_homing", "wall_cylinder"]
LEARNERS = ["ga", "cmaes", "random_search", "base_one_plus_lambda"]
NAVIGATING = ["waste_collection", "waste_collection_uncertainty", "pioneer_building"]
LOCALIZERS = ["mcl", "mcl_laser", "ekf"]
PLUGINS = f"plugins.paths=[{FIXTURE_PLUGINS}]"


def composed(*overrides: str):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return compose(config_name="config", overrides=list(overrides))


@pytest.mark.parametrize("learner", LEARNERS)
@pytest.mark.parametrize("experiment", LEARNING)
def test_every_learning_experiment_takes_every_episodic_learner(experiment, learner):
    cfg = composed(f"experiment={experiment}", f"learner={learner}", PLUGINS)
    check_run_config(cfg)
    assert cfg.learner.plugin == learner.removeprefix("base_")
    assert cfg.runner.plugin == "evolve"


@pytest.mark.parametrize("localizer", LOCALIZERS)
@pytest.mark.parametrize("experiment", NAVIGATING)
def test_every_navigation_experiment_takes_every_localizer(experiment, localizer):
    cfg = composed(f"experiment={experiment}", f"localizer={localizer}")
    check_run_config(cfg)
    assert cfg.localizer.plugin == localizer.removesuffix("_laser")


@pytest.mark.slow
@pytest.mark.parametrize(
    "experiment, learner, budget",
    [
        (
            "exploration_nn_comparison",
            "random_search",
            ["learner.generations=2", "learner.population=6", "runner.only=[mlp5,rbf5]"],
        ),
        ("obstacle_avoidance_rbf", "base_one_plus_lambda", ["learner.generations=2", "learner.offspring=4", PLUGINS]),
    ],
)
def test_a_swapped_learner_runs_the_experiment(tmp_path, experiment, learner, budget):
    result = run_cli(
        f"experiment={experiment}",
        f"learner={learner}",
        "runner.runs=2",
        "runner.figure=false",
        *budget,
        f"hydra.run.dir={tmp_path}",
    )
    assert result.returncode == 0, result
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["runs"] == 2
    generations = (
        [m["generations"] for m in metrics["variants"].values()] if "variants" in metrics else [metrics["generations"]]
    )
    assert all(g == [2, 2] for g in generations)  # both runs, every generation, of the swapped learner
    assert (tmp_path / "checkpoints").is_dir()


def test_a_runner_refuses_a_learner_of_the_other_kind_in_one_line():
    result = run_cli("experiment=obstacle_avoidance_q", "learner=ga", "runner.episodes=1", "runner.steps=5")
    assert result.returncode == 2
    assert (
        result.stderr.strip().splitlines()[-1]
        == "error: learner: runner 'q_learning' needs an OnlineLearner; GeneticAlgorithm is not one (choose learner=qlearning)"
    )
    result = run_cli("experiment=obstacle_avoidance_rbf", "learner=qlearning", "runner.runs=1")
    assert result.returncode == 2
    assert "learner: runner 'evolve' needs an EpisodicLearner; QLearning is not one" in result.stderr
