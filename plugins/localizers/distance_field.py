"""Precomputed fields of the map, looked up by the measurement models instead of casting rays.

``DistanceField``: for every cell of a grid over the arena, the distance (m) from its centre to the
nearest wall, box or cylinder (0 inside solids). ``ContactTable``: for every cell and each of ``D`` (at
most 64) directions, whether a wall lies within a given reach along that direction (the IR bumpers'
question "would this sensor's ray touch a wall?"). The laser likelihood field (Thrun et al., Probabilistic Robotics, section 6.4) asks "how
far is this beam's end point from the nearest wall?" of the distance field. Since their likelihoods depend on that distance
alone, a model precomputes its likelihood on the grid once (``map``) and a particle's update is a table
read. A lookup is a nearest-cell read, so the numpy path here and the compiled one (``kernels.field_at``)
give identical numbers.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable, Hashable

import numpy as np

from framework.errors import ConfigError

MAX_CELLS = 20_000_000  # 160 MB of float64: a finer field is a typo in field_resolution
# Fields already computed for a world's static geometry (they depend on nothing else): the 30 filters of
# a batched experiment share one. Entries go with the geometry object.
_FIELDS: weakref.WeakKeyDictionary[object, dict] = weakref.WeakKeyDictionary()


def shared(world, key: Hashable, make: Callable[[], object]):
    """The field ``make()`` builds for ``world`` and ``key`` (its parameters), built once per world."""
    fields = _FIELDS.setdefault(world.geometry, {})
    if key not in fields:
        fields[key] = make()
    return fields[key]


def cell_centres(origin, resolution: float, w: int, h: int) -> np.ndarray:
    """``[H, W, 2]`` centres of a grid's cells (row 0 at the bottom) from its lower-left corner ``origin``."""
    cols, rows = np.meshgrid(np.arange(w), np.arange(h))
    return np.stack([origin[0] + (cols + 0.5) * resolution, origin[1] + (rows + 0.5) * resolution], axis=-1)


def grid_clearance(grid, unknown_blocked: bool) -> np.ndarray:
    """``float64[H, W]``: each cell centre's distance (m) to the nearest blocked cell of an occupancy grid
    (0 in blocked cells; beyond the map counts as blocked), by a Euclidean distance transform."""
    from scipy.ndimage import distance_transform_edt

    blocked = np.pad(grid.blocked(unknown_blocked), 1, constant_values=True)
    cells = distance_transform_edt(~blocked)[1:-1, 1:-1]  # cell centre to the nearest blocked centre
    # to the blocked cell's edge, about half a cell nearer
    return np.ascontiguousarray(np.maximum(cells - 0.5, 0.0) * grid.resolution, dtype=np.float64)


class DistanceField:
    """``values float64[H, W]`` (row 0 at the bottom, as the occupancy grids), cells of ``resolution`` m
    from ``origin`` (x0, y0); ``bounds`` = the arena's.

    An arena of drawn walls is measured exactly (``clearance`` of every cell centre). An arena read from
    an occupancy-grid map (a building: ~40000 wall segments) is measured on the map's own cells instead,
    by a Euclidean distance transform of its blocked cells (scipy), at the map's resolution: exact
    clearance would take minutes there."""

    def __init__(self, world, resolution: float):
        arena = world.arena  # ``resolution`` > 0: the localizer's schema checks its field_resolution
        if arena.grid is not None:
            self._from_grid(arena)
        else:
            self._from_walls(arena, world.geometry, resolution)
        self.bounds = arena.bounds
        self.inv_resolution = 1.0 / self.resolution

    def _from_walls(self, arena, geometry, resolution: float) -> None:
        x0, y0, x1, y1 = arena.bounds
        w, h = math.ceil((x1 - x0) / resolution), math.ceil((y1 - y0) / resolution)
        if w * h > MAX_CELLS:
            raise ConfigError(
                f"localizer.field_resolution={resolution} m gives a {w} x {h} distance field over "
                f"{arena.source}; use a coarser one (at most {MAX_CELLS} cells)"
            )
        centres = cell_centres(arena.bounds, resolution, w, h)
        distance = np.maximum(geometry.clearance(centres), 0.0)
        distance[geometry.inside_solid(centres)] = 0.0
        self.values = np.ascontiguousarray(distance, dtype=np.float64)
        self.resolution, self.origin = float(resolution), (float(x0), float(y0))

    def _from_grid(self, arena) -> None:
        grid = arena.grid
        self.values = grid_clearance(grid, arena.unknown_blocked)
        self.resolution, self.origin = float(grid.resolution), (float(grid.origin[0]), float(grid.origin[1]))

    def map(self, function) -> DistanceField:
        """A field of the same grid holding ``function(distance)`` (e.g. a likelihood) in every cell."""
        out = object.__new__(DistanceField)
        out.__dict__.update(self.__dict__)
        out.values = np.ascontiguousarray(function(self.values), dtype=np.float64)
        return out

    def at(self, x: np.ndarray, y: np.ndarray, outside: float = 0.0) -> np.ndarray:
        """Distance to the nearest wall at points ``(x, y)`` (any matching shapes); ``outside`` beyond the grid."""
        col = np.floor((np.asarray(x) - self.origin[0]) * self.inv_resolution)
        row = np.floor((np.asarray(y) - self.origin[1]) * self.inv_resolution)
        h, w = self.values.shape
        valid = (col >= 0) & (col < w) & (row >= 0) & (row < h)
        cell = np.where(valid, row * w + col, 0).astype(np.int64)  # a gather on clipped cells, then the mask
        return np.where(valid, self.values.ravel()[cell], outside)

    def kernel_args(self) -> tuple:
        """``(values, x0, y0, inv_resolution)`` for the compiled lookups."""
        return self.values, self.origin[0], self.origin[1], self.inv_resolution


class ContactTable:
    """``bits uint64[H, W]``: bit ``d`` of a cell is set where a wall lies within ``reach`` (m) of the cell's
    centre along one of the rays of a cone (``fan``: the rays' angles, rad, around its axis) whose axis
    points at ``2 pi d / D``, for ``D`` <= 64 directions; the grid is the distance field's. A lookup takes
    the nearest cell and direction. (One word per cell rather than a bool per cell and direction: 8 times
    smaller, and the bumpers' eight lookups per particle a few per cent faster.)"""

    MAX_DIRECTIONS = 64  # the bits of a word

    def __init__(self, world, field: DistanceField, reach: float, directions: int, fan: np.ndarray):
        h, w = field.values.shape
        centres = cell_centres(field.origin, field.resolution, w, h)
        self.bits = np.zeros((h, w), dtype=np.uint64)
        for d in range(directions):
            contact = field.values <= 0.0
            for offset in np.asarray(fan, dtype=np.float64).reshape(-1):
                angle = 2 * np.pi * d / directions + offset
                targets = centres + reach * np.array([np.cos(angle), np.sin(angle)])
                contact |= world.geometry.blocked(centres, targets)
            self.bits |= contact.astype(np.uint64) << np.uint64(d)
        self.field, self.directions = field, int(directions)

    def at(self, x: np.ndarray, y: np.ndarray, angle: np.ndarray) -> np.ndarray:
        """Whether a wall is within reach of points ``(x, y)`` along ``angle`` (rad); true beyond the grid."""
        col = np.floor((x - self.field.origin[0]) * self.field.inv_resolution)
        row = np.floor((y - self.field.origin[1]) * self.field.inv_resolution)
        h, w = self.bits.shape
        valid = (col >= 0) & (col < w) & (row >= 0) & (row < h)
        turns = angle * (self.directions / (2 * np.pi)) + 0.5 + 2 * self.directions  # as kernels._bumpers
        direction = (np.floor(turns).astype(np.int64) % self.directions).astype(np.uint64)
        cell = np.where(valid, row * w + col, 0).astype(np.int64)
        return np.where(valid, (self.bits.ravel()[cell] >> direction) & np.uint64(1) != 0, True)

    def kernel_args(self) -> tuple:
        """``(bits, directions, x0, y0, inv_resolution)`` for the compiled lookup."""
        return self.bits, self.directions, self.field.origin[0], self.field.origin[1], self.field.inv_resolution
