"""Tasks: fitness evaluations a learner searches (thesis 1.4.1 ``obstacle_avoidance``)."""

from framework.hookspecs import hookimpl
from plugins.tasks.obstacle_avoidance import ObstacleAvoidance, ObstacleAvoidanceConfig


@hookimpl
def register_components(register):
    register("task", "obstacle_avoidance", ObstacleAvoidance, ObstacleAvoidanceConfig)
