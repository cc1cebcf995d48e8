"""Passive light sensors: the IR sensors in passive mode, measuring light from bulbs and lamps.

Model (ours): each light source adds ``intensity * max(0, cos(phi)) * (1 - d / range)^2`` where ``d`` is
the 3-D distance from the sensor to the bulb, ``phi`` the angle between the sensor's direction and the
bulb (in the ground plane), and nothing beyond ``range`` (thesis section 1.5: about 20 cm) or behind
a wall. A robot does not see its own bulb. The sum is clipped to [0, 1] with Gaussian noise ``noise``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import RobotHardware, SensorSpec
from framework.schema import bounded
from plugins.sensors.base import MountedSensor, check_poses, pose_arrays

EXPLICIT = "positions=[[x, y], ...] (m), angles_deg=[...] and range (m)"


@dataclass
class PassiveLightConfig:
    positions: Optional[list[list[float]]] = None  # [K, 2] m in the robot frame; None: the robot's 'light' mount
    angles_deg: Optional[list[float]] = None  # [K] directions; None: the mount's
    range: Optional[float] = bounded(None, gt=0)  # m, nothing measured beyond; None: the mount's (Khepera: 20 cm)
    sensor_height: float = 0.0
    noise: float = bounded(0.01, ge=0)

    def __post_init__(self):
        check_poses(self.positions, self.angles_deg)


class PassiveLight(MountedSensor):
    """Ambient light per IR sensor in passive mode, 0 (dark) .. 1 (a bulb at contact), occluded by walls."""

    name = "light"

    def __init__(self, config: PassiveLightConfig):
        self.explicit = None if config.positions is None else pose_arrays(config.positions, config.angles_deg)
        self.given_range = None if config.range is None else float(config.range)
        self.height, self.noise = float(config.sensor_height), float(config.noise)

    def _mount(self, hardware: RobotHardware) -> None:
        mount = None
        if self.explicit is None or self.given_range is None:
            mount = hardware.require("light", self.name, EXPLICIT)
        self.offsets, self.angles = (
            self.explicit if self.explicit is not None else (np.array(mount.positions), np.array(mount.directions))
        )
        self.range = self.given_range if self.given_range is not None else mount.properties.get("range")
        if self.range is None:
            raise ConfigError(
                f"sensor 'light': robot '{hardware.name}' has a 'light' mount without a range; "
                "give the sensor range (m)"
            )
        self.range = float(self.range)
        self.spec = SensorSpec(self.name, len(self.angles), 0.0, 1.0, "relative irradiance")

    def read(self, world) -> np.ndarray:
        self._mounted()
        B, R, K = world.n_envs, world.n_robots, len(self.angles)
        positions, intensity, carrier = world.light_sources()  # [B, Q, 3], [Q], [Q]
        if len(intensity) == 0:
            out = np.zeros((B, R, K))
        else:
            pts = world.sensor_points(self.offsets)  # [B, R, K, 2]
            rel = positions[:, None, None, :, :2] - pts[:, :, :, None, :]  # [B, R, K, Q, 2]
            dz = positions[:, None, None, :, 2] - self.height
            dist = np.sqrt((rel**2).sum(-1) + dz**2)
            heading = world.poses[..., 2][:, :, None] + self.angles  # [B, R, K]
            cos_phi = (
                rel[..., 0] * np.cos(heading)[..., None] + rel[..., 1] * np.sin(heading)[..., None]
            ) / np.maximum(np.hypot(rel[..., 0], rel[..., 1]), 1e-9)
            gain = intensity * np.maximum(cos_phi, 0.0) * np.clip(1.0 - dist / self.range, 0.0, 1.0) ** 2
            own = carrier[None, None, None, :] == np.arange(R)[None, :, None, None]
            gain = np.where(own, 0.0, gain)
            lit = gain > 0
            if lit.any():
                idx = np.nonzero(lit)
                seen = world.line_of_sight(pts[idx[0], idx[1], idx[2]], positions[idx[0], idx[3], :2])
                gain[idx] *= seen
            out = gain.sum(-1)
        if self.noise > 0:
            out = out + self.noise * self._rng().standard_normal(out.shape)
        return np.clip(out, 0.0, 1.0).astype(np.float32)
