"""An arena's static geometry packed for the kernels, with the queries both engines share."""

from __future__ import annotations

import numpy as np

from framework.world import kernels
from framework.world.arena import Arena


class StaticGeometry:
    """Walls as ``a + u e`` (u in [0, 1]) and cylinders, as contiguous float32 coordinate arrays."""

    def __init__(self, arena: Arena):
        self.arena = arena
        seg = np.asarray(arena.segments, dtype=np.float64).reshape(-1, 4)
        f32 = lambda v: np.ascontiguousarray(v, dtype=np.float32)  # noqa: E731
        self.ax, self.ay = f32(seg[:, 0]), f32(seg[:, 1])
        self.ex, self.ey = f32(seg[:, 2] - seg[:, 0]), f32(seg[:, 3] - seg[:, 1])
        self.sinv = f32(1.0 / np.maximum((seg[:, 2] - seg[:, 0]) ** 2 + (seg[:, 3] - seg[:, 1]) ** 2, 1e-18))
        circ = np.asarray(arena.circles, dtype=np.float64).reshape(-1, 3)
        self.cx, self.cy, self.cr = f32(circ[:, 0]), f32(circ[:, 1]), f32(circ[:, 2])
        # Rays: a map's walls are traversed on its grid; only the drawn walls are tested as segments.
        grid = arena.grid
        n = len(seg) if grid is None or arena.n_explicit_segments is None else arena.n_explicit_segments
        self.ray_walls = (self.ax[:n].copy(), self.ay[:n].copy(), self.ex[:n].copy(), self.ey[:n].copy())
        if grid is not None:
            self.grid = np.ascontiguousarray(grid.blocked(arena.unknown_blocked), dtype=np.uint8)
            self.grid_origin = (np.float32(grid.origin[0]), np.float32(grid.origin[1]))
            self.grid_res = np.float32(grid.resolution)
        else:
            self.grid = np.zeros((1, 1), np.uint8)
            self.grid_origin = (np.float32(0), np.float32(0))
            self.grid_res = np.float32(1)
        self.use_grid = grid is not None

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) from each point ``[..., 2]`` to the nearest wall or cylinder surface, shape ``[...]``.

        Negative inside a cylinder. Computed in float64.
        """
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out = kernels.clearance(
            np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]),
            *(a.astype(np.float64) for a in (self.ax, self.ay, self.ex, self.ey, self.sinv, self.cx, self.cy, self.cr)),
        )
        return out.reshape(np.shape(points)[:-1])

    def blocked(self, origins: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """Whether the line from each origin ``[..., 2]`` to its target ``[..., 2]`` crosses a wall or
        cylinder; shape ``[...]``. Origins and targets broadcast against each other."""
        o, t = np.broadcast_arrays(np.asarray(origins, np.float64), np.asarray(targets, np.float64))
        shape = o.shape[:-1]
        o, t = o.reshape(-1, 2), t.reshape(-1, 2)
        out = kernels.blocked(
            np.ascontiguousarray(o[:, 0]), np.ascontiguousarray(o[:, 1]),
            np.ascontiguousarray(t[:, 0]), np.ascontiguousarray(t[:, 1]),
            *(a.astype(np.float64) for a in (self.ax, self.ay, self.ex, self.ey, self.cx, self.cy, self.cr)),
        )
        return out.reshape(shape)

    def inside_solid(self, points: np.ndarray) -> np.ndarray:
        """Whether points ``[..., 2]`` lie inside a box, a cylinder or a blocked map cell (not free space)."""
        pts = np.asarray(points, dtype=np.float64)
        out = np.zeros(pts.shape[:-1], dtype=bool)
        for x, y, w, h in self.arena.boxes:
            out |= (pts[..., 0] > x) & (pts[..., 0] < x + w) & (pts[..., 1] > y) & (pts[..., 1] < y + h)
        for x, y, r in self.arena.circles:
            out |= np.hypot(pts[..., 0] - x, pts[..., 1] - y) < r
        grid = self.arena.grid
        if grid is not None:
            row, col = grid.cell_of(pts)
            h, w = grid.shape
            valid = (row >= 0) & (row < h) & (col >= 0) & (col < w)
            free = np.zeros(pts.shape[:-1], dtype=bool)
            free[valid] = ~grid.blocked(self.arena.unknown_blocked)[row[valid], col[valid]]
            out |= ~free
        return out
