"""Compiled blocks (plugins/tasks/blocks.py) against the per-step path: the same kernels composed, so
bit-identical results for every network on every task that has a compiled reward; the path taken is
named, with the part that sends a run per step; a part without a kernel (a third-party controller)
runs per step."""

import numpy as np
import pytest

from framework.interfaces import Controller
from plugins.tasks import blocks
from plugins.tasks.blocks import COMPILED
from plugins.tasks.zones import ZoneVisits
from tests.learning.builders import make_task, world_node

EPUCK, KHEPERA = {"plugin": "epuck", "motor_noise": 0.05}, {"plugin": "khepera", "motor_noise": 0.05}
NETWORKS = {"rbf": {"plugin": "rbf"}, "mlp": {"plugin": "mlp"}, "elman": {"plugin": "elman"}}
TASKS = {  # the tasks with a compiled reward, reduced
    "obstacle_avoidance": ({"plugin": "obstacle_avoidance", "steps": 30}, EPUCK, world_node("epuck_training_maze")),
    "exploration": (
        {"plugin": "exploration", "steps": 30, "trials": 2},
        KHEPERA,
        world_node("khepera_exploration_maze"),
    ),
    "wall_cylinder": (  # thesis 1.6: the six front IR sensors; the reward is near the cylinder or a wall
        {"plugin": "wall_cylinder", "steps": 30, "trials": 2},
        {**KHEPERA, "sensors": {"ir": {"plugin": "ir_proximity", "channels": [0, 1, 2, 3, 4, 5]}}},
        world_node("wall_cylinder_arena"),
    ),
    "collective_homing": (  # thesis 1.5: IR, light and ground; the followers start within the light's reach
        {"plugin": "collective_homing", "steps": 30, "trials": 2, "group_start": 0.12},
        {
            **KHEPERA,
            "light_bulb": [0],
            "sensors": {
                "ir": {"plugin": "ir_proximity"},
                "light": {"plugin": "light"},
                "ground": {"plugin": "ground", "flip_probability": 0.05},
            },
        },
        world_node("collective_arena"),
    ),
}


def both_paths(task_node, robot, world, controller, policies=5, seed=3):
    """``task.run`` of one population in compiled blocks and per step: ``(results, paths)``."""
    results, paths = [], []
    for fused in (True, False):
        task, make = make_task({**task_node, "fused": fused}, robot, world, controller)
        net = make()
        net.load(np.random.default_rng(seed).uniform(-2, 2, (policies, net.n_params)))
        results.append(task.run(net, np.random.default_rng(seed + 1)))
        paths.append(task.path)
    return results, paths


# experiment 1's network on its task, Table 1.4's three on theirs (the compositions framework.warm compiles) and
# Fig. 1.15's
@pytest.mark.parametrize(
    "task, network",
    [("obstacle_avoidance", "rbf"), ("exploration", "rbf"), ("exploration", "mlp"), ("exploration", "elman")]
    + [("wall_cylinder", network) for network in NETWORKS]
    + [("collective_homing", "mlp")],
)
def test_compiled_blocks_give_the_per_step_numbers(task, network, monkeypatch):
    # blocks of 4 steps: a run of 29 block steps crosses several blocks and their draws made ahead
    monkeypatch.setattr(blocks, "BLOCK_DRAWS", 4 * 24 * 10 * 2)
    (compiled, per_step), paths = both_paths(*TASKS[task], NETWORKS[network])
    assert paths == [COMPILED, "per step"]
    assert compiled.keys() == per_step.keys()
    for key in compiled:
        np.testing.assert_array_equal(compiled[key], per_step[key], err_msg=key)
    assert compiled["fitness"].std() > 0  # the policies differ: the comparison sees something


@pytest.mark.parametrize(
    "change, why",
    [
        ({"world": {**world_node("epuck_training_maze"), "plugin": "box2d", "engine": "box2d"}}, "world Box2DWorld"),
        ({"robot": {**EPUCK, "sensors": {"ir": {"plugin": "ir_proximity"}, "odometry": {"plugin": "odometry"}}}}, None),
        ({"reward": "numpy"}, "task 'obstacle_avoidance' has no compiled reward"),
    ],
)
def test_a_part_without_a_kernel_runs_per_step_and_is_named(change, why):
    task_node, robot, world = TASKS["obstacle_avoidance"]
    task_node, robot, world = change.get("task", task_node), change.get("robot", robot), change.get("world", world)
    if "odometry" in robot.get("sensors", {}):
        task_node, why = {**task_node, "inputs": ["ir", "odometry"]}, "sensor 'odometry' (Odometry) has no kernel"
    task, make = make_task({**task_node, "steps": 5}, robot, world, NETWORKS["mlp"])
    if "reward" in change:  # a task whose reward is its own numpy code, as a third-party task writes it
        task.reward_kernel = lambda world, episode: None
        task.reward = lambda world, episode, step: np.ones(world.n_envs)
    net = make()
    net.load(np.random.default_rng(0).uniform(-1, 1, (2, net.n_params)))
    task.run(net, np.random.default_rng(1))
    assert task.path.startswith("per step (") and why in task.path, task.path


class NumpyMLP(Controller):
    """A third-party controller without a kernel: a one-layer perceptron in numpy, as a plugin writes it."""

    def __init__(self, n_inputs):
        self.n_inputs, self.n_outputs = n_inputs, 2
        self.load(np.zeros((1, self.n_params)))

    @property
    def n_params(self):
        return 2 * self.n_inputs + 2

    def load(self, params):
        self.params = np.asarray(params, dtype=float)

    def reset(self, mask=None):
        pass

    def act(self, obs):
        w = self.params[:, : 2 * self.n_inputs].reshape(-1, 2, self.n_inputs)
        return np.tanh(np.einsum("boi,bi->bo", w, obs) + self.params[:, 2 * self.n_inputs :])


def test_a_third_party_controller_runs_per_step_with_its_own_numbers():
    """Its ``act`` is what runs (so its numbers are what they were before compiled blocks existed): the
    same policy as the built-in MLP without hidden layers (eq. 1.2 with t = 2 is tanh) gives the same
    fitness up to the order of the sums (einsum's against the kernel's: a few ulps)."""
    task_node, robot, world = TASKS["exploration"]
    fitness, paths = [], []
    for controller in ("third party", {"plugin": "mlp", "hidden": [], "steepness": 2.0}):
        node = NETWORKS["mlp"] if controller == "third party" else controller
        task, make = make_task(task_node, {**robot, "motor_noise": 0.0}, world, node)
        net = NumpyMLP(task.n_inputs) if controller == "third party" else make()
        net.load(np.random.default_rng(0).uniform(-2, 2, (4, net.n_params)))
        fitness.append(task.run(net, np.random.default_rng(1))["fitness"])
        paths.append(task.path)
    assert paths == ["per step (controller NumpyMLP has no kernel)", COMPILED]
    np.testing.assert_allclose(fitness[0], fitness[1], rtol=1e-6)  # ulps apart per step, 30 steps


def test_compiled_zone_visits_equal_the_worlds_in_zones():
    task, _ = make_task(*TASKS["exploration"], NETWORKS["mlp"])
    world = task.world(50)
    world.reset(np.random.default_rng(0))
    zones = ZoneVisits(world)
    seen = np.zeros_like(zones.visited)
    for _ in range(5):
        world.step(np.random.default_rng(1).uniform(-0.1, 0.1, (50, 1, 2)))
        inside = world.in_zones()[:, 0]
        entered = zones.update(world)
        np.testing.assert_array_equal(entered, (inside & ~seen).sum(axis=1))
        seen |= inside
        np.testing.assert_array_equal(zones.visited, seen)


@pytest.mark.parametrize("fused", [True, False])
def test_commands_refused_in_the_middle_of_a_block_fail_as_a_step_does(fused):
    """An RBF whose units sit at a near-wall perception: 800 steps/s ahead in open
    space, then, near a wall, 4000 (the loop's limit and the quantiser's levels widened after the
    loop's checks): the robot refuses them in a block as step by step, with the same message."""
    from plugins.robots.robot import WheelCommandError

    task_node, robot, world = TASKS["obstacle_avoidance"]
    task, make = make_task({**task_node, "steps": 400, "fused": fused}, robot, world, {"plugin": "rbf"})
    net = make()
    task.loop.limit = 4000.0
    task.loop.postprocess[0].levels = np.array([-4000.0, 800.0, 4000.0])
    centres = np.full((5, 3), [3.0, 5.0, 3.0])  # VERYFAR, NEAR, VERYFAR: a wall ahead
    net.load(net.pack(centres, np.full(5, 2.0), np.full((5, 2), 2.0), [0.2, 0.2])[None])
    with pytest.raises(WheelCommandError, match=r"wheel command 4000 from controller RBF is outside \[-1000, 1000\]"):
        task.run(net, np.random.default_rng(0))
    assert task.path == (COMPILED if fused else "per step")
