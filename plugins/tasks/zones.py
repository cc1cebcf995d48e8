"""``ZoneVisits``: the tasks' bookkeeping of the zones each episode's robot has entered (compiled on a
``BatchedWorld`` by ``plugins.tasks.kernels.zone_entries``). Apart from ``plugins.tasks.base`` so that the
fused loop can tell it exactly without importing the tasks."""

from __future__ import annotations

import numpy as np


class ZoneVisits:
    """Per-episode bookkeeping of the arena's zones: ``update(world)``, called after each step, returns
    the number of zones each episode's robot ``robot`` is in for the first time (``float[B]``; a zone
    the robot starts in counts after the first step); ``visited[B, Z]`` is what it has seen."""

    def __init__(self, world, robot: int = 0):
        from plugins.tasks.kernels import zone_entries

        self.robot = robot
        self.visited = np.zeros((world.n_envs, len(world.zone_names)), dtype=bool)
        self._compiled = (world, zone_entries(world, robot))  # the same test compiled, for a BatchedWorld

    def update(self, world) -> np.ndarray:
        if self._compiled[1] is not None and self._compiled[0] is world:
            return self._compiled[1](self.visited)
        inside = world.in_zones()[:, self.robot, :]
        new = inside & ~self.visited
        self.visited |= inside
        return new.sum(axis=1).astype(np.float64)
