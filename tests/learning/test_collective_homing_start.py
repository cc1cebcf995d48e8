"""Collective homing's grouped start (``group_start``): followers start near the leader, clear of walls
and of each other, drawn from the task's generator only."""

from __future__ import annotations

import numpy as np
import pytest

from framework.errors import ConfigError
from tests.learning.builders import make_task, world_node


def homing(**task):
    return make_task(
        {"plugin": "collective_homing", "steps": 5, "trials": 10, **task},
        {"plugin": "khepera", "light_bulb": [0]},
        world_node("collective_arena"),
        {"plugin": "mlp", "hidden": [5]},
    )[0]


def test_grouped_start_puts_every_follower_within_reach_of_the_leader_and_clear_of_everything():
    task = homing(group_start=0.15)
    world = task.world(task.trials)
    poses = task.start_poses(world, np.random.default_rng(4))
    gaps = np.linalg.norm(poses[:, 1:, :2] - poses[:, :1, :2], axis=-1)
    margin = world.robot_radius + world.clearance
    assert (gaps <= 0.15).all()
    assert np.linalg.norm(poses[:, 1, :2] - poses[:, 2, :2], axis=-1).min() >= 2 * margin
    assert gaps.min() >= 2 * margin
    assert (world.geometry.clearance(poses.reshape(-1, 3)[:, :2]) >= margin).all()
    again = task.start_poses(world, np.random.default_rng(4))
    assert np.array_equal(poses, again)


def test_without_group_start_few_trials_begin_with_both_followers_within_the_light_range():
    task = homing(trials=100)
    poses = task.start_poses(task.world(task.trials), np.random.default_rng(4))
    gaps = np.linalg.norm(poses[:, 1:, :2] - poses[:, :1, :2], axis=-1)
    # Uniform in the 80 x 50 cm arena: both within 20 cm in about 4 % of the trials (500 draws of 10);
    # 15 % leaves room for the spread of 100 trials (binomial sd 2 %) and still excludes a grouped start.
    assert (gaps <= 0.2).all(axis=1).mean() < 0.15


@pytest.mark.parametrize("bad", [0.0, -0.1])
def test_group_start_must_be_positive(bad):
    with pytest.raises(ConfigError) as error:
        homing(group_start=bad)
    assert str(error.value) == f"task.group_start: must be > 0, got {bad} (task 'collective_homing')"
