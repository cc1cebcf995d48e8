"""Active IR proximity sensors: a ray per sensor and a distance -> value lookup table with noise.

Like the real sensors (and Webots' model of them), the reading falls from ``max_value`` at contact to 0
beyond the table's last distance. A sensor sees a cone: ``rays_per_sensor`` rays spread over
``+-spread_deg`` (Enki casts 3 rays at -15, 0, +15 degrees) and the nearest hit counts, so the thin end of
a wall between two sensors is not missed; noise is Gaussian with a standard deviation relative to the value,
interpolated from the table's third column (``noise_scale`` multiplies it; 0 turns noise off).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import Sensor, SensorSpec
from plugins.robots import hardware as hw
from plugins.sensors.base import NoisySensor, pose_arrays, preset

LAYOUTS = {"epuck": (hw.EPUCK_IR, hw.EPUCK_IR_TABLE), "khepera": (hw.KHEPERA_IR, hw.KHEPERA_IR_TABLE)}


@dataclass
class IRProximityConfig:
    preset: str = ""                                  # robot whose layout and table to use (the robot sets it)
    positions: Optional[list[list[float]]] = None     # [K, 2] m in the robot frame; None: the preset's
    angles_deg: Optional[list[float]] = None          # [K] directions; None: the preset's
    table: Optional[list[list[float]]] = None         # rows (distance m, value, relative sigma); None: preset's
    noise_scale: float = 1.0                          # multiplies the table's noise; 0 = noiseless
    channels: Optional[list[int]] = None              # keep only these sensors (e.g. the 6 front ones)
    rays_per_sensor: int = 3                          # rays in each sensor's cone (1: a single ray)
    spread_deg: float = 20.0                          # half-angle of the cone (Enki: 15 deg; ours 20 closes
                                                      # the gaps between the Khepera's 45-degree-apart sensors)


class IRProximity(NoisySensor, Sensor):
    """Active IR proximity sensors (E-puck: 0..4095 up to ~8 cm; Khepera: 0..1023 up to ~5 cm)."""

    def __init__(self, preset: str = "", positions=None, angles_deg=None, table=None, noise_scale: float = 1.0,
                 channels=None, rays_per_sensor: int = 3, spread_deg: float = 20.0):
        layout, response = _preset(preset, positions, table)
        offsets, angles = (layout.offsets, layout.angles) if positions is None else pose_arrays(
            positions, angles_deg, "ir_proximity")
        rows = _table(response.rows if table is None else table)
        if channels is not None:
            channels = [int(c) for c in channels]
            bad = [c for c in channels if not 0 <= c < len(angles)]
            if bad:
                raise ConfigError(f"sensor 'ir_proximity': channels {bad} outside 0..{len(angles) - 1}")
            offsets, angles = offsets[channels], angles[channels]
        self.offsets, self.angles = offsets, angles
        n = max(int(rays_per_sensor), 1)
        fan = np.deg2rad(np.linspace(-spread_deg, spread_deg, n)) if n > 1 else np.zeros(1)
        self.n_rays = n
        self.ray_angles = (angles[:, None] + fan[None, :]).reshape(-1)   # [K * n]
        self.ray_offsets = np.repeat(offsets, n, axis=0)                 # [K * n, 2]
        self.distances, self.values, self.sigmas = rows[:, 0], rows[:, 1], rows[:, 2]
        self.max_range = float(rows[-1, 0])
        self.max_value = float(rows[:, 1].max())
        self.noise_scale = float(noise_scale)
        self.spec = SensorSpec("ir_proximity", len(angles), 0.0, self.max_value, "raw IR units")

    def response(self, distance: np.ndarray) -> np.ndarray:
        """Noiseless value for distances (m); 0 beyond the table."""
        v = np.interp(distance, self.distances, self.values, right=0.0)
        return np.where(distance >= self.max_range, 0.0, v)

    def read(self, world) -> np.ndarray:
        d = world.cast_rays(self.ray_angles, self.ray_offsets, self.max_range, group=self.n_rays)
        value = self.response(d)
        if self.noise_scale > 0:
            sigma = np.interp(d, self.distances, self.sigmas) * self.noise_scale * value
            value = value + sigma * self._rng().standard_normal(value.shape)
        return np.clip(value, 0.0, self.max_value).astype(np.float32)


def _table(table) -> np.ndarray:
    """The lookup table as ``float[N, 3]``, checked: rows of (distance, value, sigma), distances increasing."""
    try:
        rows = np.asarray(table, dtype=np.float64)
    except (TypeError, ValueError):
        rows = None
    if rows is None or rows.ndim != 2 or rows.shape[1] != 3 or len(rows) < 1 or not np.isfinite(rows).all() \
            or (np.diff(rows[:, 0]) <= 0).any():
        raise ConfigError(f"sensor 'ir_proximity': table must be rows of [distance m, value, relative sigma] "
                          f"with increasing distances, got {table!r}")
    return rows


def _preset(name, positions, table):
    if positions is not None and table is not None:
        return None, None
    return preset(LAYOUTS, name, "ir_proximity")
