"""Robots (real numbers, sensors by config, bad commands) and the Braitenberg controller."""

import numpy as np
import pytest

from framework.build import build
from framework.errors import UserError
from framework.testing import check_controller, check_robot
from plugins.controllers.braitenberg import Braitenberg
from plugins.robots import hardware as hw
from plugins.robots.robot import WheelCommandError
from tests.world.conftest import world_node

ROBOTS = ["epuck", "khepera", "pioneer2"]


@pytest.mark.parametrize("name", ROBOTS)
def test_robot_conforms(name, registry):
    robot = build("robot", {"plugin": name}, registry=registry)
    check_robot(robot)


def test_epuck_numbers():
    assert 2 * hw.EPUCK_RADIUS == 0.070 and hw.EPUCK_AXLE == 0.053
    # 1000 steps/s is one wheel turn per second: 12.8 cm/s, and 4.86 rad/s turning on the spot (thesis)
    assert hw.EPUCK_MAX_STEPS * hw.EPUCK_METRES_PER_STEP == pytest.approx(0.128, abs=1e-3)
    assert 2 * 0.1288 / hw.EPUCK_AXLE == pytest.approx(4.86, abs=0.02)
    assert len(hw.EPUCK_IR.directions_deg) == 8 and hw.EPUCK_IR_TABLE.max_value == 4095


def test_robot_builds_its_sensors_from_config(registry):
    from omegaconf import OmegaConf

    node = OmegaConf.to_container(OmegaConf.load("conf/robot/epuck.yaml"))
    robot = build("robot", node, registry=registry, build=lambda *a, **k: build(*a, registry=registry, **k))
    assert list(robot.sensors) == ["ir", "camera", "odometry"]
    assert robot.channels() == 8 + 6 + 3


def test_unknown_sensor_for_a_robot(registry):
    def b(*a, **k):
        return build(*a, registry=registry, **k)

    with pytest.raises(UserError, match=r"robot 'epuck': no sensor 'laser' .*carries: ir_proximity"):
        build("robot", {"plugin": "epuck", "sensors": {"scan": {"plugin": "laser"}}}, registry=registry, build=b)
    with pytest.raises(UserError, match=r"no sensor 'ir_proximty'.*Did you mean 'ir_proximity'"):
        build("robot", {"plugin": "khepera", "sensors": {"ir": {"plugin": "ir_proximty"}}}, registry=registry, build=b)


def test_nan_or_out_of_range_command_names_the_controller(registry):
    robot = build("robot", {"plugin": "epuck"}, registry=registry)
    with pytest.raises(WheelCommandError, match="NaN.*controller 'mlp'|controller 'mlp'.*NaN"):
        robot.wheel_speeds(np.array([[[np.nan, 0.0]]]), source="controller 'mlp'")
    with pytest.raises(WheelCommandError, match=r"1500 from controller 'mlp' is outside \[-1000, 1000\] steps/s"):
        robot.wheel_speeds(np.array([[[1500.0, 0.0]]]), source="controller 'mlp'")
    assert isinstance(WheelCommandError("x"), ValueError) and isinstance(WheelCommandError("x"), UserError)


def test_motor_noise_is_seeded(registry):
    robot = build("robot", {"plugin": "epuck", "motor_noise": 0.05}, registry=registry)
    robot.reset(np.random.default_rng(0))
    a = robot.wheel_speeds(np.full((3, 1, 2), 500.0))
    robot.reset(np.random.default_rng(0))
    assert np.array_equal(a, robot.wheel_speeds(np.full((3, 1, 2), 500.0)))
    assert np.all(np.abs(a / (500 * hw.EPUCK_METRES_PER_STEP) - 1) <= 0.05) and a.std() > 0


def test_braitenberg_conforms():
    check_controller(lambda: Braitenberg(n_inputs=8))


def test_braitenberg_rejects_mismatched_inputs():
    with pytest.raises(UserError, match="8 weights but only 3 inputs"):
        Braitenberg(n_inputs=3)


@pytest.mark.parametrize("engine", ["batched"])
def test_braitenberg_avoids_walls(engine, registry):
    """200 E-puck episodes from random poses in the training maze, 800 steps: almost never touching a wall,
    while covering ground."""
    from plugins.sensors.ir import IRProximity

    world = build("world", {**world_node("epuck_training_maze"), "start": "random", "clearance": 0.03},
                  registry=registry, body=build("robot", {"plugin": "epuck"}, registry=registry).body, n_envs=200)
    robot = build("robot", {"plugin": "epuck"}, registry=registry)
    world.reset(np.random.default_rng(0))
    robot.reset(np.random.default_rng(1))
    ir, ctrl = robot.sensors["ir"], Braitenberg(n_inputs=8)
    assert isinstance(ir, IRProximity)
    crashes, start = 0, world.poses.copy()
    travelled = np.zeros(200)
    last = start[..., :2]
    for _ in range(800):
        cmd = ctrl.act(ir.read(world)[:, 0]) * robot.body.max_wheel_speed
        crashes += world.step(robot.wheel_speeds(cmd[:, None, :])).sum()
        travelled += np.linalg.norm(world.poses[:, 0, :2] - last[:, 0], axis=-1)
        last = world.poses[..., :2]
    assert crashes / (200 * 800) < 0.005, crashes
    assert np.median(travelled) > 1.0
