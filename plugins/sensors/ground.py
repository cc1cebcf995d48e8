"""Ground sensors: 1 where the floor under the sensor is painted (a zone with ``floor: true``), else 0."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from framework.interfaces import Sensor, SensorSpec
from plugins.robots import hardware as hw
from plugins.sensors.base import NoisySensor, preset

LAYOUTS = {"epuck": hw.EPUCK_GROUND_OFFSETS, "khepera": hw.KHEPERA_GROUND_OFFSETS}


@dataclass
class GroundConfig:
    preset: str = ""
    positions: Optional[list[list[float]]] = None  # [K, 2] m in the robot frame
    flip_probability: float = 0.0                   # chance that a reading is wrong


class Ground(NoisySensor, Sensor):
    """Floor sensors pointing down: 1 inside a floor zone (the home area of section 1.5), else 0."""

    def __init__(self, preset: str = "", positions=None, flip_probability: float = 0.0):
        pos = _layout(preset) if positions is None else positions
        self.offsets = np.asarray(pos, dtype=np.float64).reshape(-1, 2)
        self.flip = float(flip_probability)
        self.spec = SensorSpec("ground", len(self.offsets), 0.0, 1.0, "1 inside a floor zone")

    def read(self, world) -> np.ndarray:
        value = world.on_floor(self.offsets)
        if self.flip > 0:
            value = value ^ (self._rng().random(value.shape) < self.flip)
        return value.astype(np.float32)


def _layout(name):
    return preset(LAYOUTS, name, "ground")
