"""The hybrid agent's layers: the waypoint follower drives an E-puck along the localization arena's
route (Fig. 2.6) on its true pose, and the reactive layer takes over near a wall."""

from types import SimpleNamespace

import numpy as np
import pytest

from framework.build import build, resolve
from framework.errors import ConfigError
from plugins.agents.follow import FollowWaypoints, FollowWaypointsConfig, steer
from plugins.agents.stack import Halt, build_agent
from plugins.tasks.loop import SensorimotorLoop
from tests.learning.builders import REGISTRY, world_node


def ctx_like():
    return SimpleNamespace(
        registry=REGISTRY,
        build=lambda kind, node, where=None, **deps: build(kind, node, registry=REGISTRY, where=where, seed=0, **deps),
    )


def epuck_in(arena: str):
    robot = build("robot", {"plugin": "epuck"}, registry=REGISTRY, seed=0)
    world = build(
        "world",
        world_node(arena),
        registry=REGISTRY,
        seed=0,
        body=robot.body,
        n_envs=1,
        n_robots=1,
        mounted_lights=robot.mounted_lights,
    )
    world.reset(np.random.default_rng(0))
    robot.reset(np.random.default_rng(0))
    return robot, world


def drive(agent, robot, world, steps):
    loop = SensorimotorLoop(robot, ["ir"], [], [], where="test")
    poses, crashes = [], 0
    for _ in range(steps):
        pose = world.poses[0, 0].copy()
        command = agent.act({"pose": pose, "ir": robot.sensors["ir"].read(world)[0, 0]})
        _, crashed = loop.drive(world, command.reshape(1, 2))
        crashes += int(crashed.any())
        poses.append(pose)
    return np.array(poses), crashes


def test_steer_turns_towards_the_target_and_on_the_spot_when_facing_away():
    left, right = steer(np.array([0.0, 0.0, 0.0]), np.array([1.0, 1.0]), 0.5, 2.0)
    assert right > left > -1  # target to the left: the right wheel is faster
    behind = steer(np.array([0.0, 0.0, 0.0]), np.array([-1.0, 0.0]), 0.5, 2.0)
    assert behind.sum() == pytest.approx(0.0)  # no forward motion, a turn on the spot


def test_agent_follows_the_route_of_fig_2_6_without_crashing():
    robot, world = epuck_in("localization_arena")
    route = world.arena.route
    agent = build_agent(
        ctx_like(),
        [{"plugin": "avoid_obstacles"}, {"plugin": "follow_waypoints"}, {"plugin": "halt"}],
        "runner.agent",
        robot=robot,
        route=route,
    )
    poses, crashes = drive(agent, robot, world, 1500)
    follower = agent.layers[1]
    assert follower.done, f"stopped at {poses[-1][:2]} before waypoint {follower.next}"
    assert crashes == 0
    assert np.hypot(*(poses[-1][:2] - route[-1])) < 0.03
    # it passed near every waypoint on the way
    for point in route:
        assert np.min(np.hypot(*(poses[:, :2] - point).T)) <= 0.021


def test_reactive_layer_takes_over_only_near_a_wall():
    robot, world = epuck_in("localization_arena")
    agent = build_agent(ctx_like(), [{"plugin": "avoid_obstacles"}, {"plugin": "halt"}], "runner.agent", robot=robot)
    avoid = agent.layers[0]
    assert avoid.propose({"ir": np.zeros(8)}) is None
    near = np.zeros(8)
    near[0] = 1000.0  # ps0, the right-front sensor: turn left
    left, right = avoid.propose({"ir": near})
    assert right > left
    assert isinstance(agent.layers[1], Halt)


def test_bad_layer_configs_are_clear_errors():
    robot, _ = epuck_in("localization_arena")
    with pytest.raises(ConfigError, match="no sensor 'sonar'"):
        build_agent(ctx_like(), [{"plugin": "avoid_obstacles", "sensor": "sonar"}], "runner.agent", robot=robot)
    with pytest.raises(ConfigError, match="at least one layer"):
        build_agent(ctx_like(), [], "runner.agent")
    with pytest.raises(ConfigError, match="waypoints must be"):
        FollowWaypoints(FollowWaypointsConfig())  # no waypoints and no route from the runner


@pytest.mark.parametrize(
    "node, message",
    [
        ({"plugin": "follow_waypoints", "speed": 1.5}, "layer.speed: must be <= 1, got 1.5 (layer 'follow_waypoints')"),
        (
            {"plugin": "follow_waypoints", "waypoints": [[0, 0], [1]]},
            "layer.waypoints: a non-empty list of [x, y] (m), or null for the world's route; got [[0, 0], [1]] "
            "(layer 'follow_waypoints')",
        ),
        ({"plugin": "follow_plan", "reach": 0}, "layer.reach: must be > 0, got 0.0 (layer 'follow_plan')"),
        ({"plugin": "follow_plan", "lookahead": 0}, "layer.lookahead: must be >= 1, got 0 (layer 'follow_plan')"),
        (
            {"plugin": "avoid_obstacles", "controller": {"plugin": "braitenberg", "colour": 1}},
            "layer.controller (controller 'braitenberg'): unknown parameter 'colour'",
        ),
    ],
)
def test_a_layer_value_out_of_range_is_refused_with_the_config_naming_the_key(node, message):
    """Checked with the config (``resolve``: what ``--cfg job`` does), before any robot exists."""
    with pytest.raises(ConfigError) as raised:
        resolve("layer", node, REGISTRY)
    assert str(raised.value).startswith(message) and "\n" not in str(raised.value)
