"""The navigate runner (plugins/runners/navigate.py): the back-off reflex, and a reduced pioneer_building
run end to end: global localization on a small office map, then every goal, around a box not on the map."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from framework.build import resolve
from framework.errors import ConfigError
from framework.world.grid import OccupancyGrid, write_map
from plugins.navigation import BackOff

RADIUS = 0.219  # the Pioneer's (plugins/robots/hardware.py)


def back_off(steps: int = 3) -> BackOff:
    return BackOff(SimpleNamespace(angles=np.linspace(-np.pi / 2, np.pi / 2, 181)), RADIUS, 0.1, steps)


def test_back_off_reverses_from_a_wall_ahead_towards_the_freer_side_then_hands_back():
    reflex = back_off(steps=3)
    ranges = np.full(181, 5.0)
    ranges[85:96] = 0.28  # a wall 6 cm ahead of the bumper
    ranges[:60] = 1.0  # less room on the right
    proposed = np.array([0.5, 0.5])
    commands = [reflex.command(ranges, proposed) for _ in range(3)]
    for left, right in commands:
        assert left < 0 and right < 0 and right > left  # backing up, the front turning left (more room)
    assert reflex.count == 1
    assert np.array_equal(reflex.command(np.full(181, 5.0), proposed), proposed)


def test_back_off_ignores_a_wall_alongside_at_the_planners_clearance():
    reflex = back_off()
    ranges = np.full(181, 5.0)
    angles = np.linspace(-np.pi / 2, np.pi / 2, 181)
    side = angles > 0.3
    ranges[side] = 0.3 / np.sin(angles[side])  # a wall parallel to the heading, 0.3 m to the left
    proposed = np.array([0.5, 0.5])
    assert np.array_equal(reflex.command(ranges, proposed), proposed) and reflex.count == 0


def office() -> OccupancyGrid:
    """10 x 6 m at 5 cm: outer walls, an inner wall at x = 5 m open above y = 4 m, and a pillar in the
    left room (it breaks the two rooms' mirror symmetry, which would leave global localization two modes)."""
    values = np.zeros((120, 200), dtype=np.int8)
    values[:3, :] = values[-3:, :] = values[:, :3] = values[:, -3:] = 100
    values[:80, 99:102] = 100
    values[30:40, 40:50] = 100  # pillar (2.0-2.5, 1.5-2.0)
    return OccupancyGrid(values, 0.05, (0.0, 0.0, 0.0), "office")


def test_a_reduced_run_localizes_globally_and_reaches_every_goal_without_collisions(cli, tmp_path):
    map_yaml = write_map(office(), tmp_path / "office.yaml")
    result = cli(
        "experiment=pioneer_building",
        f"world.arena.map={map_yaml}",
        "world.arena.start_poses=[[1.5,4.0,0]]",
        "+world.arena.boxes=[[7.2,2.7,0.4,0.4]]",  # not on the map, on the way down: the laser layer steers round it
        "runner.goals=[[6.5,4.8],[7.5,1.0],[9.0,4.5]]",
        "runner.steps=1500",
        "runner.figure=false",
        "localizer.particles=10000",
        f"hydra.run.dir={tmp_path / 'run'}",
        timeout=120,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["localized"] and m["goals_reached"] == m["goals"] == 3
    assert m["collisions"] == 0
    # measured 0.05-0.07 m on seeds 0-3 (the map's 5 cm cells); a wrong mode taken for the pose is metres off
    assert m["localization_error_m_mean"] < 0.15


@pytest.mark.parametrize(
    "node, message",
    [
        ({"plugin": "navigate", "steps": 0}, "runner.steps: must be >= 1, got 0 (runner 'navigate')"),
        (
            {"plugin": "navigate", "back_off_distance": 0},
            "runner.back_off_distance: must be > 0, got 0.0 (runner 'navigate')",
        ),
        (
            {"plugin": "navigate", "goals": [[1, 2, 3]]},
            "runner.goals: a list of [x, y] points (m), got [[1, 2, 3]] (runner 'navigate')",
        ),
        (
            {"plugin": "navigate", "layers": []},
            "runner.layers: an agent needs at least one layer, e.g. [{plugin: follow_plan}, {plugin: halt}] (runner 'navigate')",
        ),
        (
            {"plugin": "navigate", "layers": [{"plugin": "follow_plan", "lookahead": 0}]},
            "runner.layers[0].lookahead: must be >= 1, got 0 (layer 'follow_plan')",
        ),
        (
            {"plugin": "localization", "look_around": -1},
            "runner.look_around: must be >= 0, got -1 (runner 'localization')",
        ),
        (
            {"plugin": "localization", "start_spread": [0.1]},
            "runner.start_spread: [metres, radians] >= 0, got [0.1] (runner 'localization')",
        ),
        (
            {"plugin": "localization", "steer_by": "ekf_known_start"},
            "runner.steer_by: 'true' or one of the rows mcl_no_landmarks, mcl_no_landmarks_known_start, mcl_landmarks, "
            "mcl_landmarks_known_start, ekf, got 'ekf_known_start' (runner 'localization')",
        ),
        (
            {"plugin": "localization", "starts": {"ekf": ["tracking"]}},
            "runner.starts.ekf: a list of distinct 'unknown' (uniform belief) and 'known' (the true start pose), got "
            "['tracking'] (runner 'localization')",
        ),
        (
            {"plugin": "localization", "follow": {"plugin": "follow_waypoints", "turn_gain": 0}},
            "runner.follow.turn_gain: must be > 0, got 0.0 (layer 'follow_waypoints')",
        ),
        (
            {"plugin": "dead_reckoning", "turn": "up"},
            "runner.turn: 'up' is not one of left, right (runner 'dead_reckoning')",
        ),
        ({"plugin": "dead_reckoning", "speed": 0}, "runner.speed: must be > 0, got 0.0 (runner 'dead_reckoning')"),
        ({"plugin": "build_map", "clearance": -0.1}, "runner.clearance: must be >= 0, got -0.1 (runner 'build_map')"),
        (
            {"plugin": "plan", "goal": [1.0, float("nan")]},
            "runner.goal: a point [x, y] in metres, got [1.0, nan] (runner 'plan')",
        ),
    ],
)
def test_a_runner_value_out_of_range_is_refused_with_the_config_naming_the_key(node, message):
    """``resolve`` is what ``--cfg job`` runs: nothing is built, no folder exists."""
    with pytest.raises(ConfigError) as raised:
        resolve("runner", node, where="runner")
    assert str(raised.value) == message
