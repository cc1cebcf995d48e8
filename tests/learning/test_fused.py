"""The fused loop (plugins/tasks/fused.py) against the generic one (plugins/tasks/loop.py): bit-identical
steps, fitness and GA runs, the random streams consumed alike, the fallback to the generic path for
parts it does not know, the same contract errors; and the compiled reward pieces of plugins/tasks/base.py."""

import numpy as np
import pytest
import yaml

from framework.build import build
from framework.errors import ComponentError
from framework.interfaces import Preprocessor
from framework.registry import load_registry
from plugins.controllers.rbf import RBF, RBFConfig
from plugins.tasks import fused as fused_module
from plugins.tasks.base import ZoneVisits, step_score
from plugins.tasks.fused import FusedLoop, _compiled_exp_is_numpys
from plugins.tasks.loop import SensorimotorLoop
from tests.conftest import ROOT

REGISTRY = load_registry([])
EXPERIMENT_1_STAGES = dict(
    preprocess=[{"plugin": "perception"}, {"plugin": "pairing"}], postprocess=[{"plugin": "motor_quantise"}]
)
# name: (robot, world, controller, loop fields)
SETUPS = {
    "rbf_epuck": ("epuck", "epuck_training_maze", "rbf", EXPERIMENT_1_STAGES),
    # unquantised commands: the RBF's last bit shows
    "rbf_raw": ("epuck", "epuck_training_maze", "rbf", dict(preprocess=EXPERIMENT_1_STAGES["preprocess"])),
    "mlp_khepera": ("khepera", "khepera_exploration_maze", "mlp", dict(normalise=True)),
    "elman_khepera": ("khepera", "khepera_exploration_maze", "elman", dict(normalise=True)),
    # normalised readings into a mean pairing, plus an extra input column
    "mlp_mean_extra": (
        "epuck",
        "epuck_training_maze",
        "mlp",
        dict(normalise=True, extra_inputs=1, preprocess=[{"plugin": "pairing", "reduce": "mean"}]),
    ),
    # two IR sensors (one ray each for the front pair), the proximity term from the one not seen
    "mlp_two_sensors": ("epuck", "epuck_training_maze", "mlp", dict(inputs=["front"])),
}
FRONT = {
    "plugin": "ir_proximity",
    "channels": [7, 0],
    "rays_per_sensor": 1,
    "table": [[0.0, 1000.0, 0.05], [0.05, 10.0, 0.02]],
}


def world_node(name):
    node = yaml.safe_load((ROOT / "conf" / "world" / f"{name}.yaml").read_text())
    node.pop("defaults")
    node["plugin"] = node["engine"] = "batched"
    return node


def make_robot(model, noisy):
    noise = 1.0 if noisy else 0.0
    node = {
        "plugin": model,
        "motor_noise": 0.05 if noisy else 0.0,
        "sensors": {"ir": {"plugin": "ir_proximity", "noise_scale": noise}, "front": {**FRONT, "noise_scale": noise}},
    }
    return build("robot", node, registry=REGISTRY, seed=0)


def make_loop(fused, robot, fields):
    fields = dict(fields)
    stages = {
        key: [build("preprocessor", node, registry=REGISTRY) for node in fields.pop(key, [])]
        for key in ("preprocess", "postprocess")
    }
    cls = FusedLoop if fused else SensorimotorLoop
    return cls(robot, fields.pop("inputs", ["ir"]), stages["preprocess"], stages["postprocess"], "ir", **fields)


def make_pair(setup, noisy, B=24, R=1, seed=1):
    """The same episodes twice, (loop, world, controller) on the fused and on the generic loop."""
    model, world_name, controller_name, fields = SETUPS[setup]
    pair = []
    for fused in (True, False):
        robot = make_robot(model, noisy)
        loop = make_loop(fused, robot, fields)
        world = build("world", world_node(world_name), registry=REGISTRY, seed=0, body=robot.body, n_envs=B, n_robots=R)
        world.reset(np.random.default_rng(seed), np.tile(world.arena.start_poses[:R], (B, 1, 1)))
        robot.reset(np.random.default_rng(seed + 1))
        controller = build(
            "controller", {"plugin": controller_name}, registry=REGISTRY, n_inputs=loop.n_inputs, n_outputs=2
        )
        controller.load(np.random.default_rng(seed + 2).uniform(-2, 2, (B * R, controller.n_params)))
        pair.append((loop, world, controller))
    return pair


def assert_same_steps(pair, steps=60, masks=True, mix=False, seed=5):
    """Step both sides alike (random stop-on-crash-like ``moving`` masks, extra inputs) and compare
    everything; with ``mix`` every third step of the fused side goes through the generic method."""
    (fused, world, controller), (generic, world_g, controller_g) = pair
    rng = np.random.default_rng(seed)
    B = world.n_envs
    extra = rng.uniform(0, 1, (B, fused.extra_inputs)) if fused.extra_inputs else None
    for t in range(steps):
        moving = (rng.random(B) > 0.2) if masks and t % 2 else None
        step_of = SensorimotorLoop.step if mix and t % 3 == 1 else FusedLoop.step
        a = step_of(fused, world, controller, moving, extra, check=t == 0)
        b = generic.step(world_g, controller_g, moving, extra, check=t == 0)
        np.testing.assert_array_equal(a.commands, b.commands)
        np.testing.assert_array_equal(a.proximity, b.proximity)
        assert a.proximity.dtype == b.proximity.dtype and a.commands.dtype == b.commands.dtype
        np.testing.assert_array_equal(a.crashed, b.crashed)
        np.testing.assert_array_equal(world.poses, world_g.poses)
        if hasattr(controller, "context"):
            np.testing.assert_array_equal(controller.context, controller_g.context)
    assert fused._plan(world, controller) is not None  # the compiled path was taken
    robot, robot_g = fused.robot, generic.robot
    assert robot._motor_rng.random() == robot_g._motor_rng.random()  # the streams were consumed alike
    assert robot.sensors["ir"].rng.random() == robot_g.sensors["ir"].rng.random()


# ------------------------------------------------------------------------------------------ steps
@pytest.mark.parametrize("noisy", [False, True], ids=["noiseless", "noisy"])
@pytest.mark.parametrize("setup", sorted(SETUPS))
def test_fused_steps_equal_generic_steps(setup, noisy):
    assert_same_steps(make_pair(setup, noisy))


def test_two_robots_per_episode_step_alike():
    assert_same_steps(make_pair("rbf_raw", noisy=True, R=2))


def test_elman_copy_layer_stays_consistent_when_fused_and_generic_steps_mix():
    assert_same_steps(make_pair("elman_khepera", noisy=True), mix=True)


# ------------------------------------------------------------------------------------ whole runs
def make_task(
    fused,
    task="obstacle_avoidance",
    controller="rbf",
    robot="epuck",
    world="epuck_training_maze",
    motor_noise=0.0,
    sensors=None,
    **fields,
):
    node = {"plugin": robot, "motor_noise": motor_noise, **({"sensors": sensors} if sensors else {})}
    robot = build("robot", node, registry=REGISTRY, seed=0)
    node = world_node(world)

    def make_world(n, n_robots=1, **overrides):
        return build(
            "world",
            {**node, **overrides},
            registry=REGISTRY,
            seed=0,
            body=robot.body,
            n_envs=n,
            n_robots=n_robots,
            mounted_lights=robot.mounted_lights,
        )

    task = build(
        "task", {"plugin": task, "fused": fused, **fields}, registry=REGISTRY, robot=robot, make_world=make_world
    )
    return task, task.make_controller(lambda **kw: build("controller", {"plugin": controller}, registry=REGISTRY, **kw))


class Recorder:
    """A task that remembers every fitness it returned."""

    def __init__(self, task):
        self.task, self.fitness = task, []

    def evaluate(self, controller, rng):
        self.fitness.append(self.task.evaluate(controller, rng))
        return self.fitness[-1]


@pytest.mark.parametrize("motor_noise", [0.0, 0.05])
def test_ga_run_of_experiment_1_is_the_same_on_the_fused_loop(motor_noise):
    runs = []
    for fused in (True, False):
        task, controller = make_task(fused, motor_noise=motor_noise, steps=120)
        ga = build("learner", {"plugin": "ga", "population": 10, "generations": 3}, registry=REGISTRY, seed=0)
        recorder = Recorder(task)
        result = ga.fit(recorder, controller, np.random.default_rng(11))
        runs.append((recorder.fitness, result.best_params, task, controller))
    (fitness, best, task, controller), (fitness_g, best_g, *_) = runs
    plan = task.loop._plan(task.world(20), controller)
    assert isinstance(task.loop, FusedLoop) and plan is not None
    assert bool(plan._block) == _compiled_exp_is_numpys()  # the episodes ran in compiled blocks
    np.testing.assert_array_equal(np.array(fitness), np.array(fitness_g))
    np.testing.assert_array_equal(best, best_g)


def test_a_block_of_draws_is_the_draws_of_its_steps_one_after_another():
    steps, shape = 7, (5, 1, 8)
    block, one_by_one = np.random.default_rng(3), np.random.default_rng(3)
    into = np.empty((steps, np.prod(shape)))
    block.standard_normal(out=into)
    np.testing.assert_array_equal(into, [one_by_one.standard_normal(shape).reshape(-1) for _ in range(steps)])
    np.testing.assert_array_equal(
        block.uniform(-0.05, 0.05, (steps, 10)),
        [one_by_one.uniform(-0.05, 0.05, (5, 1, 2)).reshape(-1) for _ in range(steps)],
    )
    assert block.random() == one_by_one.random()


@pytest.mark.parametrize("steps_per_block", [None, 16])
def test_commands_failing_in_the_middle_of_a_block_fail_as_the_generic_step_does(steps_per_block, monkeypatch):
    # unit 0 at the perceptions of open space (all 0) with infinite weights and a width that makes its exp
    # 0 (inf * 0: NaN) beyond a squared distance of 1: full speed ahead from the start poses (a wall at
    # one side, perception 1) until more comes into view. With 16 steps per block the failing block is a
    # later one, whose successor's draws are being made on the drawing thread when it fails.
    if steps_per_block:
        monkeypatch.setattr(fused_module, "BLOCK_DRAWS", steps_per_block * 6 * 8)  # 6 episodes x 8 IR
    outcomes = []
    for fused in (True, False):
        task, net = make_task(fused, motor_noise=0.05, steps=300)
        units = np.zeros((net.units, net.block_size))
        units[:, net.n_inputs] = 1.0
        units[0, net.n_inputs :] = (np.sqrt(1 / 700) - 1e-6, np.inf, np.inf)
        net.load(np.tile(np.concatenate([units.ravel(), [0.0, 0.0]]), (3, 1)))
        with pytest.raises(ComponentError, match="NaN") as error:
            task.run(net, np.random.default_rng(4))
        world = task.world(6)
        outcomes.append(
            (str(error.value), world.poses, task.robot._motor_rng.random(), task.robot.sensors["ir"].rng.random())
        )
    (message, poses, motor, sensor), generic = outcomes
    assert (message, motor, sensor) == (generic[0], generic[2], generic[3])
    np.testing.assert_array_equal(poses, generic[1])
    start = np.asarray(task.world(6).arena.start_poses)[:2, :2]
    assert not np.allclose(poses[:2, 0, :2], start, atol=0.01)  # it failed after many steps, not at the first


def test_an_obstacle_avoidance_run_with_two_sensors_is_the_same_on_the_fused_loop():
    # the controller sees the front pair alone (its own noise stream, drawn first), the reward the 8 IR
    results, tasks = [], []
    for fused in (True, False):
        task, net = make_task(
            fused,
            motor_noise=0.05,
            sensors={"ir": {"plugin": "ir_proximity"}, "front": FRONT},
            inputs=["front"],
            preprocess=[],
            steps=100,
        )
        net.load(np.random.default_rng(2).uniform(-2, 2, (6, net.n_params)))
        results.append(task.run(net, np.random.default_rng(4)))
        tasks.append((task, net))
    task, net = tasks[0]
    assert task.loop.names == ["front", "ir"]
    assert bool(task.loop._plan(task.world(12), net)._block) == _compiled_exp_is_numpys()
    for key in ("fitness", "trial_fitness", "crash_steps", "score", "visited"):
        np.testing.assert_array_equal(results[0][key], results[1][key])


@pytest.mark.parametrize("controller", ["mlp", "elman"])
def test_exploration_fitness_is_the_same_on_the_fused_loop(controller):
    results = []
    for fused in (True, False):
        task, net = make_task(
            fused,
            task="exploration",
            controller=controller,
            robot="khepera",
            world="khepera_exploration_maze",
            steps=80,
        )
        net.load(np.random.default_rng(2).uniform(-2, 2, (6, net.n_params)))
        results.append(task.run(net, np.random.default_rng(4)))
    for key in ("fitness", "trial_fitness", "crash_steps", "visited"):
        np.testing.assert_array_equal(results[0][key], results[1][key])


# -------------------------------------------------------------------------------------- fallback
class TracedRBF(RBF):
    """A third-party subclass: its ``act`` may differ from RBF's, so it must go generic."""

    calls = 0

    def act(self, obs):
        TracedRBF.calls += 1
        return super().act(obs)


class Halve(Preprocessor):
    def size(self, n_in):
        return n_in

    def __call__(self, values):
        return np.asarray(values) / 2.0


def test_unknown_parts_take_the_generic_path_and_still_work():
    (fused, world, controller), (generic, world_g, controller_g) = make_pair("rbf_epuck", noisy=True)
    traced = TracedRBF(RBFConfig(), n_inputs=fused.n_inputs, n_outputs=2)
    traced.load(controller.params)
    for t in range(5):
        a = fused.step(world, traced, check=t == 0)
        b = generic.step(world_g, controller_g, check=t == 0)
        np.testing.assert_array_equal(a.commands, b.commands)
    assert TracedRBF.calls == 5 and fused._plan(world, traced) is None

    robot = make_robot("epuck", noisy=False)
    halving = FusedLoop(robot, ["ir"], [Halve()], [], "ir")
    world = build(
        "world", world_node("epuck_training_maze"), registry=REGISTRY, seed=0, body=robot.body, n_envs=4, n_robots=1
    )
    world.reset(np.random.default_rng(0))
    net = build("controller", {"plugin": "mlp"}, registry=REGISTRY, n_inputs=8, n_outputs=2)
    net.load(np.ones((4, net.n_params)))
    step = halving.step(world, net)
    assert step.commands.shape == (4, 1, 2) and halving._plan(world, net) is None


def test_a_nan_controller_fails_with_the_generic_error_before_the_motors_draw():
    pair = make_pair("mlp_khepera", noisy=True)
    messages = []
    for loop, world, controller in pair:
        params = controller.params.copy()
        params[3, 0] = np.nan
        controller.load(params)
        with pytest.raises(ComponentError) as error:
            loop.step(world, controller)
        messages.append(str(error.value))
    assert messages[0] == messages[1] and "NaN" in messages[0]
    assert pair[0][0].robot._motor_rng.random() == pair[1][0].robot._motor_rng.random()


# ---------------------------------------------------------------------------------- reward pieces
def test_compiled_zone_visits_equal_the_worlds_in_zones():
    node = world_node("epuck_training_maze")
    node["arena"]["zones"].append({"name": "box", "rect": [10, 10, 40, 30]})
    node["start"] = "random"  # robots all over the maze, wherever its zones are
    robot = make_robot("epuck", noisy=False)
    world = build("world", node, registry=REGISTRY, seed=0, body=robot.body, n_envs=64, n_robots=1)
    world.reset(np.random.default_rng(0))
    zones = ZoneVisits(world)
    reference = np.zeros_like(zones.visited)
    rng = np.random.default_rng(1)
    for _ in range(30):
        world.step(rng.uniform(-0.13, 0.13, (64, 1, 2)))
        inside = world.in_zones()[:, 0, :]
        expected = (inside & ~reference).sum(axis=1).astype(np.float64)
        reference |= inside
        np.testing.assert_array_equal(zones.update(world), expected)
        np.testing.assert_array_equal(zones.visited, reference)
    assert reference[:, :-1].any() and reference[:, -1].any()  # discs and the rectangle


def test_compiled_step_score_equals_the_numpy_formula():
    rng = np.random.default_rng(0)
    left, right = rng.uniform(-1, 1, 500), rng.uniform(-1, 1, 500)
    for proximity in (rng.uniform(0, 1, 500), rng.uniform(0, 1, 500).astype(np.float32)):
        v = (np.abs(left) + np.abs(right)) / 2.0
        dv = np.abs((left / 2 + 0.5) - (right / 2 + 0.5))
        expected = v * (1.0 - np.sqrt(dv)) * (1.0 - np.asarray(proximity, np.float64))
        np.testing.assert_array_equal(step_score(left, right, proximity), expected)
        np.testing.assert_array_equal(step_score(left[::2], right[::2], proximity[::2]), expected[::2])
