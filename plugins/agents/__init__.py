"""Layers of the hybrid agent (thesis Fig. 2.1), kind ``layer``: reactive obstacle avoidance
(``avoid_obstacles``), a waypoint follower (``follow_waypoints``), the value-function follower
(``follow_plan``) and ``halt``; ``plugins.agents.stack.build_agent`` stacks them from config."""

from framework.hookspecs import hookimpl
from plugins.agents.follow import (
    FollowPlan,
    FollowPlanConfig,
    FollowWaypoints,
    FollowWaypointsConfig,
)
from plugins.agents.reactive import AvoidObstacles, AvoidObstaclesConfig
from plugins.agents.stack import Halt, HaltConfig


@hookimpl
def register_components(register):
    register(
        "layer",
        "avoid_obstacles",
        AvoidObstacles,
        AvoidObstaclesConfig,
        "reactive obstacle avoidance: any controller on one proximity sensor, above a threshold",
    )
    register(
        "layer",
        "follow_waypoints",
        FollowWaypoints,
        FollowWaypointsConfig,
        "drive through waypoints in order (pure pursuit on the pose estimate)",
    )
    register(
        "layer",
        "follow_plan",
        FollowPlan,
        FollowPlanConfig,
        "drive down a planner's value function (steepest descent) to the nearest goal",
    )
    register("layer", "halt", Halt, HaltConfig, "stand still: the bottom of a layer stack")
