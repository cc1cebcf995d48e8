"""Obstacles the map does not have, found by the laser and burnt into the robot's planning grid.

The robot plans on its map (``plugins.waste.known_map``), but the building holds more: boxes standing in
a corridor. The reactive layer steers round what it sees, yet the value-iteration field it falls back
to still runs through the box, so on a box wide enough to matter the robot backs off, is led straight
back in and backs off again. ``DiscoveredObstacles`` keeps the robot's own copy of the map and marks
the obstacles it has met:

- ``unexplained(pose, ranges)``: the laser's end points (from the estimated pose) within ``reach`` m
  that the map does not explain: farther than ``margin`` m from every mapped wall (the margin absorbs
  the localization error and the laser noise, so a mapped wall seen from a slightly wrong pose is not
  taken for a new obstacle) and not already burnt in;
- ``burn(points)``: those cells become occupied; ``grid`` is the updated map, which the motion planner
  inflates by its clearance like any wall;
- ``with_burnt(points)`` previews the grid a burn would give; ``ignore(points)`` marks hits that must
  not be burnt because they would cut a target off (``connected``): a box closing the corridor would
  leave the target unreachable whatever the robot did, so such hits are more likely a mapped wall seen
  from a wrong pose. Ignored hits are not offered again.

When to burn and replan is the runner's decision (``plugins.runners.waste_collection``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from framework.world.grid import OCCUPIED, OccupancyGrid
from plugins.waste.known_map import GridGeometry


def laser_end_points(pose, ranges, laser) -> np.ndarray:
    """``[B, 2]`` world points (m) where the laser's beams end, seen from ``pose`` (x, y, theta)."""
    x, y, theta = (float(v) for v in pose[:3])
    ranges = np.asarray(ranges, dtype=np.float64)
    local = laser.offsets + ranges[:, None] * np.stack([np.cos(laser.angles), np.sin(laser.angles)], axis=1)
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([x + c * local[:, 0] - s * local[:, 1], y + s * local[:, 0] + c * local[:, 1]], axis=1)


class DiscoveredObstacles:
    """The robot's map plus the obstacles its laser found (module docstring)."""

    def __init__(self, grid: OccupancyGrid, mapped: GridGeometry, laser, reach: float, margin: float):
        self.values = np.array(grid.values, dtype=np.int8, copy=True)
        self.source, self.mapped, self.laser = grid, mapped, laser
        self.reach, self.margin = float(reach), float(margin)
        self.ignored = np.zeros(self.values.shape, dtype=bool)
        self.cells_burnt = 0

    @property
    def grid(self) -> OccupancyGrid:
        return dataclasses.replace(self.source, values=self.values.copy())

    def _cells(self, points) -> tuple[np.ndarray, np.ndarray]:
        row, col, on_map = self.mapped.cells(np.asarray(points, dtype=np.float64).reshape(-1, 2))
        cells = np.unique(np.stack([row[on_map], col[on_map]], axis=1), axis=0).reshape(-1, 2)
        return cells[:, 0], cells[:, 1]

    def with_burnt(self, points) -> OccupancyGrid:
        """The map as ``burn(points)`` would leave it; nothing changes."""
        values = self.values.copy()
        values[self._cells(points)] = OCCUPIED
        return dataclasses.replace(self.source, values=values)

    def found(self) -> np.ndarray:
        """``[N, 2]`` centres (m) of the cells burnt in."""
        rows, cols = np.nonzero(self.values != self.source.values)
        return np.stack(
            [
                self.source.origin[0] + (cols + 0.5) * self.source.resolution,
                self.source.origin[1] + (rows + 0.5) * self.source.resolution,
            ],
            axis=1,
        )

    def unexplained(self, pose, ranges) -> np.ndarray:
        """``[N, 2]`` end points of beams that hit something within ``reach`` that is neither on the map nor burnt yet."""
        ranges = np.asarray(ranges, dtype=np.float64)
        points = laser_end_points(pose, ranges, self.laser)
        points = points[ranges < min(self.reach, self.laser.max_range - 1e-6)]
        row, col, on_map = self.mapped.cells(points)
        new = (
            on_map
            & (self.mapped.clearance(points) > self.margin)
            & (self.values[row, col] < OCCUPIED)
            & ~self.ignored[row, col]
        )
        return points[new]

    def burn(self, points: np.ndarray) -> int:
        """Mark the cells of ``points[N, 2]`` occupied; the number of cells that were not."""
        cells = self._cells(points)
        fresh = int(np.count_nonzero(self.values[cells] < OCCUPIED))
        self.values[cells] = OCCUPIED
        self.cells_burnt += fresh
        return fresh

    def ignore(self, points: np.ndarray) -> None:
        self.ignored[self._cells(points)] = True


def connected(planner, grid: OccupancyGrid, points: np.ndarray) -> bool:
    """Whether the points ``[N, 2]`` whose cells ``planner`` may enter on ``grid`` all lie in one region it can
    drive through (8-connected, as value iteration steps); a planner without ``prepare`` is trusted."""
    prepare = getattr(planner, "prepare", None)
    if prepare is None:
        return True
    from scipy.ndimage import label

    prepared = prepare(grid)
    regions, _ = label(~prepared.blocked, structure=np.ones((3, 3), dtype=bool))
    rows, cols = prepared.geometry.cell_of(np.asarray(points, dtype=np.float64).reshape(-1, 2))
    inside = prepared.geometry.contains(rows, cols)
    found = regions[rows[inside], cols[inside]]
    return len(np.unique(found[found > 0])) <= 1
