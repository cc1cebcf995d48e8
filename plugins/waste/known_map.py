"""What the robot knows of its building: the map file, without the obstacles drawn over it.

A world's arena is the map (``arena.grid``) plus whatever the experiment draws over it (``walls``,
``boxes``, ``circles``): the simulated laser sees those and the robot collides with them, but they are
not on the robot's map. The motion planner plans on the map alone (``arena.grid``; planning on the arena
would burn the boxes in, ``plugins.planners.grid``) and the localizer weighs scans against the map alone,
through ``MapWorld``: the three attributes a localizer reads of a world (``arena``, ``geometry``,
``robot_radius``) for the map's arena.

``GridGeometry`` answers distance queries on the map (the runner's "touches a mapped wall", the
re-localization places) from the same distance transform of the blocked cells as the localizer's
``DistanceField`` (``distance_field.grid_clearance``, exact to a cell), not from the segment geometry's
distance to every wall segment, which on the 1165 x 945 Willow map takes minutes.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from framework.errors import ConfigError
from framework.world.arena import Arena
from framework.world.grid import OccupancyGrid
from plugins.localizers.distance_field import grid_clearance


def map_of(arena: Arena, where: str) -> OccupancyGrid:
    """The arena's map file; a ``ConfigError`` naming ``where`` when the arena has none."""
    if arena.grid is None:
        raise ConfigError(
            f"{where}: the robot plans and localizes on a map: give the world a map_server map "
            f"(world.arena.map=FILE.yaml); '{arena.name}' has only drawn walls"
        )
    return arena.grid


class GridGeometry:
    """``clearance`` and ``inside_solid`` of an occupancy grid's cells; beyond the map is a wall."""

    def __init__(self, grid: OccupancyGrid, unknown_blocked: bool):
        self.distance = grid_clearance(grid, unknown_blocked)  # [H, W] m, 0 in blocked cells
        self.origin, self.resolution = np.asarray(grid.origin[:2], dtype=np.float64), float(grid.resolution)

    def cells(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(row, col, on_map)`` of points ``[..., 2]``, the cells clipped to the grid."""
        points = np.asarray(points, dtype=np.float64)
        h, w = self.distance.shape
        col = np.floor((points[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((points[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        on_map = (col >= 0) & (col < w) & (row >= 0) & (row < h)
        return np.clip(row, 0, h - 1), np.clip(col, 0, w - 1), on_map

    def clearance(self, points: np.ndarray) -> np.ndarray:
        row, col, on_map = self.cells(points)
        return np.where(on_map, self.distance[row, col], 0.0)

    def inside_solid(self, points: np.ndarray) -> np.ndarray:
        return self.clearance(points) <= 0.0


@dataclass(frozen=True)
class MapWorld:
    """The map-only view of a world that a localizer is built with (module docstring)."""

    arena: Arena
    geometry: GridGeometry
    robot_radius: float


def map_world(world, where: str) -> MapWorld:
    """The map-only view of ``world``'s arena (its map file, without the obstacles drawn over it)."""
    return map_view(world.arena, float(world.robot_radius), where)


def map_view(arena: Arena, robot_radius: float, where: str) -> MapWorld:
    """The map-only view of ``arena`` (a world's, or a map the robot built, loaded as an arena)."""
    grid = map_of(arena, where)
    mapped = dataclasses.replace(
        arena,
        segments=arena.segments[arena.n_explicit_segments or 0 :],
        boxes=np.zeros((0, 4)),
        circles=np.zeros((0, 3)),
        n_explicit_segments=0,
    )
    return MapWorld(mapped, GridGeometry(grid, arena.unknown_blocked), float(robot_radius))
