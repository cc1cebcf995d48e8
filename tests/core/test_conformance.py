"""The conformance checks accept conforming components and name what a broken one gets wrong.

Every check runs on a toy of its role (``tests/fixtures/conformance_toys.py``) and, where the role has
built-in plugins, on them through the registry; every check rejects a deliberately broken variant for
the one reason the variant was broken for, with a ``ConformanceError`` naming it.
"""

import numpy as np
import pytest

from embodied_hello.plugin import Oscillator, OscillatorConfig
from framework.build import build
from framework.errors import ConfigError
from framework.registry import default_registry
from framework.testing import (
    ConformanceError,
    check_controller,
    check_learner,
    check_localizer,
    check_planner,
    check_robot,
    check_sensor,
    check_task_planner,
    check_world,
    probe_arena,
    probe_hardware,
    probe_world,
)
from plugins.task_planners.instances import generate_instance
from tests.fixtures import conformance_toys as toys
from tests.fixtures.plugins.toy import LinearController


@pytest.fixture(scope="module")
def registry():
    return default_registry()


# ------------------------------------------------------------------------------------------ controller
@pytest.mark.parametrize(
    "make",
    [
        lambda: LinearController(gain=1.0, n_inputs=3, n_outputs=2),
        lambda: Oscillator(OscillatorConfig(), n_inputs=8, n_outputs=2),
        lambda: toys.AffineController(3, 2),
        lambda: toys.LeakyController(3, 2),
        lambda: toys.ConstantController(1, 3),
    ],
    ids=["toy_linear", "oscillator", "affine", "leaky", "constant"],
)
def test_controllers_conform(make):
    check_controller(make)


def test_braitenberg_conforms_on_the_epuck_ir_range(registry):
    robot = build(
        "robot",
        {"plugin": "epuck", "sensors": {"ir": {"plugin": "ir_proximity"}, "camera": None, "odometry": None}},
        registry=registry,
    )
    specs = [s.spec for s in robot.sensors.values()]
    assert [(s.low, s.high) for s in specs] == [(0.0, 4095.0)]
    make = lambda: build("controller", {"plugin": "braitenberg"}, registry=registry, n_inputs=8, n_outputs=2)  # noqa: E731
    check_controller(make, input_range=specs)
    check_controller(make, input_range=(0.0, 4095.0), batch=1)


BROKEN_CONTROLLERS = [
    (toys.NaNOnZerosController, r"^act returned NaN or inf on all-zero inputs"),
    (toys.OverflowController, r"^act returned NaN or inf on inputs at \+1000"),
    (toys.MixingController, r"^row b of act depends on other rows"),
    (toys.WrongShapeController, r"^act returned shape \(3, 1\) on all-zero inputs, expected \(3, 2\)"),
    (toys.NondeterministicController, r"^act: not deterministic"),
    (toys.RaisingController, r"^act raised ValueError on inputs at -1000: negative inputs are not supported"),
    (toys.LenientLoadController, r"^load accepted params \[3, 7\] \(n_params is 8\)"),
    (toys.IndexErrorLoadController, r"^load raised IndexError for params \[3, 7\] \(n_params is 8\)"),
    (toys.WrongInitialParamsController, r"^initial_params returned shape \(9,\), expected \(8,\)"),
    (toys.SharedResetController, r"^reset\(mask\) changed rows outside the mask"),
    (toys.NoResetController, r"^reset\(mask\) did not restore the masked row's initial state"),
    (toys.StickyLoadController, r"^load did not reset every row's state"),
]


@pytest.mark.parametrize("cls, message", BROKEN_CONTROLLERS, ids=[c.__name__ for c, _ in BROKEN_CONTROLLERS])
def test_broken_controllers_are_caught(cls, message):
    with pytest.raises(ConformanceError, match=message):
        check_controller(lambda: cls(n_inputs=3, n_outputs=2))


def test_a_component_error_is_reported_with_its_cause():
    with pytest.raises(ConformanceError) as caught:
        check_controller(lambda: toys.RaisingController(3, 2))
    assert isinstance(caught.value.__cause__, ValueError)


def test_the_sensor_range_is_probed():
    """Broken only at 4095: passes without an input range, fails with the E-puck IR's."""
    make = lambda: toys.SaturatingSensorController(n_inputs=3, n_outputs=2)  # noqa: E731
    check_controller(make)
    with pytest.raises(ConformanceError, match=r"^act returned NaN or inf on inputs at input_range's high end"):
        check_controller(make, input_range=(0.0, 4095.0))


# --------------------------------------------------------------------------------------------- robots
@pytest.mark.parametrize("name", ["epuck", "khepera", "pioneer2"])
def test_builtin_robots_conform(name, registry):
    assert name in registry.names("robot")
    check_robot(build("robot", {"plugin": name}, registry=registry))


def test_toy_robot_conforms():
    check_robot(toys.ToyRobot())


@pytest.mark.parametrize(
    "cls, message",
    [
        (toys.NaNAcceptingRobot, r"^wheel_speeds accepted a NaN command instead of raising ValueError"),
        (toys.RuntimeErrorRobot, r"^wheel_speeds raised RuntimeError on a NaN command instead of ValueError"),
        (
            toys.SharedGeneratorRobot,
            r"^reset gave robot.sensors\['compass'\] another generator than child\(rng, 'sensors.compass'\)",
        ),
    ],
)
def test_broken_robots_are_caught(cls, message):
    with pytest.raises(ConformanceError, match=message):
        check_robot(cls())


# --------------------------------------------------------------------------------------------- worlds
def test_probe_world_has_everything_a_sensor_reads():
    world = probe_world()
    assert (world.n_envs, world.n_robots) == (6, 1)
    assert len(world.arena.circles) == 1 and len(world.arena.boxes) == 1 and len(world.arena.lights) == 1
    assert sorted(world.arena.landmark_colours) == ["blue", "green", "red"]
    assert [z.floor for z in world.arena.zones] == [True, False]
    assert world.in_zones()[0, 0, 0] and not world.in_zones()[1:, 0, 0].any()  # robot 0 starts on the floor zone
    assert (world.odometer != 0).all()  # it has turned on the spot
    ahead = world.cast_rays(np.zeros(1), np.zeros((1, 2)), 0.1)[:, 0, 0] - world.robot_radius
    assert (ahead[[1, 3, 4]] < 0.025).all()  # 2 cm from the wall, the cylinder and the box in front
    pair = probe_world(n_envs=3, n_robots=2)
    assert pair.poses.shape == (3, 2, 3)
    assert len({tuple(p) for p in pair.poses[..., :2].reshape(-1, 2).round(6)}) == 6
    with pytest.raises(ValueError, match="6 start poses"):
        probe_world(n_robots=7)
    assert probe_arena(0.22)["size"] == pytest.approx([5.28, 3.52])


def test_probe_world_conforms():
    check_world(lambda: probe_world(n_envs=3))
    check_world(lambda: probe_world(n_envs=2, n_robots=2, engine="box2d"))
    check_world(lambda: toys.WorldWrapper(probe_world(n_envs=2, n_robots=2)))


@pytest.mark.parametrize(
    "cls, message",
    [
        (toys.CreepingWorld, r"^zero wheel speeds moved a robot"),
        (toys.FarSightedWorld, r"^ray distances outside \[0, max_range\]"),
    ],
)
def test_broken_worlds_are_caught(cls, message):
    with pytest.raises(ConformanceError, match=message):
        check_world(lambda: cls(probe_world(n_envs=2)))


# -------------------------------------------------------------------------------------------- sensors
# Positions for the sensor kinds a robot lacks (mounts), so that every sensor goes on every robot.
EXPLICIT = {
    "ir_proximity": {
        "positions": [[0.03, 0.0], [0.0, 0.03]],
        "angles_deg": [0.0, 90.0],
        "table": [[0.0, 100.0, 0.0], [0.1, 0.0, 0.0]],
    },
    "light": {"positions": [[0.03, 0.0]], "angles_deg": [0.0], "range": 0.3},
    "camera": {"position": [0.03, 0.0], "half_fov": 0.5, "width_px": 40},
    "ground": {"positions": [[0.0, 0.0]]},
    "laser": {"position": [0.0, 0.0], "beams": 7, "fov_deg": 90.0, "max_range": 2.0},
}
_WORLDS: dict = {}


def probe_world_of(robot):
    if robot.hardware.name not in _WORLDS:
        _WORLDS[robot.hardware.name] = probe_world(body=robot.body)
    return _WORLDS[robot.hardware.name]


def carrying(registry, robot_name, sensor_name):
    """The robot built through the registry with this sensor as ``probe`` (on the robot's own mount, or
    with explicit positions where the robot lacks that kind)."""

    def robot_with(node):
        return build("robot", {"plugin": robot_name, "sensors": {"probe": node}}, registry=registry)

    try:
        return robot_with({"plugin": sensor_name})
    except ConfigError:
        if sensor_name not in EXPLICIT:
            pytest.skip(
                f"sensor '{sensor_name}' needs a mount robot '{robot_name}' lacks and the test knows no "
                "explicit positions for it"
            )
        return robot_with({"plugin": sensor_name, **EXPLICIT[sensor_name]})


@pytest.mark.parametrize("robot_name", ["epuck", "khepera", "pioneer2"])
def test_every_sensor_conforms_on_every_robot(robot_name, registry):
    sensors = registry.names("sensor")
    assert {"ir_proximity", "light", "ground", "camera", "laser", "odometry"} <= set(sensors)
    for sensor_name in sensors:
        robot = carrying(registry, robot_name, sensor_name)
        for seed in (0, 3):
            check_sensor(robot.sensors["probe"], probe_world_of(robot), seed=seed, hardware=robot.hardware)


def test_toy_sensor_conforms():
    check_sensor(toys.CompassSensor(), probe_world(), hardware=probe_hardware())
    check_sensor(toys.CompassSensor(), probe_world(n_envs=2, n_robots=3), hardware=toys.TOY_HARDWARE)


@pytest.mark.parametrize(
    "cls, message",
    [
        (toys.LoudCompass, r"^compass: readings in \[-1.9\d*, 1.9\d*\] outside \[-1.0, 1.0\]"),
        (toys.DoubleCompass, r"^compass: read must return float32, got float64"),
        (toys.UnseededCompass, r"^compass: read: not deterministic"),
        (toys.FailingCompass, r"^read raised RuntimeError: compass not calibrated"),
    ],
)
def test_broken_sensors_are_caught(cls, message):
    with pytest.raises(ConformanceError, match=message):
        check_sensor(cls(), probe_world(), hardware=probe_hardware())


def test_a_missing_mount_is_a_conformance_error(registry):
    laser = build("sensor", {"plugin": "laser"}, registry=registry)
    with pytest.raises(ConformanceError, match=r"^mount raised ConfigError: .*robot 'epuck'"):
        check_sensor(laser, probe_world(), hardware=probe_hardware("epuck"))


# ------------------------------------------------------------------------------------------- learning
TASK = toys.TargetTask()


def make_constant():
    return TASK.make_controller(toys.ConstantController)


def test_toy_learner_conforms_and_learns():
    check_learner(toys.RandomSearch, TASK, make_constant)
    result = toys.RandomSearch(generations=40, sigma=0.3).fit(TASK, make_constant(), np.random.default_rng(0))
    assert result.best_fitness > -0.5 and result.best_fitness > result.history[0]["mean"]


@pytest.mark.parametrize(
    "cls, message",
    [
        (toys.UnseededRandomSearch, r"^best_params: not deterministic"),
        (toys.CheckpointlessRandomSearch, r"^fit raised TypeError.*unexpected keyword argument 'checkpoint'"),
        (
            toys.ForgetfulRandomSearch,
            r"^load_state_dict\(state_dict\(\)\) lost keys: \['best_fitness', 'generation', 'sigma'\]",
        ),
    ],
)
def test_broken_learners_are_caught(cls, message):
    with pytest.raises(ConformanceError, match=message):
        check_learner(cls, TASK, make_constant)


# ------------------------------------------------------------------------------- localization, planning
POSE = np.array([0.5, 0.4, 1.2])


def test_toy_localizer_conforms():
    check_localizer(toys.DeadReckoning, POSE, observation=(POSE + 0.01, np.eye(3) * 1e-4))


@pytest.mark.parametrize(
    "cls, message",
    [
        (toys.SkewedDeadReckoning, r"^covariance is not symmetric after reset at a known pose"),
        (toys.ForgetfulDeadReckoning, r"^estimate \[0. 0. 0.\] far from the reset pose"),
        (toys.WorldFrameDeadReckoning, r"^predict\(\[0.1, 0.05, 0.2\]\) from \[0.5, 0.4, 1.2\] gave"),
    ],
)
def test_broken_localizers_are_caught(cls, message):
    with pytest.raises(ConformanceError, match=message):
        check_localizer(cls, POSE)


GOALS, START = np.array([[0.8, 0.2]]), np.array([0.2, 0.2])


def test_toy_planner_conforms():
    check_planner(toys.GridBFSPlanner(), toys.corridor_grid(), GOALS, START)
    values = toys.GridBFSPlanner().plan(toys.corridor_grid(), GOALS).values
    assert values[4, 4] > 0.6 * 1.5 and np.isinf(values[0, 0])  # around the wall, not through it; walls unreached


@pytest.mark.parametrize(
    "cls, message",
    [
        (toys.ClimbingPlanner, r"^steepest descent did not reach a goal in 10000 waypoints"),
        (toys.ImpatientPlanner, r"^descent stopped 0.\d\d m from the nearest goal \(tolerance 0.1 m\)"),
    ],
)
def test_broken_planners_are_caught(cls, message):
    with pytest.raises(ConformanceError, match=message):
        check_planner(cls(), toys.corridor_grid(), GOALS, START)


INSTANCE = generate_instance(6, 2, 2, seed=4)


def test_toy_task_planner_conforms():
    plan = check_task_planner(toys.SwapTaskPlanner(), INSTANCE, time_limit=0.5, deterministic=True)
    assert len(plan.solutions) >= 1


def test_builtin_greedy_task_planner_conforms(registry):
    check_task_planner(
        build("task_planner", {"plugin": "greedy"}, registry=registry, seed=0),
        INSTANCE,
        time_limit=0.5,
        deterministic=True,
    )


@pytest.mark.parametrize(
    "cls, message",
    [
        (
            toys.RepeatingTaskPlanner,
            r"^check_plan raised PlanError on the plan solve returned: solutions are not improving",
        ),
        (toys.BoastfulTaskPlanner, r"^time_limit=0 must return the greedy plan, marked not optimal"),
    ],
)
def test_broken_task_planners_are_caught(cls, message):
    with pytest.raises(ConformanceError, match=message):
        check_task_planner(cls(), INSTANCE, time_limit=0.5)
