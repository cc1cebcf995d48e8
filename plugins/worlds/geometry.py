"""``StaticGeometry`` with its queries compiled (numba kernels of ``plugins.worlds.kernels``): what the
built-in engines use (``ArenaWorld.geometry_class``). Same arrays, same answers as the numpy version in
``framework.world.geometry``, many times faster on the per-step line-of-sight queries of the sensors."""

from __future__ import annotations

import numpy as np

from framework.world.geometry import StaticGeometry
from plugins.worlds import kernels


class CompiledGeometry(StaticGeometry):
    """``clearance`` and ``blocked`` as numba kernels (float64)."""

    def clearance(self, points: np.ndarray) -> np.ndarray:
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out = kernels.clearance(
            np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]), *self.seg64, *self.circ64
        )
        return out.reshape(np.shape(points)[:-1])

    def blocked(self, origins: np.ndarray, targets: np.ndarray) -> np.ndarray:
        o, t = np.broadcast_arrays(np.asarray(origins, np.float64), np.asarray(targets, np.float64))
        shape = o.shape[:-1]
        o, t = o.reshape(-1, 2), t.reshape(-1, 2)
        out = kernels.blocked(
            np.ascontiguousarray(o[:, 0]),
            np.ascontiguousarray(o[:, 1]),
            np.ascontiguousarray(t[:, 0]),
            np.ascontiguousarray(t[:, 1]),
            *self.seg64[:4],
            *self.circ64,
        )
        return out.reshape(shape)
