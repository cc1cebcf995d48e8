"""Active IR proximity sensors: a ray per sensor and a distance -> value lookup table with noise.

Like the real sensors (and Webots' model of them), the reading falls from ``max_value`` at contact to 0
beyond the table's last distance. A sensor sees a cone: ``rays_per_sensor`` rays spread over
``+-spread_deg`` (Enki casts 3 rays at -15, 0, +15 degrees) and the nearest hit counts, so the thin end of
a wall between two sensors is not missed; noise is Gaussian with a standard deviation relative to the value,
interpolated from the table's third column (``noise_scale`` multiplies it; 0 turns noise off).

The response, noise and clip are one compiled kernel (``ir_readings``) that ``read`` calls and the
learning loop's compiled blocks call too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from numba import njit

from framework.errors import ConfigError
from framework.interfaces import Compiled, Kernel, RobotHardware, SensorSpec
from framework.schema import bounded
from plugins.robots.hardware import ResponseTable
from plugins.sensors.base import MountedSensor, check_poses, pose_arrays

EXPLICIT = "positions=[[x, y], ...] (m), angles_deg=[...] and table=[[distance m, value, relative sigma], ...]"


@dataclass
class IRProximityConfig:
    positions: Optional[list[list[float]]] = None  # [K, 2] m in the robot frame; None: the robot's 'ir' mount
    angles_deg: Optional[list[float]] = None  # [K] directions; None: the mount's
    table: Optional[list[list[float]]] = None  # rows (distance m, value, relative sigma); None: the mount's
    noise_scale: float = bounded(1.0, ge=0)  # multiplies the table's noise; 0 = noiseless
    channels: Optional[list[int]] = bounded(None, ge=0)  # keep only these sensors (e.g. the 6 front ones)
    rays_per_sensor: int = bounded(3, ge=1)  # rays in each sensor's cone (1: a single ray)
    spread_deg: float = bounded(20.0, ge=0)  # half-angle of the cone (Enki: 15 deg; ours 20 closes
    # the gaps between the Khepera's 45-degree-apart sensors)

    def __post_init__(self):
        check_poses(self.positions, self.angles_deg)
        if self.table is not None:
            _table(self.table)


class IRProximity(MountedSensor, Compiled):
    """Active IR proximity sensors at the robot's 'ir' mount (E-puck: 0..4095 up to ~8 cm; Khepera:
    0..1023 up to ~5 cm), or at explicit positions with an explicit table."""

    name = "ir_proximity"

    def __init__(self, config: IRProximityConfig):
        self.explicit = None if config.positions is None else pose_arrays(config.positions, config.angles_deg)
        self.table = None if config.table is None else _table(config.table)
        self.keep = None if config.channels is None else [int(c) for c in config.channels]
        self.noise_scale = float(config.noise_scale)
        self.n_rays = int(config.rays_per_sensor)
        self.spread_deg = float(config.spread_deg)

    def _mount(self, hardware: RobotHardware) -> None:
        mount = None
        if self.explicit is None or self.table is None:
            mount = hardware.require("ir", self.name, EXPLICIT)
        offsets, angles = (
            self.explicit if self.explicit is not None else (np.array(mount.positions), np.array(mount.directions))
        )
        if self.table is not None:
            rows = self.table
        else:
            response = mount.properties.get("table")
            if not isinstance(response, ResponseTable):
                raise ConfigError(
                    f"sensor '{self.name}': robot '{hardware.name}' has an 'ir' mount without a "
                    "response table; give the sensor table=[[distance m, value, relative sigma], ...]"
                )
            rows = _table(response.rows, f"sensor '{self.name}': the 'ir' mount table of robot '{hardware.name}'")
        if self.keep is not None:
            bad = [c for c in self.keep if not 0 <= c < len(angles)]
            if bad:
                raise ConfigError(
                    f"sensor '{self.name}': channels {bad} outside 0..{len(angles) - 1} "
                    f"(robot '{hardware.name}' has {len(angles)} IR sensors)"
                )
            offsets, angles = offsets[self.keep], angles[self.keep]
        self.offsets, self.angles = offsets, angles
        n = self.n_rays
        fan = np.deg2rad(np.linspace(-self.spread_deg, self.spread_deg, n)) if n > 1 else np.zeros(1)
        self.ray_angles = (angles[:, None] + fan[None, :]).reshape(-1)  # [K * n]
        self.ray_offsets = np.repeat(offsets, n, axis=0)  # [K * n, 2]
        self.distances, self.values, self.sigmas = rows[:, 0], rows[:, 1], rows[:, 2]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            dx = np.diff(self.distances)  # the interpolation's slopes (one table row: none)
            self.slopes = (np.diff(self.values) / dx, np.diff(self.sigmas) / dx)
        self.max_range = float(rows[-1, 0])
        self.max_value = float(rows[:, 1].max())
        self.spec = SensorSpec(self.name, len(angles), 0.0, self.max_value, "raw IR units")

    def response(self, distance: np.ndarray) -> np.ndarray:
        """Noiseless value for distances (m); 0 beyond the table. A scalar distance gives a scalar."""
        d = np.asarray(distance, dtype=np.float64)
        out = np.empty(d.shape)
        ir_readings(np.ascontiguousarray(d).reshape(-1), NO_NOISE, out.reshape(-1), *self._table_state(0.0, np.inf))
        return out[()]

    def read(self, world) -> np.ndarray:
        self._mounted()
        d = world.cast_rays(self.ray_angles, self.ray_offsets, self.max_range, group=self.n_rays)
        d = np.ascontiguousarray(d, dtype=np.float32)
        kernel = self.kernel()
        noise = kernel.draws(d.shape) if kernel.draws is not None else NO_NOISE
        out = np.empty(d.shape, np.float32)
        kernel.function(d.reshape(-1), noise.reshape(-1), out.reshape(-1), *kernel.state)
        return out

    def kernel(self) -> Kernel:
        """``ir_readings(distances[M], noise[M] (standard normal; empty when noiseless), out[M], *state)``,
        the distances of ``rays`` in (episode, robot, sensor) order."""
        noise = self._draws() if self.noise_scale > 0 else None
        return Kernel(
            ir_readings,
            self._table_state(self.noise_scale, self.max_value),
            draws=noise.normal if noise is not None else None,
            source=noise,
            rays=(self.ray_angles, self.ray_offsets, self.max_range, self.n_rays),
        )

    def _table_state(self, noise_scale: float, max_value: float) -> tuple:
        tables = (self.distances, self.values, self.sigmas, *self.slopes)
        return (*tables, noise_scale, max_value, np.float32(self.max_range))


NO_NOISE = np.zeros(0)


@njit(cache=True, error_model="numpy")
def ir_readings(d, noise, out, xp, values, sigmas, value_slopes, sigma_slopes, noise_scale, max_value, max_range):
    """Each distance's reading: the table's value (``np.interp``'s formula; 0 at ``max_range`` and beyond),
    plus ``sigma * noise`` with ``sigma`` the table's relative sigma times ``noise_scale`` times the value
    (when ``noise`` holds draws), clipped to ``[0, max_value]``."""
    n = xp.shape[0]
    for i in range(d.shape[0]):
        if d[i] >= max_range:
            out[i] = 0.0
            continue
        x = np.float64(d[i])
        j = _interval(x, xp, n)
        v = _interp(x, j, xp, values, value_slopes, n, 0.0)
        if noise.shape[0]:
            sigma = _interp(x, j, xp, sigmas, sigma_slopes, n, sigmas[n - 1]) * noise_scale * v
            v = v + sigma * noise[i]
        out[i] = min(max(v, 0.0), max_value)


@njit(cache=True, error_model="numpy", inline="always")
def _interval(x, xp, n):
    """-1 below ``xp[0]``, ``n`` above ``xp[n - 1]``, else the ``j`` with ``xp[j] <= x < xp[j + 1]``
    (``n - 1`` at ``xp[n - 1]`` itself)."""
    if x > xp[n - 1]:
        return n
    if x < xp[0]:
        return -1
    if x == xp[n - 1]:
        return n - 1
    j = 0
    for i in range(1, n - 1):  # a count, not a bisection: no unpredictable branches
        j += xp[i] <= x
    return j


@njit(cache=True, error_model="numpy", inline="always")
def _interp(x, j, xp, fp, slopes, n, right):
    """Linear interpolation in interval ``j`` of ``_interval`` (``slopes[j]`` precomputed), ``fp[0]``
    below the table and ``right`` above it."""
    if j < 0:
        return fp[0]
    if j == n:
        return right
    if j == n - 1 or xp[j] == x:
        return fp[j]
    return slopes[j] * (x - xp[j]) + fp[j]


def _table(table, where: str = "table") -> np.ndarray:
    """The lookup table as ``float[N, 3]``, checked: rows of (distance, value, sigma), distances increasing;
    ``ConfigError("<where>: ...")`` otherwise (``table``: the schema's field)."""
    try:
        rows = np.asarray(table, dtype=np.float64)
    except (TypeError, ValueError):
        rows = None
    if (
        rows is None
        or rows.ndim != 2
        or rows.shape[1] != 3
        or len(rows) < 1
        or not np.isfinite(rows).all()
        or (np.diff(rows[:, 0]) <= 0).any()
    ):
        raise ConfigError(
            f"{where}: rows of [distance m, value, relative sigma] with increasing distances, got {table!r}"
        )
    return rows
