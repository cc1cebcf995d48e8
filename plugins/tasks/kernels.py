"""Compiled per-step kernels of the tasks (``plugins.tasks.base``): the thesis 1.4.1 step score and the
zone bookkeeping on a ``BatchedWorld``, in the numpy versions' order of operations. The fused loop
(``plugins.tasks.fused``) inlines the same kernels; this module imports neither, so that neither the
tasks nor the fused loop import each other in a circle."""

from __future__ import annotations

import numpy as np
from numba import njit

from plugins.worlds.batched import BatchedWorld


def step_scores(left: np.ndarray, right: np.ndarray, proximity: np.ndarray) -> np.ndarray:
    """``plugins.tasks.base.step_score`` of 1-D float arrays of one length, in its order of operations."""
    out = np.empty(left.shape[0])
    _step_scores(left, right, proximity, out)
    return out


@njit(cache=True, error_model="numpy")
def _step_scores(left, right, proximity, out):
    # an output argument rather than a returned array: boxing a new array costs more than this loop
    for i in range(left.shape[0]):
        out[i] = _step_score(left[i], right[i], proximity[i])


@njit(cache=True, error_model="numpy", inline="always")
def _step_score(left, right, proximity):
    v = (abs(left) + abs(right)) / 2.0
    dv = abs((left / 2 + 0.5) - (right / 2 + 0.5))
    return v * (1.0 - np.sqrt(dv)) * (1.0 - np.float64(proximity))


@njit(cache=True, error_model="numpy")
def _zone_entries(x, y, first, centres, is_rect, rects, radii2, visited, out):
    """``ZoneVisits.update`` on a BatchedWorld: robot ``first + b`` of the world's float32 positions
    against each zone as ``ArenaWorld._inside`` tests it (a disc in float64, a rectangle in float32),
    ``visited`` updated in place; ``out[b]``: the number of zones entered for the first time."""
    B, Z = visited.shape
    for b in range(B):
        px, py = x[first + b], y[first + b]
        entered = 0
        for z in range(Z):
            if is_rect[z]:
                inside = (px >= rects[z, 0]) & (px <= rects[z, 2]) & (py >= rects[z, 1]) & (py <= rects[z, 3])
            else:
                dx = np.float64(px) - centres[b, z, 0]
                dy = np.float64(py) - centres[b, z, 1]
                inside = dx * dx + dy * dy <= radii2[z]
            if inside and not visited[b, z]:
                entered += 1
                visited[b, z] = True
        out[b] = entered


class ZoneTest:
    """The compiled ``ZoneVisits.update(world)`` for robot ``robot`` of a BatchedWorld, as a function of
    ``visited``; ``zone_entries`` makes it."""

    def __init__(self, world: BatchedWorld, robot: int):
        zones = world.arena.zones
        self.world, self.first = world, robot * world.n_envs
        self.is_rect = np.array([zone.rect is not None for zone in zones], dtype=np.bool_)
        self.rects = np.array(
            [zone.rect if zone.rect is not None else (0, 0, 0, 0) for zone in zones], dtype=np.float32
        ).reshape(-1, 4)
        self.radii2 = np.array([zone.radius**2 for zone in zones], dtype=np.float64)

    def arguments(self, visited: np.ndarray) -> tuple:
        """``_zone_entries``' arguments after the positions and before its output, for the world's zones
        as they are now."""
        return self.first, self.world.zone_centres, self.is_rect, self.rects, self.radii2, visited

    def __call__(self, visited: np.ndarray) -> np.ndarray:
        out = np.empty(len(visited))
        _zone_entries(self.world._x, self.world._y, *self.arguments(visited), out)
        return out


def zone_entries(world, robot: int) -> ZoneTest | None:
    """The compiled ``ZoneVisits.update`` (a ``ZoneTest``) for robot ``robot`` of a BatchedWorld; None for
    any other world (which goes through ``world.in_zones``)."""
    if type(world) is not BatchedWorld or not 0 <= robot < world.n_robots:
        return None
    return ZoneTest(world, robot)
