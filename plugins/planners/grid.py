"""The grid a motion planner plans on: blocked cells, occupancy probabilities and the cells' geometry.

A planner does not plan on the world's walls but on cells. ``planning_grid`` turns an occupancy grid (a
map_server map, or a map being built) or an arena (rasterised when it has no map of its own) into

- ``blocked bool[H, W]``: cells the robot's centre may not enter: occupied at or above the occupancy
  threshold, unknown where unknown counts as blocked, and every cell within ``clearance`` of those;
- ``p_occupied float64[H, W]``: each cell's probability of being occupied (free 0, occupied 1, a
  ``mode: scale`` value v/100; an unknown cell that is not blocked 0.5, as likely occupied as not);
- ``GridGeometry``: where the cells are (row 0 at the bottom, as in ``framework.world.grid``).

The clearance is the thesis' map post-processing that "increased the side-clearance to obstacles" (Fig. 2.9):
``inflate`` grows the blocked cells by a radius with a Euclidean distance transform, so that a path of cell
centres keeps the robot's body off the walls. Outside the grid counts as blocked, as the world's
``OccupancyGrid.wall_segments`` has it, so a map's edge is inflated too.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from framework.errors import UserError
from framework.world.arena import Arena
from framework.world.geometry import StaticGeometry
from framework.world.grid import OCCUPIED, OccupancyGrid, rasterize

#: Probability of occupancy of an unknown cell that is not blocked: nothing is known either way.
UNKNOWN_P_OCCUPIED = 0.5


@dataclass(frozen=True)
class GridGeometry:
    """Cells of ``resolution`` m; cell ``(row, col)`` spans ``origin + (col, row) * resolution`` (row 0 at the bottom)."""

    shape: tuple[int, int]
    resolution: float
    origin: tuple[float, float]

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        h, w = self.shape
        x0, y0 = self.origin
        return (x0, y0, x0 + w * self.resolution, y0 + h * self.resolution)

    def cell_of(self, xy) -> tuple[np.ndarray, np.ndarray]:
        """``(row, col)`` integer indices of points ``xy[..., 2]`` (m); may fall outside the grid."""
        xy = np.asarray(xy, dtype=np.float64)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return row, col

    def contains(self, row, col) -> np.ndarray:
        return (0 <= row) & (row < self.shape[0]) & (0 <= col) & (col < self.shape[1])

    def centre(self, row, col) -> np.ndarray:
        """Centres ``[..., 2]`` (m) of the cells ``(row, col)``."""
        row, col = np.asarray(row, dtype=np.float64), np.asarray(col, dtype=np.float64)
        return np.stack(
            [self.origin[0] + (col + 0.5) * self.resolution, self.origin[1] + (row + 0.5) * self.resolution], axis=-1
        )


def inflate(blocked: np.ndarray, radius_m: float, resolution: float) -> np.ndarray:
    """``bool[H, W]``: ``blocked`` plus every cell whose centre lies within ``radius_m`` of a blocked cell's centre."""
    blocked = np.asarray(blocked, dtype=bool)
    if radius_m < 0 or not math.isfinite(radius_m):
        raise UserError(f"an inflation radius must be a finite number of metres >= 0, got {radius_m!r}")
    if radius_m == 0 or not blocked.any():  # nothing to grow from (the transform needs a blocked cell)
        return blocked.copy()
    from scipy.ndimage import distance_transform_edt  # scipy.ndimage takes ~0.3 s: not at every start

    cells = distance_transform_edt(~blocked)  # centre to centre, in cells
    # the tolerance keeps a cell at exactly the radius (0.3 m at 0.1 m: 0.3 / 0.1 < 3 in float64) inside it
    return cells <= radius_m / resolution + 1e-9


def _occupancy(grid: OccupancyGrid, occupied_threshold: float, unknown_blocked: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(blocked, p_occupied)`` of a grid's own cells, before any inflation."""
    values = np.asarray(grid.values)
    unknown = values < 0
    p_occupied = np.where(unknown, UNKNOWN_P_OCCUPIED, np.clip(values, 0, 100) / 100.0)
    blocked = np.where(unknown, unknown_blocked, p_occupied >= occupied_threshold)
    return blocked, p_occupied


def _burn_in(grid: OccupancyGrid, drawn: Arena) -> OccupancyGrid:
    """``grid`` with the cells of ``drawn``'s walls and the cells whose centres lie inside its boxes and
    cylinders occupied (rasterize marks the cells walls pass through, not a box's inside)."""
    h, w = grid.shape
    # rasterize spans the same bounds; rounding in its ceil can add a cell, never remove one
    walls = rasterize(drawn, grid.resolution).values[:h, :w]
    rows, cols = np.mgrid[0:h, 0:w]
    centres = np.stack(
        [grid.origin[0] + (cols + 0.5) * grid.resolution, grid.origin[1] + (rows + 0.5) * grid.resolution], axis=-1
    )
    inside = StaticGeometry(drawn).inside_solid(centres)
    return dataclasses.replace(grid, values=np.where(inside, OCCUPIED, np.maximum(grid.values, walls)).astype(np.int8))


def _arena_grid(arena: Arena, resolution: float) -> OccupancyGrid:
    """The arena's map with its drawn walls, boxes and cylinders burnt in, or the arena rasterised at ``resolution``."""
    if arena.grid is None:
        return _burn_in(rasterize(arena, resolution), arena)
    n_drawn = arena.n_explicit_segments or 0
    if n_drawn == 0 and len(arena.circles) == 0:
        return arena.grid
    return _burn_in(arena.grid, dataclasses.replace(arena, segments=arena.segments[:n_drawn], grid=None))


def planning_grid(
    source: OccupancyGrid | Arena,
    *,
    resolution: float,
    clearance: float,
    occupied_threshold: float,
    unknown_blocked: bool,
) -> tuple[np.ndarray, np.ndarray, GridGeometry]:
    """``(blocked bool[H, W], p_occupied float64[H, W], geometry)`` of ``source`` (module docstring).

    ``source`` is an ``OccupancyGrid`` or an ``Arena``: an arena's own map (``arena.grid``) keeps its cells,
    an arena without one is rasterised at ``resolution`` m. ``clearance`` (m) inflates the blocked cells.
    """
    if isinstance(source, Arena):
        source = _arena_grid(source, resolution)
    if not isinstance(source, OccupancyGrid):
        raise UserError(f"a planner plans on an OccupancyGrid or an Arena, got {type(source).__name__}")
    if not 0.0 < occupied_threshold <= 1.0:
        raise UserError(f"occupied_threshold must be a probability in (0, 1], got {occupied_threshold!r}")
    blocked, p_occupied = _occupancy(source, occupied_threshold, unknown_blocked)
    # outside the grid is blocked: pad with a blocked ring, inflate, drop the ring
    inflated = inflate(np.pad(blocked, 1, constant_values=True), clearance, source.resolution)[1:-1, 1:-1]
    geometry = GridGeometry(
        tuple(blocked.shape), float(source.resolution), (float(source.origin[0]), float(source.origin[1]))
    )
    return inflated, p_occupied, geometry
