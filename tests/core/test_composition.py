"""One source per parameter, nested components through the run's registry, seeds by config path, and
sweepers beyond the grid (Optuna) returning each job's objective."""

import numpy as np
import pytest

from framework.build import build
from framework.errors import ConfigError
from framework.registry import load_registry
from framework.seeding import child, component_rng
from tests.conftest import FIXTURE_PLUGINS, read_json

TOY = [f"plugins.paths=[{FIXTURE_PLUGINS}]", "runner=base_toy"]


@pytest.fixture(scope="module")
def registry():
    return load_registry([FIXTURE_PLUGINS])


# ------------------------------------------------------------------------------------ composition
def test_cfg_job_refuses_a_typo_in_one_line(cli):
    result = cli("--cfg", "job", *TOY, "controller=braitenberg", "+controller.weights_lef=[1]")
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result
    assert "unknown parameter 'weights_lef'" in result.stderr and "Did you mean 'weights_left'" in result.stderr
    assert result.stdout == ""


def test_cfg_job_refuses_a_plain_key_the_schema_lacks_naming_the_choices(cli):
    result = cli("--cfg", "job", "experiment=demo", "robot.axl=0.05")
    assert result.returncode == 2 and "robot.axl: unknown parameter" in result.stderr, result
    assert "Did you mean 'axle'" in result.stderr


def test_a_plain_key_no_yaml_names_is_overridden(cli):
    result = cli("--cfg", "job", "experiment=demo", "robot.axle=0.05", "controller.input_scale=2.5")
    assert result.returncode == 0, result
    assert "axle: 0.05" in result.stdout and "input_scale: 2.5" in result.stdout


def test_a_yaml_key_its_schema_lacks_names_the_file(cli, tmp_path):
    conf = tmp_path / "conf" / "robot"
    conf.mkdir(parents=True)
    (conf / "wobbly.yaml").write_text("defaults:\n  - base_epuck\n  - _self_\nmotor_nois: 0.1\n")
    result = cli("--cfg", "job", f"hydra.searchpath=[file://{tmp_path / 'conf'}]", "experiment=demo", "robot=wobbly")
    assert result.returncode == 2 and "robot.motor_nois: unknown parameter" in result.stderr, result
    assert "robot/wobbly" in result.stderr and "Did you mean 'motor_noise'" in result.stderr


def test_the_app_introduces_itself_as_embodied(cli):
    result = cli("--help")
    assert result.returncode == 0 and "embodied" in result.stdout and "run is powered" not in result.stdout


# --------------------------------------------------------------------------------------- nesting
def test_nested_nodes_are_built_through_the_runs_registry(registry):
    pair = build(
        "controller", {"plugin": "toy_pair", "second": {"plugin": "toy_linear", "gain": 2.0}}, registry=registry, seed=0
    )
    assert type(pair.first).__name__ == type(pair.second).__name__ == "LinearController"
    assert (pair.first.gain, pair.second.gain) == (1.0, 2.0)


def test_a_nested_typo_is_caught_up_front_with_its_path(registry):
    with pytest.raises(ConfigError, match=r"controller.second \(controller 'toy_linear'\): unknown parameter 'gian'"):
        build(
            "controller",
            {"plugin": "toy_pair", "second": {"plugin": "toy_linear", "gian": 3}},
            registry=registry,
            seed=0,
        )


# ----------------------------------------------------------------------------------------- seeds
def test_a_component_gets_the_generator_of_its_config_path(registry):
    def draw(where, seed=4):
        return build("controller", {"plugin": "toy_pair"}, registry=registry, where=where, seed=seed).rng.random(3)

    assert np.array_equal(draw("controller"), component_rng(4, "controller").random(3))
    assert np.array_equal(draw("controller"), draw("controller"))
    assert not np.array_equal(draw("controller"), draw("learner.policy"))
    assert not np.array_equal(draw("controller"), draw("controller", seed=5))


def test_a_component_that_draws_needs_a_seed(registry):
    with pytest.raises(ConfigError, match="draws random numbers: build it with a seed"):
        build("controller", {"plugin": "toy_pair"}, registry=registry)


def test_named_children_do_not_depend_on_their_siblings():
    parent = component_rng(1, "robot")
    a = child(parent, "sensors.compass").random(4)
    parent.random(100)  # use of the parent or of other children changes nothing
    child(parent, "sensors.camera").random(4)
    assert np.array_equal(a, child(component_rng(1, "robot"), "sensors.compass").random(4))


# ---------------------------------------------------------------------------------------- optuna
@pytest.mark.campaign  # a long end-to-end run: make test-campaign (make test stays under 10 minutes)
@pytest.mark.slow
def test_an_optuna_sweep_optimises_the_objective_and_resume_reruns_its_failures(cli, tmp_path):
    sweep = tmp_path / "sweep"
    result = cli(
        "-m",
        *TOY,
        "hydra/sweeper=optuna",
        "hydra.sweeper.n_trials=6",
        "hydra.sweeper.n_jobs=2",
        "hydra.sweeper.sampler.seed=1",
        "runner.steps=range(1,30)",
        "runner.fail_on_seed=3",
        "seed=choice(0,3)",
        "objective=total",
        "hydra.sweeper.direction=maximize",
        f"hydra.sweep.dir={sweep}",
    )
    jobs = sorted(int(p.name) for p in sweep.iterdir() if p.name.isdigit())
    assert jobs == list(range(6)), result
    statuses = [read_json(sweep / str(j) / "status.json")["status"] for j in jobs]
    summary = (sweep / "summary.md").read_text()
    completed = [j for j, s in zip(jobs, statuses) if s == "COMPLETED"]
    assert f"{len(completed)} of 6 jobs completed" in summary
    totals = {j: read_json(sweep / str(j) / "metrics.json")["total"] for j in completed}
    best = max(totals, key=totals.get)
    assert f"Best total: {totals[best]:.6g} (job {best}:" in summary
    failed = len(jobs) - len(completed)
    assert result.returncode == (1 if failed else 0), result
    if failed:  # the failing seed was drawn: resume reruns those jobs with their recorded overrides
        resumed = cli("resume", str(sweep))
        assert f"resuming {failed} job(s)" in resumed.stderr, resumed
