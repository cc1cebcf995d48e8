"""Ground sensors: 1 where the floor under the sensor is painted (a zone with ``floor: true``), else 0."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import RobotHardware, SensorSpec
from framework.schema import bounded
from plugins.sensors.base import MountedSensor


@dataclass
class GroundConfig:
    positions: Optional[list[list[float]]] = None  # [K, 2] m in the robot frame; None: the robot's 'ground' mount
    flip_probability: float = bounded(0.0, ge=0, le=1)  # chance that a reading is wrong

    def __post_init__(self):
        if self.positions is not None and any(len(p) != 2 for p in self.positions):
            raise ConfigError(f"positions: [[x, y], ...] (m), got {self.positions!r}")


class Ground(MountedSensor):
    """Floor sensors pointing down: 1 inside a floor zone (the home area of section 1.5), else 0."""

    name = "ground"

    def __init__(self, config: GroundConfig):
        positions = config.positions
        self.explicit = None if positions is None else np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        self.flip = float(config.flip_probability)

    def _mount(self, hardware: RobotHardware) -> None:
        if self.explicit is not None:
            self.offsets = self.explicit
        else:
            self.offsets = np.array(hardware.require("ground", self.name, "positions=[[x, y], ...] (m)").positions)
        self.spec = SensorSpec(self.name, len(self.offsets), 0.0, 1.0, "1 inside a floor zone")

    def read(self, world) -> np.ndarray:
        self._mounted()
        value = world.on_floor(self.offsets)
        if self.flip > 0:
            value = value ^ (self._rng().random(value.shape) < self.flip)
        return value.astype(np.float32)
