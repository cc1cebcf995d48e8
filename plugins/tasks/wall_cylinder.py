"""Task ``wall_cylinder``: active perception after Nolfi, thesis section 1.6 (Fig. 1.15).

A Khepera that sees only its six front IR sensors lives for ``steps`` steps in a 40 x 40 cm arena with
one small cylinder, in five trials from different starts. "In each simulation step, the trial score was
increased by 1, if the robot approached the cylinder, or 0.5, if the robot approached the wall"; the
fitness is the sum of the trial scores (0 .. trials x steps, 2500 for the thesis' 5 x 500).

"Approached the cylinder": the robot's centre in the arena's zone around the cylinder (Fig. 1.15's
bigger circle); "approached the wall": otherwise, the gap between the robot's body and the nearest
wall at most ``wall_distance`` (the thesis gives no distance; ours is about the IR sensors' range).
Batch layout, noise and dependencies: ``plugins.tasks.base``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import Kernel
from framework.schema import bounded
from plugins.tasks.base import EpisodeTask, EpisodeTaskConfig
from plugins.tasks.kernels import flat_positions, wall_cylinder_reward
from plugins.tasks.zones import ZoneVisits


@dataclass
class WallCylinderConfig(EpisodeTaskConfig):
    trials: int = bounded(5, ge=1)  # "five trials ... differed by the robot's starting location"
    steps: int = bounded(500, ge=1)  # "500 simulation steps"
    normalise: bool = True  # IR / 1023 into [0, 1]
    cylinder_reward: float = 1.0  # per step near the cylinder
    wall_reward: float = 0.5  # per step near a wall
    wall_distance: float = bounded(0.04, ge=0)  # m between body and wall that counts as near (the Khepera's
    # IR see ~5 cm)
    zone: str = "cylinder_zone"  # the arena zone that counts as near the cylinder


class WallCylinder(EpisodeTask):
    """Thesis 1.6: +1 per step near the cylinder, +0.5 near a wall, summed over the trials."""

    name = "wall_cylinder"

    def __init__(self, config: WallCylinderConfig, **deps):
        super().__init__(config, **deps)
        self.cylinder_reward, self.wall_reward = float(config.cylinder_reward), float(config.wall_reward)
        self.wall_distance, self.zone = float(config.wall_distance), str(config.zone)

    def _zone_index(self, world) -> int:
        if self.zone not in world.zone_names:
            raise ConfigError(
                f"task 'wall_cylinder': arena '{world.arena.name}' has no zone '{self.zone}'; "
                f"its zones: {world.zone_names}"
            )
        return world.zone_names.index(self.zone)

    def begin(self, world, rng, policies):
        super().begin(world, rng, policies)
        B = world.n_envs
        return {
            "zone": self._zone_index(world),
            "zones": ZoneVisits(world),  # the zones' shapes as the kernel tests them
            "near_cylinder": np.zeros(B, dtype=np.int64),
            "last_near_cylinder": np.zeros(B, dtype=np.bool_),
        }

    def reward_kernel(self, world, episode):
        """``plugins.tasks.kernels.wall_cylinder_reward`` on the world geometry's walls and cylinders."""
        geometry = world.geometry
        state = (episode["zone"], *episode["zones"].arguments(flat_positions(world)[0]), geometry.seg64)
        state += (geometry.circ64, float(world.robot_radius), self.wall_distance, self.cylinder_reward)
        return Kernel(
            wall_cylinder_reward, (*state, self.wall_reward, episode["near_cylinder"], episode["last_near_cylinder"])
        )

    def summarise(self, world, episode):
        return {"steps_near_cylinder": episode["near_cylinder"], "ends_near_cylinder": episode["last_near_cylinder"]}

    def success(self, result):
        """Near the cylinder at the end of every trial: it found the cylinder and stayed."""
        return result["ends_near_cylinder"].all(axis=1)
