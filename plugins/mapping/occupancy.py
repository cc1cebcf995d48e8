"""Occupancy-grid mapping with known poses (thesis section 2.2): ``P(c_xy | o_1..o_t)`` as log-odds.

The thesis maps with the robot guided through the arena and its poses known ("we do not consider
SLAM"), so every reading is integrated at the robot's true pose. Each cell holds the log-odds
``l = log(p / (1 - p))`` of being occupied, starting at 0 (p = 0.5, unknown). A beam (see
``plugins.mapping.inverse_models``) adds ``logit(p_miss)`` (< 0) to every cell it crosses before the
measured range and ``logit(p_hit)`` (> 0) to the cell at the range: the binary Bayes filter of
occupancy grid mapping (Thrun, Burgard and Fox, *Probabilistic Robotics*, 2005, ch. 9, the thesis'
reference [109]). ``l`` is clamped to ``+-limit`` so that a cell stays revisable.

Cells along a beam: the cells of points sampled every half cell from the sensor, each cell counted once
per beam (a straight line leaves a convex cell for good, so repeats are consecutive); a corner the line
only grazes may be skipped. One ``integrate`` call is one batch of beams (e.g. a scan of every episode):
its hit and miss counts per cell are summed first, then each touched cell is updated once and clamped,
so the order of the beams within a call does not matter and the compiled kernel (``fused``) gives
exactly the numbers of the plain numpy path.

``OccupancyMapper`` (component kind ``mapper``, name ``occupancy``) is what a runner configures: the
grid's resolution and the model's probabilities; ``start(bounds, sensor)`` then fixes the frame and
the inverse model. ``agreement`` compares a built grid with the true one; ``with_clearance`` is the
side-clearance post-processing of Fig. 2.9 (left).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numba import njit

from framework.errors import ConfigError
from framework.schema import bounded
from framework.world.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid, rasterize
from plugins.mapping.inverse_models import Beams, beam_model


def logit(p: float) -> float:
    return math.log(p / (1.0 - p))


@njit(cache=True)
def _integrate(
    logodds,
    observed,
    ox,
    oy,
    dx,
    dy,
    free_to,
    hit,
    hit_range,
    x0,
    y0,
    res,
    step,
    l_hit,
    l_miss,
    limit,
    hits,
    misses,
    touched,
):
    """The compiled ``LogOddsGrid.integrate``: counts per cell into ``hits``/``misses`` (flat, zero on
    entry and on return), the touched cells listed in ``touched``; returns how many cells changed."""
    H, W = logodds.shape
    n = 0
    for b in range(ox.shape[0]):
        hit_cell = -1
        if hit[b]:
            hc = int(np.floor((ox[b] + hit_range[b] * dx[b] - x0) / res))
            hr = int(np.floor((oy[b] + hit_range[b] * dy[b] - y0) / res))
            if 0 <= hr < H and 0 <= hc < W:
                hit_cell = hr * W + hc
        prev = -1
        j = 0
        while j * step < free_to[b]:
            t = j * step
            j += 1
            c = int(np.floor((ox[b] + t * dx[b] - x0) / res))
            r = int(np.floor((oy[b] + t * dy[b] - y0) / res))
            if r < 0 or r >= H or c < 0 or c >= W:
                prev = -1
                continue
            cell = r * W + c
            if cell != prev and cell != hit_cell:
                if hits[cell] == 0 and misses[cell] == 0:
                    touched[n] = cell
                    n += 1
                misses[cell] += 1
            prev = cell
        if hit_cell >= 0:
            if hits[hit_cell] == 0 and misses[hit_cell] == 0:
                touched[n] = hit_cell
                n += 1
            hits[hit_cell] += 1
    for k in range(n):
        cell = touched[k]
        r = cell // W
        c = cell % W
        value = logodds[r, c] + hits[cell] * l_hit + misses[cell] * l_miss
        logodds[r, c] = min(max(value, -limit), limit)
        observed[r, c] += hits[cell] + misses[cell]
        hits[cell] = 0
        misses[cell] = 0
    return n


class LogOddsGrid:
    """Log-odds occupancy ``logodds float64[H, W]`` and how often each cell was seen ``observed int64[H, W]``,
    on the frame of ``OccupancyGrid`` (row 0 at the bottom, cell ``(row, col)`` spans ``origin + (col, row) * res``)."""

    def __init__(
        self,
        shape: tuple[int, int],
        resolution: float,
        origin: tuple[float, float],
        p_hit: float,
        p_miss: float,
        limit: float,
        fused: bool,
    ):
        self.logodds = np.zeros(shape, dtype=np.float64)
        self.observed = np.zeros(shape, dtype=np.int64)
        self.resolution, self.origin = float(resolution), (float(origin[0]), float(origin[1]))
        self.l_hit, self.l_miss, self.limit = logit(p_hit), logit(p_miss), float(limit)
        self.step = self.resolution / 2
        self.fused = bool(fused)
        if self.fused:  # the kernel's scratch: per-cell counts, zero between calls
            size = shape[0] * shape[1]
            self._hits, self._misses = np.zeros(size, np.int64), np.zeros(size, np.int64)
            self._touched = np.zeros(size, np.int64)

    @property
    def shape(self) -> tuple[int, int]:
        return self.logodds.shape

    def integrate(self, beams: Beams) -> None:
        """Add one batch of beams (module docstring)."""
        if self.fused:
            _integrate(
                self.logodds,
                self.observed,
                beams.ox,
                beams.oy,
                beams.dx,
                beams.dy,
                beams.free_to,
                beams.hit,
                beams.hit_range,
                self.origin[0],
                self.origin[1],
                self.resolution,
                self.step,
                self.l_hit,
                self.l_miss,
                self.limit,
                self._hits,
                self._misses,
                self._touched,
            )
        else:
            self._integrate_numpy(beams)

    def _cells(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Flat cell index of points (m), -1 outside the grid."""
        H, W = self.shape
        c = np.floor((x - self.origin[0]) / self.resolution).astype(np.int64)
        r = np.floor((y - self.origin[1]) / self.resolution).astype(np.int64)
        return np.where((r >= 0) & (r < H) & (c >= 0) & (c < W), r * W + c, -1)

    def _integrate_numpy(self, beams: Beams) -> None:
        hit_cell = np.where(
            beams.hit, self._cells(beams.ox + beams.hit_range * beams.dx, beams.oy + beams.hit_range * beams.dy), -1
        )
        n_samples = int(np.ceil(beams.free_to.max() / self.step)) + 1 if len(beams.free_to) else 0
        t = np.arange(n_samples) * self.step  # [J]
        cell = self._cells(beams.ox[:, None] + t * beams.dx[:, None], beams.oy[:, None] + t * beams.dy[:, None])
        prev = np.concatenate([np.full((len(cell), 1), -1), cell[:, :-1]], axis=1)
        free = (t < beams.free_to[:, None]) & (cell >= 0) & (cell != prev) & (cell != hit_cell[:, None])
        miss_cells, n_miss = np.unique(cell[free], return_counts=True)
        hit_cells, n_hit = np.unique(hit_cell[hit_cell >= 0], return_counts=True)
        cells = np.union1d(miss_cells, hit_cells)
        hits = np.zeros(len(cells), np.int64)
        misses = np.zeros(len(cells), np.int64)
        hits[np.searchsorted(cells, hit_cells)] = n_hit
        misses[np.searchsorted(cells, miss_cells)] = n_miss
        flat_l, flat_seen = self.logodds.reshape(-1), self.observed.reshape(-1)
        value = flat_l[cells] + hits * self.l_hit + misses * self.l_miss
        flat_l[cells] = np.minimum(np.maximum(value, -self.limit), self.limit)
        flat_seen[cells] += hits + misses

    def probabilities(self) -> np.ndarray:
        """``P(occupied)`` of every cell (0.5 where never seen)."""
        return 1.0 / (1.0 + np.exp(-self.logodds))

    def occupancy_grid(self, source: str = "built map") -> OccupancyGrid:
        """The map in ``OccupancyGrid`` values: ``round(100 p)`` where seen, -1 (unknown) elsewhere.
        Written with ``write_map``, p >= 0.65 is occupied and p <= 0.19 free, the rest unknown."""
        values = np.rint(100.0 * self.probabilities()).astype(np.int8)
        values[self.observed == 0] = UNKNOWN
        return OccupancyGrid(values, self.resolution, (*self.origin, 0.0), source=source)


@dataclass
class OccupancyMapperConfig:
    resolution: float = bounded(0.05, gt=0)  # m per cell (the Willow map's 5 cm; the E-puck arena: 1 cm)
    p_hit: float = bounded(0.7, gt=0.5, lt=1)  # P(occupied | the beam ended in the cell) (ours, a common choice)
    p_miss: float = bounded(0.4, gt=0, lt=0.5)  # P(occupied | the beam crossed the cell)
    limit: float = bounded(5.0, gt=0)  # |log-odds| clamp: p stays within [0.007, 0.993]
    useful_range: Optional[float] = bounded(None, gt=0)  # m; None: the sensor's maximum range (module inverse_models)
    margin: int = bounded(2, ge=0)  # cells of grid beyond the arena's bounds (a wall on the boundary
    # is measured a hair outside it)
    fused: bool = True  # the compiled kernel; false: the plain numpy path (same numbers)


class Mapper(ABC):
    """Builds a map from one range sensor's readings at known poses (thesis 2.2; runner ``build_map``)."""

    @abstractmethod
    def start(self, bounds: tuple[float, float, float, float], sensor) -> None:
        """A fresh, unknown map over ``bounds`` (m: x0, y0, x1, y1) for ``sensor``'s readings."""

    @abstractmethod
    def update(self, poses: np.ndarray, reading: np.ndarray) -> None:
        """Integrate ``reading [B, R, C]`` of every episode, taken at the true ``poses [B, R, 3]``."""

    @abstractmethod
    def occupancy_grid(self) -> OccupancyGrid:
        """The map so far."""


class OccupancyMapper(Mapper):
    """Log-odds occupancy mapping of one range sensor's readings at known poses (module docstring)."""

    def __init__(self, config: OccupancyMapperConfig):
        c = config
        self.resolution, self.p_hit, self.p_miss, self.limit = (
            float(c.resolution),
            float(c.p_hit),
            float(c.p_miss),
            float(c.limit),
        )
        self.useful_range, self.margin, self.fused = c.useful_range, int(c.margin), bool(c.fused)
        self.grid: LogOddsGrid | None = None
        self.model = None

    def start(self, bounds: tuple[float, float, float, float], sensor) -> None:
        """A fresh, unknown grid over ``bounds`` (plus ``margin`` cells) for ``sensor``'s readings."""
        self.model = beam_model(sensor, self.useful_range)
        x0, y0, x1, y1 = bounds
        pad = self.margin * self.resolution
        shape = (
            math.ceil((y1 - y0) / self.resolution) + 2 * self.margin,
            math.ceil((x1 - x0) / self.resolution) + 2 * self.margin,
        )
        self.grid = LogOddsGrid(
            shape, self.resolution, (x0 - pad, y0 - pad), self.p_hit, self.p_miss, self.limit, self.fused
        )

    def update(self, poses: np.ndarray, reading: np.ndarray) -> None:
        """Integrate ``reading [B, R, C]`` of every episode, taken at the true ``poses [B, R, 3]``."""
        self.grid.integrate(self.model.beams(poses, reading))

    def occupancy_grid(self) -> OccupancyGrid:
        return self.grid.occupancy_grid()


# --------------------------------------------------------------------------------- post-processing
def with_clearance(grid: OccupancyGrid, radius_m: float) -> OccupancyGrid:
    """Fig. 2.9 (left): every known cell within ``radius_m`` of an occupied one becomes occupied, so
    a planner on the map keeps that much side clearance to the obstacles; unknown cells stay unknown."""
    from plugins.planners.grid import inflate

    occupied = grid.values >= 50
    values = grid.values.copy()
    values[inflate(occupied, radius_m, grid.resolution) & (values >= 0)] = OCCUPIED
    return OccupancyGrid(values, grid.resolution, grid.origin, source=f"{grid.source} (clearance {radius_m:g} m)")


def true_grid(arena, resolution: float) -> OccupancyGrid | None:
    """The arena's true occupied cells at ``resolution``: its walls rasterised (``rasterize``), or for an
    arena that is a map of the same resolution, the map's surfaces, the blocked cells next to an open one
    (rasterising a map's tens of thousands of wall segments cell by cell takes minutes). None for a map
    of another resolution."""
    if arena.grid is None:
        return rasterize(arena, resolution)
    grid = arena.grid
    if not math.isclose(grid.resolution, resolution):
        return None
    blocked = grid.blocked(arena.unknown_blocked)
    open_cells = np.pad(~blocked, 1)
    H, W = blocked.shape
    next_to_open = np.any(
        [open_cells[1 + dr : 1 + dr + H, 1 + dc : 1 + dc + W] for dr, dc in ((-1, 0), (1, 0), (0, -1), (0, 1))], axis=0
    )
    values = np.where(blocked & next_to_open, OCCUPIED, FREE).astype(np.int8)
    return OccupancyGrid(values, grid.resolution, grid.origin, source=f"{grid.source} (surfaces)")


def _within_one_cell(mask: np.ndarray) -> np.ndarray:
    """``mask`` grown by one cell in all eight directions."""
    padded = np.pad(mask, 1)
    H, W = mask.shape
    return np.any([padded[1 + dr : 1 + dr + H, 1 + dc : 1 + dc + W] for dr in (-1, 0, 1) for dc in (-1, 0, 1)], axis=0)


def agreement(built: OccupancyGrid, truth: OccupancyGrid) -> dict[str, float]:
    """How a built map matches the true one on the same cells (``truth``'s frame must sit inside
    ``built``'s at a whole number of cells): precision = built-occupied cells within one cell of a truly
    occupied one, recall = truly occupied cells within one cell of a built-occupied one, and the share of
    built-free cells that are truly free."""
    if not math.isclose(built.resolution, truth.resolution):
        raise ConfigError(f"agreement: maps of different resolutions ({built.resolution}, {truth.resolution})")
    off_c = round((truth.origin[0] - built.origin[0]) / built.resolution)
    off_r = round((truth.origin[1] - built.origin[1]) / built.resolution)
    H, W = truth.shape
    if off_r < 0 or off_c < 0 or off_r + H > built.shape[0] or off_c + W > built.shape[1]:
        raise ConfigError("agreement: the true map does not lie within the built one")
    true_occupied = np.zeros(built.shape, dtype=bool)
    true_occupied[off_r : off_r + H, off_c : off_c + W] = truth.values >= 50
    occupied = built.values >= 65  # what write_map saves as occupied
    free = (built.values >= 0) & (built.values <= 19)
    n_occ, n_true, n_free = int(occupied.sum()), int(true_occupied.sum()), int(free.sum())
    return {
        "cells_known": int((occupied | free).sum()),
        "cells_occupied": n_occ,
        "cells_free": n_free,
        "cells_truly_occupied": n_true,
        "precision_1cell": float((occupied & _within_one_cell(true_occupied)).sum() / max(n_occ, 1)),
        "recall_1cell": float((true_occupied & _within_one_cell(occupied)).sum() / max(n_true, 1)),
        "free_correct": float((free & ~true_occupied).sum() / max(n_free, 1)),
    }
