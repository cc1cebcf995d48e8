"""An arena's static geometry packed as flat arrays, with the static queries every engine needs.

``StaticGeometry`` is the contract and a plain numpy implementation (no compiler needed, chunked so that
memory stays bounded on maps with many walls): ``clearance`` (distance to the nearest wall or cylinder),
``blocked`` (line of sight) and ``inside_solid``. An engine may substitute a faster implementation of the
same queries through ``ArenaWorld.geometry_class`` (the built-in engines use numba kernels:
``plugins.worlds.geometry.CompiledGeometry``); both must agree to rounding.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # only the annotation: arena.py -> grid.py -> geometry.py must not lead back to arena.py
    from framework.world.arena import Arena

_CHUNK = 1 << 20  # point x segment pairs per numpy block


class StaticGeometry:
    """Walls as ``a + u e`` (u in [0, 1]) and cylinders, as contiguous float32 coordinate arrays.

    ``ax, ay, ex, ey, sinv`` (segments: start, direction, 1 / squared length) and ``cx, cy, cr``
    (cylinders) are float32 for engines' kernels; the queries here compute in float64 from the same
    values. ``ray_walls`` are the drawn walls only (a map's walls are its ``grid``, ``uint8[H, W]``
    blocked cells with ``grid_origin`` and ``grid_res``; ``use_grid`` tells whether there is one).
    """

    def __init__(self, arena: Arena):
        self.arena = arena
        seg = np.asarray(arena.segments, dtype=np.float64).reshape(-1, 4)
        f32 = lambda v: np.ascontiguousarray(v, dtype=np.float32)  # noqa: E731
        self.ax, self.ay = f32(seg[:, 0]), f32(seg[:, 1])
        self.ex, self.ey = f32(seg[:, 2] - seg[:, 0]), f32(seg[:, 3] - seg[:, 1])
        self.sinv = f32(1.0 / np.maximum((seg[:, 2] - seg[:, 0]) ** 2 + (seg[:, 3] - seg[:, 1]) ** 2, 1e-18))
        circ = np.asarray(arena.circles, dtype=np.float64).reshape(-1, 3)
        self.cx, self.cy, self.cr = f32(circ[:, 0]), f32(circ[:, 1]), f32(circ[:, 2])
        # float64 copies of the same values, for the queries
        self.seg64 = tuple(a.astype(np.float64) for a in (self.ax, self.ay, self.ex, self.ey, self.sinv))
        self.circ64 = tuple(a.astype(np.float64) for a in (self.cx, self.cy, self.cr))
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

    def _blocks(self, m: int):
        step = max(1, _CHUNK // max(len(self.ax) + len(self.cx), 1))
        return (slice(i, min(i + step, m)) for i in range(0, m, step))

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) from each point ``[..., 2]`` to the nearest wall or cylinder surface, shape ``[...]``.

        Negative inside a cylinder. Computed in float64.
        """
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        ax, ay, ex, ey, sinv = self.seg64
        cx, cy, cr = self.circ64
        out = np.full(len(pts), np.inf)
        for b in self._blocks(len(pts)):
            px, py = pts[b, 0:1], pts[b, 1:2]
            if len(ax):
                wx, wy = px - ax, py - ay
                u = np.clip((wx * ex + wy * ey) * sinv, 0.0, 1.0)
                qx, qy = wx - u * ex, wy - u * ey
                out[b] = np.sqrt(qx * qx + qy * qy).min(axis=1)
            if len(cx):
                qx, qy = px - cx, py - cy
                out[b] = np.minimum(out[b], (np.sqrt(qx * qx + qy * qy) - cr).min(axis=1))
        return out.reshape(np.shape(points)[:-1])

    def blocked(self, origins: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """Whether the line from each origin ``[..., 2]`` to its target ``[..., 2]`` crosses a wall or
        cylinder; shape ``[...]``. Origins and targets broadcast against each other. Touching at either
        end (within 1e-6 of the line's length) does not block."""
        o, t = np.broadcast_arrays(np.asarray(origins, np.float64), np.asarray(targets, np.float64))
        shape = o.shape[:-1]
        o, t = o.reshape(-1, 2), t.reshape(-1, 2)
        ax, ay, ex, ey, _ = self.seg64
        cx, cy, cr = self.circ64
        out = np.zeros(len(o), dtype=bool)
        with np.errstate(divide="ignore", invalid="ignore"):
            for b in self._blocks(len(o)):
                ox, oy = o[b, 0:1], o[b, 1:2]
                dx, dy = t[b, 0:1] - ox, t[b, 1:2] - oy
                if len(ax):
                    wx, wy = ax - ox, ay - oy
                    den = dx * ey - dy * ex
                    s = (wx * ey - wy * ex) / den
                    u = (wx * dy - wy * dx) / den
                    hit = (den != 0) & (s > 1e-6) & (s < 1.0 - 1e-6) & (u >= 0.0) & (u <= 1.0)
                    out[b] |= hit.any(axis=1)
                if len(cx):
                    fx, fy = ox - cx, oy - cy
                    a = dx * dx + dy * dy
                    bb = fx * dx + fy * dy
                    cc = fx * fx + fy * fy - cr * cr
                    disc = bb * bb - a * cc
                    s = (-bb - np.sqrt(np.maximum(disc, 0.0))) / a
                    hit = (disc >= 0) & (a != 0) & (s > 1e-6) & (s < 1.0 - 1e-6)
                    out[b] |= hit.any(axis=1)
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
