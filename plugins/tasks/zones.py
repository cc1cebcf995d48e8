"""``ZoneVisits``: the tasks' bookkeeping of the zones each episode's robot has entered (the compiled
``plugins.tasks.kernels.zone_entries``, on any world's flat positions)."""

from __future__ import annotations

import numpy as np

from plugins.tasks.kernels import flat_positions, zone_entries


class ZoneVisits:
    """Per-episode bookkeeping of the arena's zones: ``update(world)``, called after each step, returns
    the number of zones each episode's robot ``robot`` is in for the first time (``float[B]``; a zone
    the robot starts in counts after the first step); ``visited[B, Z]`` is what it has seen."""

    def __init__(self, world, robot: int = 0):
        zones = world.arena.zones
        self.robot, self.world = robot, world
        self.visited = np.zeros((world.n_envs, len(zones)), dtype=bool)
        self.is_rect = np.array([zone.rect is not None for zone in zones], dtype=np.bool_)
        rects = np.array([zone.rect if zone.rect is not None else (0, 0, 0, 0) for zone in zones]).reshape(-1, 4)
        self.rects = {np.dtype(t): rects.astype(t) for t in (np.float32, np.float64)}  # the positions' precision
        self.radii2 = np.array([zone.radius**2 for zone in zones], dtype=np.float64)

    def arguments(self, x: np.ndarray) -> tuple:
        """``zone_entries``' zone arguments (after ``first``, before ``visited``) for positions like ``x``."""
        return self.world.zone_centres, self.is_rect, self.rects[x.dtype], self.radii2

    def update(self, world) -> np.ndarray:
        x, y = flat_positions(world)
        out = np.empty(len(self.visited))
        zone_entries(x, y, self.robot * world.n_envs, *self.arguments(x), self.visited, out)
        return out
