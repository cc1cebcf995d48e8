"""Robots (real numbers, hardware handed to any sensor, seeds by name, bad commands) and the Braitenberg
controller."""

import numpy as np
import pytest

from framework.build import build, resolve
from framework.errors import ComponentError, ConfigError, UserError
from framework.interfaces import RobotHardware, Sensor, SensorSpec
from framework.testing import check_controller, check_robot
from plugins.robots import EPuck
from plugins.robots import hardware as hw
from plugins.robots.robot import WheelCommandError
from tests.world.conftest import make_world, poses, world_node
from tests.world.test_sensors import make

ROBOTS = ["epuck", "khepera", "pioneer2"]
OPEN = {"size": [4.0, 4.0]}


def robot_of(registry, name="epuck", *, sensors=None, **params):
    """The robot as a run builds it: ``sensors`` entries merged over the schema's, as Hydra composes them
    (``None`` drops one), unless ``sensors`` is ``{}``, which mounts none."""
    if sensors:
        defaults = dict(next(d for n, _, d in registry.get("robot", name).parameters() if n == "sensors"))
        params["sensors"] = {**defaults, **sensors}
    elif sensors is not None:
        params["sensors"] = sensors
    return build("robot", {"plugin": name, **params}, registry=registry)


@pytest.mark.parametrize("name", ROBOTS)
def test_robot_conforms(name, registry):
    robot = robot_of(registry, name)
    check_robot(robot)
    assert isinstance(robot.hardware, RobotHardware) and robot.hardware.name == name
    assert robot.hardware.body is robot.body
    check_robot(robot_of(registry, name, sensors={}))


@pytest.mark.parametrize("dt", [0.032, 0.01])
def test_epuck_full_speed_and_turn_on_the_spot(registry, dt):
    """1000 steps/s is one wheel turn (2 pi 20.5 mm) per second: 12.88 cm in 1 s; opposite wheels at
    1000 steps/s turn it on the spot at 2 * 0.1288 / 0.053 = 4.86 rad/s (the axle it has)."""
    robot = robot_of(registry)
    assert 2 * robot.body.radius == 0.070 and robot.body.axle == 0.053
    steps = round(1.0 / dt)
    world = make_world("batched", OPEN, body=robot.body, n_envs=2, dt=1.0 / steps)
    world.reset(np.random.default_rng(0), poses=poses((1.0, 2.0, 0.0), (2.5, 2.0, 0.0)))
    forward = np.array([1000.0, 1000.0])
    spin = np.array([-1000.0, 1000.0])  # left back, right forward: counter-clockwise
    turned = np.zeros(2)
    for _ in range(steps // 2):  # half a second: 2.43 rad, less than pi
        before = world.poses[:, 0, 2].copy()
        world.step(robot.wheel_speeds(np.stack([forward, spin])[:, None, :]))
        turned += np.angle(np.exp(1j * (world.poses[:, 0, 2] - before)))
    for _ in range(steps - steps // 2):
        world.step(robot.wheel_speeds(np.stack([forward, np.zeros(2)])[:, None, :]))
    moved = world.poses[0, 0, 0] - 1.0
    assert moved == pytest.approx(2 * np.pi * 0.0205, abs=1e-4) and moved == pytest.approx(0.1288, abs=2e-4)
    assert abs(world.poses[0, 0, 1] - 2.0) < 1e-6
    rate = turned[1] / ((steps // 2) / steps)
    assert rate == pytest.approx(2 * 0.1288 / 0.053, rel=2e-3) and rate == pytest.approx(4.86, abs=0.02)
    assert np.hypot(*(world.poses[1, 0, :2] - [2.5, 2.0])) < 1e-6  # on the spot


def test_default_sensors_come_from_the_schema(registry):
    robot = robot_of(registry)
    assert list(robot.sensors) == ["ir", "camera", "odometry"]
    assert robot.channels() == 8 + 6 + 3 and robot.channels(["ir"]) == 8
    robot = robot_of(registry, sensors={"camera": None, "ground": {"plugin": "ground"}})
    assert list(robot.sensors) == ["ir", "odometry", "ground"] and robot.channels() == 8 + 3 + 3
    assert list(robot_of(registry, "khepera").sensors) == ["ir", "light", "ground"]
    assert list(robot_of(registry, "pioneer2").sensors) == ["laser", "odometry"]


def test_sensor_the_robot_lacks_is_one_line(registry):
    with pytest.raises(ConfigError) as error:
        robot_of(registry, "pioneer2", sensors={"ir": {"plugin": "ir_proximity"}})
    message = str(error.value)
    assert message.startswith(
        "robot.sensors.ir: sensor 'ir_proximity' needs an 'ir' mount, which robot "
        "'pioneer2' does not have (its mounts: laser); give the sensor positions="
    )
    assert "angles_deg" in message and "table" in message and "\n" not in message
    explicit = {
        "plugin": "ir_proximity",
        "positions": [[0.2, 0.0]],
        "angles_deg": [0.0],
        "table": [[0.0, 1000.0, 0.0], [0.5, 0.0, 0.0]],
    }
    assert robot_of(registry, "pioneer2", sensors={"ir": explicit}).channels(["ir"]) == 1
    with pytest.raises(UserError, match=r"robot.sensors.ir.plugin: .*Did you mean 'ir_proximity'"):
        robot_of(registry, "khepera", sensors={"ir": {"plugin": "ir_proximty"}})


class Compass(Sensor):
    """A sensor with no field the robots know of (no ``preset``), built by hand."""

    spec = SensorSpec("compass", 2, -1.0, 1.0, "cos, sin")

    def reset(self, rng):
        pass

    def read(self, world):
        theta = world.poses[..., 2]
        return np.stack([np.cos(theta), np.sin(theta)], -1).astype(np.float32)


def robot_with(sensors, **params):
    from plugins.robots import ROBOTS as MODELS

    return EPuck(MODELS["epuck"][1](**params), sensors=sensors)


def test_robot_takes_built_sensors_and_mounts_each():
    compass = Compass()
    robot = robot_with({"compass": compass, "gone": None})
    assert list(robot.sensors) == ["compass"] and compass.hardware is robot.hardware and robot.channels() == 2
    with pytest.raises(ComponentError, match="robot.sensors.ir: robot 'epuck' carries Sensor objects, got dict"):
        robot_with({"ir": {"plugin": "ir_proximity"}})

    class NoSpec(Compass):
        spec = None

    with pytest.raises(ComponentError, match="robot.sensors.bad: sensor NoSpec has no SensorSpec after mount"):
        robot_with({"bad": NoSpec()})


def test_readings_are_checked_against_the_spec_naming_the_sensor():
    world = make_world("batched", OPEN, n_envs=2, n_robots=1)
    world.reset(np.random.default_rng(0), poses=poses((1.0, 1.0, 0.0), (2.0, 2.0, 1.0)))

    class Bad(Compass):
        def __init__(self, fault):
            self.fault = fault

        def read(self, world):
            good = super().read(world)
            return {"shape": good[..., :1], "dtype": good.astype(np.float64), "nan": good * np.nan, "range": good * 3}[
                self.fault
            ]

    for fault, message in [
        ("shape", r"read returned shape \[2, 1, 1\], its spec says \[2, 1, 2\]"),
        ("dtype", "read returned float64, the contract is float32"),
        ("nan", "read returned NaN or infinite values"),
        ("range", r"readings in \[-?[0-9.]+, 3\] are outside its spec.s \[-1, 1\] cos, sin"),
    ]:
        robot = robot_with({"ir": make_ir(), "compass": Bad(fault)})
        robot.reset(np.random.default_rng(0))
        robot.observe(world, ["compass"])  # unchecked: no error here (a wrong shape fails only when joined)
        with pytest.raises(ComponentError, match=rf"sensor 'compass' \(robot.sensors.compass\): {message}"):
            robot.observe(world, check=True)
    robot = robot_with({"ir": make_ir(), "compass": Compass()})
    robot.reset(np.random.default_rng(0))
    assert robot.observe(world, check=True).shape == (2, 1, 10)


def make_ir(**params):
    from plugins.sensors import IRProximity

    return make(IRProximity, **params)


def test_sensor_seeds_go_by_name_not_position(registry):
    """Removing the camera leaves the IR and odometry noise byte-identical; renaming a sensor changes it."""
    world = make_world("batched", world_node("epuck_training_maze")["arena"], n_envs=6, start="random")
    world.reset(np.random.default_rng(3))
    for _ in range(5):
        world.step(np.full((6, 1, 2), 0.05))
    noisy = {"plugin": "odometry", "random_error": 0.01}

    def readings(sensors):
        robot = robot_of(registry, sensors=sensors)
        robot.reset(np.random.default_rng(7))
        return {name: robot.sensors[name].read(world) for name in robot.sensors}

    full = readings({"odometry": noisy})
    fewer = readings({"camera": None, "odometry": noisy})
    assert set(full) == {"ir", "camera", "odometry"} and set(fewer) == {"ir", "odometry"}
    for name in fewer:
        assert full[name].tobytes() == fewer[name].tobytes(), name
    assert full["ir"].std() > 0
    renamed = readings({"ir": None, "ir2": {"plugin": "ir_proximity"}})
    assert not np.array_equal(renamed["ir2"], full["ir"])


def test_wheel_command_errors_are_component_errors(registry):
    robot = robot_of(registry)
    with pytest.raises(WheelCommandError, match="NaN.*controller 'mlp'|controller 'mlp'.*NaN"):
        robot.wheel_speeds(np.array([[[np.nan, 0.0]]]), source="controller 'mlp'")
    with pytest.raises(WheelCommandError, match=r"1500 from controller 'mlp' is outside \[-1000, 1000\] steps/s"):
        robot.wheel_speeds(np.array([[[1500.0, 0.0]]]), source="controller 'mlp'")
    with pytest.raises(WheelCommandError, match=r"from controller 'mlp' must be \[B, R, 2\]"):
        robot.wheel_speeds(np.zeros((1, 1, 3)), source="controller 'mlp'")
    error = WheelCommandError("x")
    assert isinstance(error, ValueError) and isinstance(error, ComponentError) and not isinstance(error, UserError)


def test_motor_noise_is_seeded_and_needs_reset(registry):
    robot = robot_of(registry, motor_noise=0.05)
    with pytest.raises(ComponentError, match=r"robot 'epuck': motor_noise needs reset\(rng\)"):
        robot.wheel_speeds(np.full((3, 1, 2), 500.0))
    robot.reset(np.random.default_rng(0))
    a = robot.wheel_speeds(np.full((3, 1, 2), 500.0))
    robot.reset(np.random.default_rng(0))
    assert np.array_equal(a, robot.wheel_speeds(np.full((3, 1, 2), 500.0)))
    assert np.all(np.abs(a / (500 * hw.EPUCK_METRES_PER_STEP) - 1) <= 0.05) and a.std() > 0
    other = robot_of(registry, motor_noise=0.05, sensors={"camera": None})  # fewer sensors, same motor stream
    other.reset(np.random.default_rng(0))
    assert np.array_equal(a, other.wheel_speeds(np.full((3, 1, 2), 500.0)))


def braitenberg(registry, **params):
    return build("controller", {"plugin": "braitenberg", **params}, registry=registry, n_inputs=8, n_outputs=2)


def test_braitenberg_conforms(registry):
    check_controller(lambda: braitenberg(registry))


def test_braitenberg_initial_params_are_its_configured_weights(registry):
    ctrl = braitenberg(registry, bias=[0.3, 0.4])
    from plugins.controllers.braitenberg import EPUCK_LEFT, EPUCK_RIGHT

    assert ctrl.initial_params().tolist() == [*EPUCK_LEFT, *EPUCK_RIGHT, 0.3, 0.4]
    assert ctrl.initial_params().shape == (ctrl.n_params,)
    obs = np.zeros((2, 8))
    ctrl.load(np.repeat(ctrl.initial_params()[None], 2, axis=0))
    assert np.allclose(ctrl.act(obs), [[0.3, 0.4]] * 2)


def test_braitenberg_rejects_mismatched_inputs(registry):
    with pytest.raises(UserError, match="8 weights but only 3 inputs"):
        build("controller", {"plugin": "braitenberg"}, registry=registry, n_inputs=3)


@pytest.mark.parametrize(
    "params, message",
    [
        ({"bias": [0.5]}, "bias: (left, right), got [0.5]"),
        ({"weights_left": []}, "weights_left: at least one weight"),
        ({"weights_right": [1.0, 2.0]}, "weights_right: one weight per weights_left entry (8), got 2"),
        ({"channels": [0, 1]}, "channels: one per weight (8), got [0, 1]"),
        ({"channels": [0, 1, 2, 3, 4, 5, 6, -7]}, "channels: must be >= 0, got [0, 1, 2, 3, 4, 5, 6, -7]"),
        ({"input_scale": 0.0}, "input_scale: must be > 0, got 0.0"),
    ],
)
def test_braitenberg_values_are_checked_with_the_config(registry, params, message):
    with pytest.raises(ConfigError) as error:
        resolve("controller", {"plugin": "braitenberg", **params}, registry)
    assert str(error.value) == f"controller.{message} (controller 'braitenberg')"


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize(
    "key, value, message",
    [
        ("radius", 0.0, "must be > 0, got 0.0"),
        ("axle", -0.05, "must be > 0, got -0.05"),
        ("max_wheel_speed", 0.0, "must be > 0, got 0.0"),
        ("metres_per_unit", 0.0, "must be > 0, got 0.0"),
        ("motor_noise", 1.0, "must be < 1, got 1.0"),
        ("motor_noise", -0.1, "must be >= 0, got -0.1"),
        ("light_bulb", [-1], "must be >= 0, got [-1]"),
    ],
)
def test_a_body_value_out_of_range_is_refused_with_the_config_naming_its_key(registry, name, key, value, message):
    with pytest.raises(ConfigError) as error:
        resolve("robot", {"plugin": name, key: value}, registry)
    assert str(error.value) == f"robot.{key}: {message} (robot '{name}')"


def test_braitenberg_avoids_walls(registry):
    """8 seeds x 25 E-puck episodes from random poses in the training maze, 800 steps each, covering ground:
    under 5 % of the episodes ever touch a wall, and under 2.5 % of all steps are in contact.

    Not zero: a few random starts drive head-on into a corner or the 2 cm end of a wall, which can slip
    between the rays of the two front sensors (2 cm apart) and pin the robot there.
    """
    seeds, n = 8, 25
    touched, contact, travelled = [], [], []
    for seed in range(seeds):
        robot = robot_of(registry, sensors={"camera": None, "odometry": None})
        world = build(
            "world",
            {**world_node("epuck_training_maze"), "start": "random", "clearance": 0.03},
            registry=registry,
            body=robot.body,
            n_envs=n,
        )
        world.reset(np.random.default_rng(seed))
        robot.reset(np.random.default_rng(1000 + seed))
        ctrl = braitenberg(registry)
        crashes, dist, last = np.zeros(n), np.zeros(n), world.poses[:, 0, :2].copy()
        for _ in range(800):
            cmd = ctrl.act(robot.observe(world)[:, 0]) * robot.body.max_wheel_speed
            crashes += world.step(robot.wheel_speeds(cmd[:, None, :]))[:, 0]
            dist += np.linalg.norm(world.poses[:, 0, :2] - last, axis=-1)
            last = world.poses[:, 0, :2].copy()
        touched.append(crashes > 0)
        contact.append(crashes / 800)
        travelled.append(dist)
    touched, contact, travelled = map(np.concatenate, (touched, contact, travelled))
    assert touched.mean() < 0.05 and contact.mean() < 0.025, (touched.mean(), contact.mean())
    assert np.median(travelled) > 1.0
