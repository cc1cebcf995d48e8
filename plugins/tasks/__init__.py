"""Tasks: the fitness evaluations a learner searches, one per experiment of thesis chapter 1."""

from framework.hookspecs import hookimpl
from plugins.tasks.collective_homing import CollectiveHoming, CollectiveHomingConfig
from plugins.tasks.exploration import Exploration, ExplorationConfig
from plugins.tasks.obstacle_avoidance import ObstacleAvoidance, ObstacleAvoidanceConfig
from plugins.tasks.wall_cylinder import WallCylinder, WallCylinderConfig


@hookimpl
def register_components(register):
    register(
        "task",
        "obstacle_avoidance",
        ObstacleAvoidance,
        ObstacleAvoidanceConfig,
        "thesis 1.4.1: E-puck maze, mean V(1-sqrt dV)(1-i) per trial plus zones visited",
    )
    register(
        "task",
        "exploration",
        Exploration,
        ExplorationConfig,
        "thesis 1.4.4: Khepera maze, a random zone per trial from four starts",
    )
    register(
        "task",
        "collective_homing",
        CollectiveHoming,
        CollectiveHomingConfig,
        "thesis 1.5: three Kheperas, the leader carries a light, T = L x M1 x M2, stop at a collision",
    )
    register(
        "task",
        "wall_cylinder",
        WallCylinder,
        WallCylinderConfig,
        "thesis 1.6: six front IR, +1 near the cylinder, +0.5 near a wall",
    )
