"""Tasks built outside Hydra, as the ``evolve`` runner builds them, for the learning tests."""

from __future__ import annotations

import yaml

from framework.build import build
from framework.registry import load_registry
from tests.conftest import ROOT

REGISTRY = load_registry([])


def world_node(name: str, **changes) -> dict:
    """``conf/world/<name>.yaml`` as a node of the batched engine, with ``changes``."""
    node = yaml.safe_load((ROOT / "conf" / "world" / f"{name}.yaml").read_text())
    node.pop("defaults")
    node["plugin"] = "batched"
    node.update(changes)
    return node


def make_task(task: dict, robot: dict, world: dict, controller: dict):
    """``(task, make_controller)``: the task built with the robot and a ``make_world`` of the world node."""
    robot = build("robot", robot, registry=REGISTRY, seed=0)

    def make_world(n, **overrides):
        deps = {"body": robot.body, "n_envs": n, "n_robots": 1, "mounted_lights": robot.mounted_lights, **overrides}
        return build("world", world, registry=REGISTRY, seed=0, **deps)

    built = build("task", task, registry=REGISTRY, robot=robot, make_world=make_world)
    return built, lambda: built.make_controller(lambda **kw: build("controller", controller, registry=REGISTRY, **kw))


def obstacle_avoidance(steps: int = 60, trials: int = 2, world: str = "epuck_training_maze", **task):
    """Thesis 1.4.1's task (E-puck, RBF 3-5-2) and its controller."""
    built, make = make_task(
        {"plugin": "obstacle_avoidance", "steps": steps, "trials": trials, **task},
        {"plugin": "epuck"},
        world_node(world),
        {"plugin": "rbf"},
    )
    return built, make()
