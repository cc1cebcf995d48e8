"""Where a laser scan pins the robot's position down: the places a re-localization move drives to.

A range reading ``r`` of a beam in direction ``u`` that ends on a wall of normal ``n`` changes by
``-n.p / |n.u|`` when the robot moves by ``p``, so the scan's Fisher information about the position
is ``sum_k g_k g_k^T / sigma^2`` with ``g_k = n_k / |n_k.u_k|`` (Censi 2007, "On achievable accuracy
for range-finder localization", the same first-order argument). Its smaller eigenvalue is small in a
long corridor (every wall normal across it: nothing fixes the position along it) and large near
corners, doorways and junctions. ``relocalization_spots`` scores free places on a coarse lattice with
a full turn of beams (the robot can turn on the spot) and keeps the best ``share`` of them.

Beams are traced on the map's distance transform (sphere tracing: step by the distance to the nearest
wall until within a cell of it), the normals are the transform's gradient at the end points.

``DarkZones`` are the opposite: rectangles of the building where a scan fixes nothing (glass walls the
beams pass through, mirrors, a crowd: the returns match no wall of the map), so the localizer gets no
laser update there and dead-reckons. No re-localization place lies in one.
"""

from __future__ import annotations

import numpy as np

from framework.errors import ConfigError
from plugins.waste.known_map import GridGeometry


class DarkZones:
    """Axis-aligned rectangles ``[x, y, w, h]`` (m) where the laser gives the localizer nothing."""

    def __init__(self, rectangles, where: str):
        boxes = np.asarray(rectangles if len(rectangles) else np.zeros((0, 4)), dtype=np.float64)
        if boxes.ndim != 2 or boxes.shape[1] != 4 or not np.isfinite(boxes).all() or (boxes[:, 2:] <= 0).any():
            raise ConfigError(f"{where}: a list of [x, y, w, h] rectangles (m, w and h > 0), got {rectangles!r}")
        self.boxes = boxes

    def contains(self, points) -> np.ndarray:
        """Whether each of ``points[..., 2]`` lies in a zone."""
        p = np.asarray(points, dtype=np.float64)[..., None, :]
        lower, size = self.boxes[:, :2], self.boxes[:, 2:]
        return ((p >= lower) & (p <= lower + size)).all(-1).any(-1)


def scan_information(geometry: GridGeometry, points: np.ndarray, beams: int, max_range: float) -> np.ndarray:
    """The smaller eigenvalue of the 2x2 position information (per beam, unit noise) of a full-turn scan
    from each of ``points[N, 2]``."""
    angles = np.linspace(-np.pi, np.pi, beams, endpoint=False)
    u = np.stack([np.cos(angles), np.sin(angles)], axis=-1)  # [K, 2]
    ends = np.repeat(points[:, None, :], beams, axis=1)  # [N, K, 2]
    travelled = np.zeros(ends.shape[:2])
    hit = np.zeros(ends.shape[:2], dtype=bool)
    for _ in range(200):
        gap = geometry.clearance(ends)
        hit |= gap <= geometry.resolution
        step = np.where(hit | (travelled >= max_range), 0.0, np.maximum(gap, geometry.resolution))
        if not step.any():
            break
        ends += step[..., None] * u
        travelled += step
    gy, gx = np.gradient(geometry.distance)
    row, col, _ = geometry.cells(ends)
    normal = np.stack([gx[row, col], gy[row, col]], axis=-1)
    normal /= np.maximum(np.linalg.norm(normal, axis=-1, keepdims=True), 1e-9)
    incidence = np.maximum(np.abs((normal * u).sum(-1)), 0.2)  # grazing beams: capped at 1 / 0.2
    g = np.where(hit[..., None], normal / incidence[..., None], 0.0)
    info = np.einsum("nki,nkj->nij", g, g) / beams
    return np.linalg.eigvalsh(info)[:, 0]


def relocalization_spots(
    geometry: GridGeometry, passable, spacing: float, share: float, beams: int = 72, max_range: float = 10.0
) -> np.ndarray:
    """``[S, 2]`` lattice points (``spacing`` m apart) where ``passable(points)`` holds, the best ``share``
    of them by ``scan_information``."""
    x0, y0 = geometry.origin
    h, w = geometry.distance.shape
    xs = np.arange(x0 + spacing / 2, x0 + w * geometry.resolution, spacing)
    ys = np.arange(y0 + spacing / 2, y0 + h * geometry.resolution, spacing)
    points = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    points = points[passable(points)]
    if len(points) == 0:
        return points
    score = scan_information(geometry, points, beams, max_range)
    keep = max(1, int(round(share * len(points))))
    return points[np.argsort(-score, kind="stable")[:keep]]
