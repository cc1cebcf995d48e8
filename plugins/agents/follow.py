"""Motion layers of the hybrid agent (thesis Fig. 2.1): drive along waypoints, or down a planner's value
function, steering by the pose the observation carries (``observation["pose"]``: the localizer's
estimate on a real robot, the true pose in a test).

Steering is a pure-pursuit rule on the heading error ``e`` to the target: turn ``clip(turn_gain * e)``,
move forward ``speed * max(cos e, 0)``, so a robot facing away turns on the spot before it moves (a
differential drive can, and the planners ignore rotation: thesis 2.4). Commands are ``(left, right)``
in [-1, 1], fractions of the motors' maximum, as every controller's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import Layer, PlanFollowingLayer, Planner, ValueFunction
from framework.schema import bounded


def steer(pose: np.ndarray, target: np.ndarray, speed: float, turn_gain: float) -> np.ndarray:
    """``(left, right)`` in [-1, 1] that turn ``pose`` (x, y, theta) towards ``target`` (x, y) and drive to it."""
    dx, dy = float(target[0] - pose[0]), float(target[1] - pose[1])
    error = (np.arctan2(dy, dx) - pose[2] + np.pi) % (2 * np.pi) - np.pi
    turn = float(np.clip(turn_gain * error, -1.0, 1.0)) * speed
    forward = speed * max(float(np.cos(error)), 0.0)
    return np.clip(np.array([forward - turn, forward + turn]), -1.0, 1.0)


def waypoint_array(points: Any) -> np.ndarray | None:
    """``float[N >= 1, 2]`` of a list of ``[x, y]`` points; None if it is not one."""
    try:
        array = np.asarray(points if points is not None else np.zeros((0, 2)), dtype=np.float64)
    except (TypeError, ValueError):
        return None
    ok = array.ndim == 2 and array.shape[1] == 2 and len(array) > 0 and np.isfinite(array).all()
    return array if ok else None


@dataclass
class FollowWaypointsConfig:
    waypoints: Any = None  # [[x, y], ...] m; None: the caller's (e.g. the arena's route)
    reach: float = bounded(0.02, gt=0)  # m: a waypoint counts as reached this close
    speed: float = bounded(0.5, gt=0, le=1)  # fraction of the maximum wheel speed
    turn_gain: float = bounded(2.0, gt=0)  # turn command per radian of heading error

    def __post_init__(self):
        if self.waypoints is not None and waypoint_array(self.waypoints) is None:
            raise ConfigError(
                f"waypoints: a non-empty list of [x, y] (m), or null for the world's route; got {self.waypoints!r}"
            )


class FollowWaypoints(Layer):
    """Drive through ``waypoints`` in order; defers (None) once the last one is reached."""

    def __init__(self, config: FollowWaypointsConfig, *, route=None):
        # route: the caller's waypoints (a runner passes the arena's), used when the config gives none
        c = self.config = config
        points = waypoint_array(c.waypoints if c.waypoints is not None else route)
        if points is None:
            raise ConfigError(
                "follow_waypoints: waypoints must be a non-empty list of [x, y] (m); the world's "
                "arena has no route either"
            )
        self.waypoints, self.reach, self.speed, self.turn_gain = (
            points,
            float(c.reach),
            float(c.speed),
            float(c.turn_gain),
        )
        self.next = 0

    @property
    def done(self) -> bool:
        return self.next >= len(self.waypoints)

    def reset(self) -> None:
        self.next = 0

    def propose(self, observation: Mapping[str, Any]) -> np.ndarray | None:
        pose = np.asarray(observation["pose"], dtype=np.float64)
        while not self.done and np.hypot(*(self.waypoints[self.next] - pose[:2])) <= self.reach:
            self.next += 1
        if self.done:
            return None
        return steer(pose, self.waypoints[self.next], self.speed, self.turn_gain)


@dataclass
class FollowPlanConfig:
    reach: float = bounded(0.05, gt=0)  # m: the goal counts as reached this close
    speed: float = bounded(0.5, gt=0, le=1)
    turn_gain: float = bounded(2.0, gt=0)
    lookahead: int = bounded(
        3, ge=1
    )  # steer at the waypoint this many descent steps ahead (smoother than the next cell)


class FollowPlan(PlanFollowingLayer):
    """Drive down a planner's value function (steepest descent, thesis 2.4) to the nearest goal.

    ``plan_to(goals)`` (re)plans on the planner and grid the layer was built with (``Planner.replan``
    from its last value function while the grid is the same). Defers (None) without a plan, at the
    goal, or where the goal is unreachable from the pose.
    """

    def __init__(self, config: FollowPlanConfig, *, planner: Planner | None = None, grid: Any = None):
        c = self.config = config
        self.reach, self.speed, self.turn_gain, self.lookahead = (
            float(c.reach),
            float(c.speed),
            float(c.turn_gain),
            int(c.lookahead),
        )
        self.planner, self.grid = planner, grid
        self.values: ValueFunction | None = None
        self.goals = np.zeros((0, 2))

    def plan_to(self, goals: np.ndarray, budget: int | None = None) -> ValueFunction:
        if self.planner is None:
            raise ConfigError("follow_plan: no planner to plan with; the runner passes planner= and grid=")
        self.goals = np.asarray(goals, dtype=np.float64).reshape(-1, 2)
        if self.values is not None:
            self.values = self.planner.replan(self.values, self.grid, self.goals, budget=budget)
        else:
            self.values = self.planner.plan(self.grid, self.goals, budget=budget)
        return self.values

    def at_goal(self, pose: np.ndarray) -> bool:
        return len(self.goals) > 0 and float(np.min(np.hypot(*(self.goals - pose[:2]).T))) <= self.reach

    def propose(self, observation: Mapping[str, Any]) -> np.ndarray | None:
        if self.values is None:
            return None
        pose = np.asarray(observation["pose"], dtype=np.float64)
        if self.at_goal(pose):
            return None
        target, probe = None, np.array(pose)
        for _ in range(self.lookahead):
            waypoint = self.values.next_waypoint(probe)
            if waypoint is None:
                break
            target, probe = np.asarray(waypoint, dtype=np.float64), np.array([*waypoint, pose[2]])
        if target is None:  # in the goal's cell but not yet within reach, or unreachable
            value_at = getattr(self.values, "value_at", None)
            if value_at is None or not np.isfinite(value_at(pose[:2])):
                return None
            target = self.goals[np.argmin(np.hypot(*(self.goals - pose[:2]).T))]
        return steer(pose, target, self.speed, self.turn_gain)
