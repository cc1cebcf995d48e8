"""The chapter-1 tasks on the shared episode machinery (plugins/tasks): conformance, each fitness on
hand-made situations, shared trials, stop-at-collision, the leader bit, and the reduced experiments."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from framework.testing import check_task
from tests.learning.builders import make_task, world_node

EMBODIED = str(Path(sys.executable).with_name("embodied"))


KHEPERA = {"plugin": "khepera"}
MLP = {"plugin": "mlp", "hidden": [5]}
TASKS = {
    "obstacle_avoidance": (
        {"plugin": "obstacle_avoidance", "steps": 40},
        {"plugin": "epuck"},
        world_node("epuck_training_maze"),
        {"plugin": "rbf"},
    ),
    "exploration": ({"plugin": "exploration", "steps": 40}, KHEPERA, world_node("khepera_exploration_maze"), MLP),
    "collective_homing": (
        {"plugin": "collective_homing", "steps": 40, "trials": 3},
        {"plugin": "khepera", "light_bulb": [0]},
        world_node("collective_arena"),
        MLP,
    ),
    "wall_cylinder": (
        {"plugin": "wall_cylinder", "steps": 40},
        {
            "plugin": "khepera",
            "sensors": {
                "ir": {"plugin": "ir_proximity", "channels": [0, 1, 2, 3, 4, 5]},
                "light": None,
                "ground": None,
            },
        },
        world_node("wall_cylinder_arena"),
        {"plugin": "elman", "hidden": 5},
    ),
}


@pytest.mark.parametrize("name", TASKS)
def test_every_task_passes_the_conformance_check(name):
    task, make = make_task(*TASKS[name])
    check_task(task, make)


@pytest.mark.parametrize(
    "node, message",
    [
        ({"plugin": "obstacle_avoidance", "trials": 0}, "trials: must be >= 1, got 0 (task 'obstacle_avoidance')"),
        ({"plugin": "exploration", "steps": 0}, "steps: must be >= 1, got 0 (task 'exploration')"),
        (
            {"plugin": "obstacle_avoidance", "full_speed": 0},
            "full_speed: must be > 0, got 0.0 (task 'obstacle_avoidance')",
        ),
        (
            {"plugin": "exploration", "inputs": []},
            "inputs: the controller sees no sensor; name at least one of the robot's sensors (task 'exploration')",
        ),
        (
            {"plugin": "wall_cylinder", "wall_distance": -0.01},
            "wall_distance: must be >= 0, got -0.01 (task 'wall_cylinder')",
        ),
        (
            {"plugin": "collective_homing", "leader": 3},
            "leader: a robot index below robots (3), got 3 (task 'collective_homing')",
        ),
        ({"plugin": "collective_homing", "robots": 0}, "robots: must be >= 1, got 0 (task 'collective_homing')"),
        (
            {"plugin": "collective_homing", "follow_distance": 0.0},
            "follow_distance: must be > 0, got 0.0 (task 'collective_homing')",
        ),
        (
            {"plugin": "collective_homing", "measure": "edges"},
            "measure: one of surfaces, centres, got 'edges' (task 'collective_homing')",
        ),
        (
            {
                "plugin": "obstacle_avoidance",
                "preprocess": [{"plugin": "perception"}, {"plugin": "pairing", "reduce": "sum"}],
            },
            "preprocess[1].reduce: one of max, mean, got 'sum' (preprocessor 'pairing')",
        ),
    ],
)
def test_a_task_value_out_of_range_is_refused_with_the_config_naming_its_key(node, message):
    """Checked by the task's schema (``--cfg job`` refuses it), in one line naming the key."""
    from framework.build import resolve
    from framework.errors import ConfigError
    from tests.learning.builders import REGISTRY

    with pytest.raises(ConfigError) as error:
        resolve("task", node, REGISTRY)
    assert str(error.value) == f"task.{message}"


def standing_still(task, make, poses):
    """The fitness of a controller that never moves (all parameters 0: every command 0) from ``poses[R, 3]``."""
    controller = make()
    controller.load(np.zeros((1, controller.n_params)))
    task.start_poses = lambda world, rng: np.repeat(np.asarray(poses, float)[None], task.trials, axis=0)
    return task.run(controller, np.random.default_rng(0))


def test_wall_cylinder_pays_one_near_the_cylinder_half_near_a_wall_nothing_in_between():
    spec = TASKS["wall_cylinder"]
    task, make = make_task({**spec[0], "trials": 1}, *spec[1:3], MLP)
    cylinder = standing_still(task, make, [[0.27, 0.20, 0.0]])  # 6 cm below the cylinder at (27, 26) cm
    wall = standing_still(task, make, [[0.20, 0.05, 0.0]])  # body 1.5 cm from the bottom wall
    middle = standing_still(task, make, [[0.15, 0.20, 0.0]])
    assert cylinder["fitness"][0] == pytest.approx(40 * 1.0)
    assert wall["fitness"][0] == pytest.approx(40 * 0.5)
    assert middle["fitness"][0] == 0.0
    assert cylinder["ends_near_cylinder"].all() and not middle["ends_near_cylinder"].any()


@pytest.mark.parametrize("full_speed, expected", [(500.0, 1.0), (250.0, 1.0), (2000.0, 0.25), (None, 0.5)])
def test_the_speed_term_counts_full_speed_as_one(full_speed, expected):
    """Thesis 1.4.1's T in [0, 1]: a command of 500 steps/s (half the E-puck's 1000) is V = 1 at the
    schema's ``full_speed`` 500 (the top motor level of thesis 1.4), where fractions of 1000 (None: the
    robot's maximum) give 0.5; above ``full_speed`` the speed stays 1."""
    from plugins.tasks.loop import Step

    spec = TASKS["obstacle_avoidance"]
    task, _ = make_task({**spec[0], "full_speed": full_speed}, *spec[1:])
    left, right = task.speeds(Step(np.full((1, 1, 2), 0.5), np.zeros((1, 1)), np.zeros((1, 1), dtype=bool)))
    assert left[0] == right[0] == expected
    assert make_task(*spec)[0].full_speed == 500.0


def test_a_full_speed_forward_run_of_obstacle_avoidance_scores_above_the_old_ceiling():
    """All weights 0, output biases 0.5: both wheels at 500 steps/s, quantised to 500: V = 1, dV = 0, so
    each step's T is 1 - i, above the 0.5 that commands as fractions of 1000 could ever give."""
    task, make = make_task(
        {**TASKS["obstacle_avoidance"][0], "steps": 10, "trials": 1}, *TASKS["obstacle_avoidance"][1:]
    )
    controller = make()
    ahead = np.zeros(controller.n_params)
    ahead[-2:] = 0.5
    controller.load(ahead[None])
    result = task.run(controller, np.random.default_rng(0))
    assert result["crash_steps"][0, 0] == 0
    assert 0.5 < result["score"][0, 0] <= 1.0


def collective(**changes):
    spec = TASKS["collective_homing"]
    world = world_node("collective_arena", start="listed")
    world["arena"] = {
        **world["arena"],
        "zones": [{"name": "home", "center": [40, 25], "radius": 10, "floor": True}],
        "start_poses": [[40, 25, 0], [48, 25, 0], [32, 25, 180]],
    }
    return make_task({**spec[0], "trials": 1, **changes}, spec[1], world, MLP)


@pytest.mark.parametrize("measure, follow", [("centres", 1 - 8 / 20), ("surfaces", 1 - (8 - 2 * 3.5) / 20)])
def test_collective_score_is_leader_term_times_the_followers_closeness(measure, follow):
    task, make = collective(measure=measure)
    still = standing_still(task, make, [[0.40, 0.25, 0.0], [0.48, 0.25, 0.0], [0.32, 0.25, np.pi]])
    # Leader at home (Z = 1) and still (V = 0): L = 1; both followers' centres 8 cm away, their bodies
    # (Khepera radius 3.5 cm) 1 cm: M = 1 - 8/20 or 1 - 1/20 each.
    assert still["fitness"][0] == pytest.approx(40 * 1.0 * follow * follow)
    assert still["home_found"].all() and still["distance_to_leader"][0, 0] == pytest.approx(0.08)
    alone = standing_still(task, make, [[0.40, 0.25, 0.0], [0.70, 0.40, 0.0], [0.10, 0.10, 0.0]])
    assert alone["fitness"][0] == 0.0  # followers beyond 20 cm: M = 0


def test_collective_stops_adding_at_the_first_collision():
    task, make = collective()
    controller = make()
    ahead = np.zeros(controller.n_params)
    ahead[-2:] = 20.0  # output biases: both wheels full speed ahead
    controller.load(ahead[None])
    task.start_poses = lambda world, rng: np.array([[[0.40, 0.25, 0.0], [0.48, 0.25, np.pi], [0.30, 0.12, 0.0]]])
    result = task.run(controller, np.random.default_rng(0))
    assert result["crash_steps"][0, 0] == 1  # robots 0 and 1 drive into each other, counted once
    assert 0 < result["steps_alive"][0, 0] < task.steps
    assert result["fitness"][0] < 1.0


def test_leader_bit_is_one_more_input_set_for_the_leader_only():
    task, _ = collective(leader_bit=True)
    assert task.n_inputs == 8 + 8 + 1 + 1
    world = task.world(2)
    bit = task.extra(world).reshape(2, 3)
    assert (bit == [[1, 0, 0], [1, 0, 0]]).all()


def test_a_trial_is_the_same_for_every_policy_random_zone_included():
    task, make = make_task(*TASKS["exploration"])
    controller = make()
    same = np.random.default_rng(3).uniform(-1, 1, controller.n_params)
    controller.load(np.stack([same, same, same]))
    result = task.diagnostics(controller, np.random.default_rng(0))
    centres = task.world(3 * task.trials).zone_centres[:, 0]
    assert np.allclose(centres.reshape(3, task.trials, 2), centres[: task.trials][None])
    assert len({tuple(c) for c in centres[: task.trials].round(6)}) == task.trials  # a new zone each trial
    assert result["fitness"].shape == (3,)


def test_exploration_fitness_is_zones_plus_the_mean_score():
    task, make = make_task(*TASKS["exploration"])
    controller = make()
    controller.load(np.random.default_rng(1).uniform(-1, 1, (4, controller.n_params)))
    result = task.run(controller, np.random.default_rng(0))
    zones = result["zones"].sum(axis=1)
    fraction = result["fitness"] - zones
    assert ((fraction >= 0) & (fraction <= 1)).all()
    assert set(np.unique(result["zones"])) <= {0, 1}


# ----------------------------------------------------------------------------------- the experiments
def run_cli(args, cwd):
    env = {**os.environ, "EMBODIED_NO_PROGRESS": "1"}
    return subprocess.run([EMBODIED, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


TINY = ["runner.runs=2", "learner.generations=2", "learner.population=4", "task.steps=30", "runner.figure=false"]


def test_exploration_comparison_writes_table_1_4(tmp_path):
    done = run_cli(["experiment=exploration_nn_comparison", *TINY, f"hydra.run.dir={tmp_path}/run"], tmp_path)
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert set(metrics["table"]) == {"mlp5", "mlp10", "elman5", "elman10", "rbf5", "rbf10"}
    for stats in metrics["table"].values():
        assert stats["min"] <= stats["mean"] <= stats["max"] and stats["std"] >= 0
    table = (tmp_path / "run" / "table.md").read_text()
    assert "| mlp5 | 2 | 4.29 | 0.08 | 4.2 | 4.44 |" in table and "Ranked by mean best fitness, ours:" in table
    assert (tmp_path / "run" / "rbf10" / "run1" / "best_params.npy").is_file()


def test_collective_and_wall_cylinder_experiments_run_with_their_evaluations(tmp_path):
    done = run_cli(
        [
            "experiment=collective_homing",
            *TINY,
            "task.trials=2",
            "learner.elites=2",  # TINY's population is 4
            f"hydra.run.dir={tmp_path}/c",
        ],
        tmp_path,
    )
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "c" / "metrics.json").read_text())
    assert {"train_means", "light_off_means"} <= set(metrics)
    assert metrics["light_off_means"]["distance_to_leader"] > 0
    done = run_cli(
        ["experiment=wall_cylinder", *TINY, "runner.only=[mlp5,rbf10]", f"hydra.run.dir={tmp_path}/w"], tmp_path
    )
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "w" / "metrics.json").read_text())
    assert set(metrics["table"]) == {"mlp5", "rbf10"}
    assert all(0 <= s["max"] <= 5 * 30 for s in metrics["table"].values())  # 5 trials x 30 steps, at most 1 each
