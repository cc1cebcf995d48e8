"""A scanning laser range finder (the SICK LMS on the Pioneer-2): beams over a field of view, with noise.

The beams, field of view, range and position come from the robot's 'laser' mount unless given.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import RobotHardware, SensorSpec
from framework.schema import bounded
from plugins.robots import hardware as hw
from plugins.sensors.base import MountedSensor

EXPLICIT = "position=[x, y] (m), beams, fov_deg and max_range (m)"


@dataclass
class LaserConfig:
    beams: Optional[int] = bounded(None, ge=1)  # None: the robot's 'laser' mount (Pioneer-2: SICK LMS, 180)
    fov_deg: Optional[float] = bounded(None, gt=0, le=360)  # None: the mount's (180 deg)
    max_range: Optional[float] = bounded(None, gt=0)  # m; None: the mount's (80 m)
    noise: float = bounded(hw.LASER_NOISE, ge=0)  # Gaussian sigma of each range (m)
    position: Optional[list[float]] = None  # [x, y] m in the robot frame; None: the mount's

    def __post_init__(self):
        if self.position is not None and len(self.position) != 2:
            raise ConfigError(f"position: [x, y] (m), got {self.position!r}")


class Laser(MountedSensor):
    """Laser ranges (m) along ``beams`` directions evenly spread over ``fov_deg``, right to left."""

    name = "laser"

    def __init__(self, config: LaserConfig):
        self.given = {
            "beams": config.beams,
            "fov_deg": config.fov_deg,
            "max_range": config.max_range,
            "position": config.position,
        }
        self.noise = float(config.noise)

    def _mount(self, hardware: RobotHardware) -> None:
        given = self.given
        if any(v is None for v in given.values()):
            mount = hardware.require("laser", self.name, EXPLICIT)
            found = {
                "position": mount.positions[0].tolist(),
                **{k: mount.properties.get(k) for k in ("beams", "fov_deg", "max_range")},
            }
            given = {k: found[k] if v is None else v for k, v in given.items()}
            missing = [k for k, v in given.items() if v is None]
            if missing:
                raise ConfigError(
                    f"sensor 'laser': robot '{hardware.name}' has a 'laser' mount without "
                    f"{', '.join(missing)}; give the sensor {EXPLICIT}"
                )
        beams = int(given["beams"])
        if beams < 1:  # the mount's number (the config's is checked)
            raise ConfigError(
                f"sensor 'laser': robot '{hardware.name}' has a 'laser' mount of {beams} beams; "
                "give the sensor beams (at least 1)"
            )
        half = np.deg2rad(float(given["fov_deg"])) / 2
        self.angles = np.linspace(-half, half, beams) if beams > 1 else np.zeros(1)
        self.offsets = np.tile(np.asarray(given["position"], dtype=np.float64).reshape(1, 2), (beams, 1))
        self.max_range = float(given["max_range"])
        self.spec = SensorSpec(self.name, beams, 0.0, self.max_range, "m")

    def read(self, world) -> np.ndarray:
        self._mounted()
        d = world.cast_rays(self.angles, self.offsets, self.max_range).astype(np.float64)
        if self.noise > 0:
            d = d + self.noise * self._rng().standard_normal(d.shape)
        return np.clip(d, 0.0, self.max_range).astype(np.float32)
