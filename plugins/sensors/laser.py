"""A scanning laser range finder (the SICK LMS on the Pioneer-2): beams over a field of view, with noise."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from framework.interfaces import Sensor, SensorSpec
from plugins.robots import hardware as hw
from plugins.sensors.base import NoisySensor


@dataclass
class LaserConfig:
    preset: str = ""
    beams: int = hw.LASER_BEAMS
    fov_deg: float = hw.LASER_FOV_DEG
    max_range: float = hw.LASER_MAX_RANGE
    noise: float = hw.LASER_NOISE          # Gaussian sigma of each range (m)
    position: Optional[list[float]] = None  # [x, y] m in the robot frame; None: the centre


class Laser(NoisySensor, Sensor):
    """Laser ranges (m) along ``beams`` directions evenly spread over ``fov_deg``, right to left."""

    def __init__(self, preset: str = "", beams: int = hw.LASER_BEAMS, fov_deg: float = hw.LASER_FOV_DEG,
                 max_range: float = hw.LASER_MAX_RANGE, noise: float = hw.LASER_NOISE, position=None):
        if beams < 1:
            from framework.errors import ConfigError
            raise ConfigError(f"sensor 'laser': beams must be at least 1, got {beams}")
        half = np.deg2rad(fov_deg) / 2
        self.angles = np.linspace(-half, half, beams) if beams > 1 else np.zeros(1)
        self.offsets = np.tile(np.asarray(position or [0.0, 0.0], dtype=np.float64), (beams, 1))
        self.max_range, self.noise = float(max_range), float(noise)
        self.spec = SensorSpec("laser", beams, 0.0, self.max_range, "m")

    def read(self, world) -> np.ndarray:
        d = world.cast_rays(self.angles, self.offsets, self.max_range).astype(np.float64)
        if self.noise > 0:
            d = d + self.noise * self._rng().standard_normal(d.shape)
        return np.clip(d, 0.0, self.max_range).astype(np.float32)
