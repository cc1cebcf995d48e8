"""EKF localization (plugins/localizers/ekf.py): conformance, correction by landmark bearings, and the
"I do not know" belief of reset(pose=None)."""

import numpy as np
import pytest

from framework.build import build
from framework.errors import ConfigError
from framework.testing import check_localizer
from tests.learning.builders import REGISTRY, world_node
from tests.motion.test_mcl import START, place, readings, turn


@pytest.fixture(scope="module")
def scene():
    robot = build("robot", {"plugin": "epuck"}, registry=REGISTRY, seed=0)
    world = build(
        "world",
        world_node("localization_arena"),
        registry=REGISTRY,
        seed=0,
        body=robot.body,
        n_envs=1,
        n_robots=1,
        mounted_lights=(),
    )
    return robot, world


def ekf(scene, **params):
    robot, world = scene
    return build("localizer", {"plugin": "ekf", **params}, registry=REGISTRY, seed=0, world=world, robot=robot)


def test_conformance(scene):
    place(scene, START)
    check_localizer(lambda: ekf(scene), START, observation=readings(scene))


def test_bearings_correct_a_wrong_start(scene):
    """Started 3.9 cm and 0.15 rad off, turning on the spot: each landmark crosses the view once and
    pulls the estimate back. One turn from one spot triangulates three bearings about once each, which
    leaves ~1.4 cm (measured); 2 cm is the bound, half the initial error."""
    truth = np.array([0.5, 0.45, 0.0])
    place(scene, truth)
    loc = ekf(scene, init_sigma=[0.05, 0.05, 0.2])
    loc.reset(None, truth + [0.03, -0.025, 0.15])
    for _ in range(140):  # ~1.1 turns at 1.46 rad/s
        loc.predict(turn(scene))
        loc.update(readings(scene))
    mean, cov = loc.estimate()
    pose = scene[1].poses[0, 0]
    assert np.hypot(*(mean[:2] - pose[:2])) < 0.02
    assert abs((mean[2] - pose[2] + np.pi) % (2 * np.pi) - np.pi) < 0.03
    assert np.trace(cov[:2, :2]) < 0.05**2  # and it knows it is better than at the start


def test_unknown_start_is_the_centre_with_a_huge_covariance(scene):
    loc = ekf(scene)
    loc.reset(None)
    mean, cov = loc.estimate()
    np.testing.assert_allclose(mean, [0.5, 0.375, 0.0])
    np.testing.assert_allclose(np.sqrt(np.diag(cov)), [1.0, 0.75, np.pi])  # the arena's size: "anywhere"


def test_a_camera_the_robot_lacks_is_a_config_error(scene):
    with pytest.raises(ConfigError, match="localizer.sensor: the robot has no sensor 'eye'"):
        ekf(scene, sensor="eye")


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("sigma", 0.0, "must be > 0, got 0.0"),
        ("gate", -1.0, "must be > 0, got -1.0"),
        ("alpha2", -0.1, "must be >= 0, got -0.1"),
        ("alpha1", float("inf"), "must be finite and >= 0, got inf"),
        ("init_sigma", [0.01, 0.01], "three values (m, m, rad), got [0.01, 0.01]"),
        ("init_sigma", [0.01, -0.01, 0.1], "must be >= 0, got [0.01, -0.01, 0.1]"),
    ],
)
def test_ekf_values_are_checked_with_the_config(key, value, message):
    from framework.build import resolve

    with pytest.raises(ConfigError) as error:
        resolve("localizer", {"plugin": "ekf", key: value}, REGISTRY, where="runner.localizers.ekf")
    assert str(error.value) == f"runner.localizers.ekf.{key}: {message} (localizer 'ekf')"
