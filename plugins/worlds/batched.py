"""The batched engine: all episodes and robots stepped by one compiled call per operation.

State is float32 structure-of-arrays ``x, y, th [N]`` with ``N = R * B`` and index ``r * B + b`` (batch
contiguous). ``step`` is one kernel call (kinematics, walls, cylinders, robot-robot contacts);
``cast_rays`` is one kernel call (all rays against all walls, cylinders and the other robots).
See ``plugins.worlds.kernels`` for the loops and bench/world.py for the speed.
"""

from __future__ import annotations

import functools

import numpy as np

from framework.errors import UserError
from framework.interfaces import CompiledWorld, Kernel
from framework.world.base import ArenaWorld
from plugins.worlds import MAPS_DIR, kernels
from plugins.worlds.geometry import CompiledGeometry


class BatchedWorld(ArenaWorld, CompiledWorld):
    """B episodes of R differential-drive robots as array operations (numba kernels, one thread)."""

    geometry_class = CompiledGeometry
    maps_dirs = (MAPS_DIR,)

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        if len(self.arena.movables):
            raise UserError(
                f"{self.arena.source}: movable objects need world.engine=box2d (the batched engine "
                "has static geometry only)"
            )
        n = self.n_envs * self.n_robots
        self._x = np.zeros(n, np.float32)
        self._y = np.zeros(n, np.float32)
        self._th = np.zeros(n, np.float32)
        self._odo = np.zeros((2, n), np.float32)  # wheel travel, accumulated in float32; ``odometer`` casts it
        self._crashed = np.zeros(n, np.bool_)
        self._vl = np.zeros(n, np.float32)
        self._vr = np.zeros(n, np.float32)
        self._rays: dict[tuple, tuple] = {}
        self._queries: dict[tuple, tuple] = {}  # floor_kernel's and light_kernel's, built once each
        self._f32 = dict(dt=np.float32(self.dt), axle=np.float32(self.axle), radius=np.float32(self.robot_radius))

    # ---------------------------------------------------------------------------------------- state
    def _flat(self, a: np.ndarray) -> np.ndarray:
        """``[B, R]`` -> ``[R * B]`` in the kernel's order."""
        return np.ascontiguousarray(np.asarray(a).T, dtype=np.float32).reshape(-1)

    def _place(self, poses: np.ndarray) -> None:
        self._x[:] = self._flat(poses[..., 0])
        self._y[:] = self._flat(poses[..., 1])
        self._th[:] = self._flat(np.arctan2(np.sin(poses[..., 2]), np.cos(poses[..., 2])))
        self._odo[:] = 0.0
        self._crashed[:] = False

    @property
    def poses(self) -> np.ndarray:
        R, B = self.n_robots, self.n_envs
        return np.stack([self._x.reshape(R, B).T, self._y.reshape(R, B).T, self._th.reshape(R, B).T], axis=-1)

    @property
    def odometer(self) -> np.ndarray:
        R, B = self.n_robots, self.n_envs
        return self._odo.reshape(2, R, B).transpose(2, 1, 0).astype(np.float64)

    @property
    def crashed(self) -> np.ndarray:
        """``bool[B, R]`` of the last step."""
        return self._crashed.reshape(self.n_robots, self.n_envs).T

    # ---------------------------------------------------------------------------------------- dynamics
    def step(self, wheel_speeds: np.ndarray) -> np.ndarray:
        ws = np.asarray(wheel_speeds, dtype=np.float32)
        if self.n_robots == 1:
            self._vl[:] = ws[:, 0, 0]
            self._vr[:] = ws[:, 0, 1]
        else:
            self._vl[:] = ws[..., 0].T.reshape(-1)
            self._vr[:] = ws[..., 1].T.reshape(-1)
        return self.step_flat(self._vl, self._vr)

    def step_flat(self, vl: np.ndarray, vr: np.ndarray) -> np.ndarray:
        """``step`` for wheel speeds already in the kernel's order (``float32[R * B]`` each, m/s)."""
        if vl is not self._vl:  # the step kernel reads the world's own buffers
            self._vl[:] = vl
            self._vr[:] = vr
        kernel = self._step
        kernel.function(*kernel.state)
        return self.crashed

    @functools.cached_property
    def _step(self) -> Kernel:
        g, f = self.geometry, self._f32
        state = (self._x, self._y, self._th, self._vl, self._vr, self._odo, self.n_robots, self.n_envs)
        state += (f["dt"], f["axle"], f["radius"], self.collision == "slide", g.ax, g.ay, g.ex, g.ey, g.sinv)
        return Kernel(kernels.step, (*state, g.cx, g.cy, g.cr, self._crashed))

    def step_kernel(self) -> tuple[Kernel, np.ndarray, np.ndarray]:
        return self._step, self._vl, self._vr

    def flat_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self._x, self._y, self._th, self._crashed

    # ---------------------------------------------------------------------------------------- sensing
    def _ray_setup(self, angles: np.ndarray, offsets: np.ndarray, group: int) -> tuple:
        key = (np.asarray(angles).tobytes(), np.asarray(offsets).tobytes(), group)
        setup = self._rays.get(key)
        if setup is None:
            a = np.asarray(angles, dtype=np.float64).reshape(-1)
            o = np.asarray(offsets, dtype=np.float64).reshape(-1, 2)
            if group < 1 or len(a) % group:
                raise ValueError(f"cast_rays: {len(a)} rays do not split into groups of {group}")
            f32 = lambda v: np.ascontiguousarray(v, dtype=np.float32)  # noqa: E731
            out = np.empty((len(a) // group, self.n_robots * self.n_envs), np.float32)
            setup = (f32(np.cos(a)), f32(np.sin(a)), f32(o[:, 0]), f32(o[:, 1]), out, {})  # {}: ray_kernel's
            if len(self._rays) > 64:  # callers with ever-changing rays: do not grow without bound
                self._rays.clear()
            self._rays[key] = setup
        return setup

    def ray_kernel(
        self, angles: np.ndarray, offsets: np.ndarray, max_range: float, group: int = 1
    ) -> tuple[Kernel, np.ndarray]:
        setup = self._ray_setup(angles, offsets, int(group))
        entry = setup[-1].get(max_range)
        if entry is None:  # built once per ray set and range: the world's own arrays, filled in place
            rc, rs, ox, oy, out, _ = setup
            g = self.geometry
            state = (self._x, self._y, self._th, self.n_robots, self.n_envs, rc, rs, ox, oy, np.float32(max_range))
            state += (*g.ray_walls, g.cx, g.cy, g.cr, self._f32["radius"], out, g.grid, *g.grid_origin, g.grid_res)
            entry = setup[-1][max_range] = Kernel(kernels.cast_rays, (*state, g.use_grid, int(group))), out
        return entry

    def floor_kernel(self, offsets: np.ndarray) -> tuple[Kernel, tuple[np.ndarray]]:
        key = ("floor", np.asarray(offsets, dtype=np.float64).tobytes())
        if key not in self._queries:
            self._queries[key] = self._floor_kernel(offsets)
        return self._queries[key]

    def _floor_kernel(self, offsets: np.ndarray) -> tuple[Kernel, tuple[np.ndarray]]:
        zones = self.arena.zones
        o = np.asarray(offsets, dtype=np.float64).reshape(-1, 2)
        is_rect = np.array([zone.rect is not None for zone in zones], dtype=np.bool_)
        rects = np.array([zone.rect if zone.rect is not None else (0, 0, 0, 0) for zone in zones], np.float64)
        radii2 = np.array([zone.radius**2 for zone in zones], dtype=np.float64)
        floor = np.array([zone.floor for zone in zones], dtype=np.bool_)
        out = np.zeros((self.n_envs, self.n_robots, len(o)), np.bool_)
        state = (self._x, self._y, self._th, self.n_robots, self.n_envs, o[:, 0].copy(), o[:, 1].copy())
        state += (self.zone_centres, is_rect, rects.reshape(-1, 4), radii2, floor, out)
        return Kernel(kernels.on_floor, state), (out,)

    def light_kernel(self, offsets: np.ndarray, max_range: float) -> tuple[Kernel, tuple]:
        key = ("light", np.asarray(offsets, dtype=np.float64).tobytes(), float(max_range))
        if key not in self._queries:
            self._queries[key] = self._light_kernel(offsets, max_range)
        return self._queries[key]

    def _light_kernel(self, offsets: np.ndarray, max_range: float) -> tuple[Kernel, tuple]:
        _, intensity, carrier = self.light_sources()
        o = np.asarray(offsets, dtype=np.float64).reshape(-1, 2)
        B, R, K, Q = self.n_envs, self.n_robots, len(o), len(intensity)
        points, headings = np.empty((B, R, K, 2)), np.empty((B, R), np.float32)
        sources, visible = np.empty((B, Q, 3)), np.zeros((B, R, K, Q), np.bool_)
        lamps = np.ascontiguousarray(self.arena.lights[:, :3], dtype=np.float64).reshape(-1, 3)
        state = (self._x, self._y, self._th, R, B, o[:, 0].copy(), o[:, 1].copy(), lamps, self.mounted_lights)
        state += (self.light_height, float(max_range), *self.geometry.seg64[:4], *self.geometry.circ64)
        arrays = (points, headings, sources, np.asarray(intensity, np.float64), np.asarray(carrier, np.int64), visible)
        return Kernel(kernels.light_geometry, (*state, points, headings, sources, visible)), arrays

    def cast_rays_flat(self, angles: np.ndarray, offsets: np.ndarray, max_range: float, group: int = 1) -> np.ndarray:
        """``cast_rays`` in the kernel's layout: ``float32[K // group, R * B]`` (a reused buffer: copy to keep)."""
        kernel, out = self.ray_kernel(angles, offsets, max_range, group)
        kernel.function(*kernel.state)
        return out

    def cast_rays(self, angles: np.ndarray, offsets: np.ndarray, max_range: float, group: int = 1) -> np.ndarray:
        out = self.cast_rays_flat(angles, offsets, max_range, group)
        K = out.shape[0]
        return out.reshape(K, self.n_robots, self.n_envs).transpose(2, 1, 0).copy()
