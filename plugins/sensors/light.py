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
from numba import njit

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
    """Ambient light per IR sensor in passive mode, 0 (dark) .. 1 (a bulb at contact), occluded by walls.

    The gains are ``light_gains``' compiled loop. Occlusion asks the world (``line_of_sight``), which
    no compiled world kernel offers yet, so a learning loop with this sensor runs per step."""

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
            gain = np.empty((B, R, K, len(intensity)))
            light_gains(
                pts,
                np.asarray(world.poses[..., 2]),
                np.asarray(self.angles, np.float64),
                np.asarray(positions, np.float64),
                np.asarray(intensity, np.float64),
                np.asarray(carrier, np.int64),
                self.height,
                self.range,
                gain,
            )
            lit = gain > 0
            if lit.any():
                idx = np.nonzero(lit)
                seen = world.line_of_sight(pts[idx[0], idx[1], idx[2]], positions[idx[0], idx[3], :2])
                gain[idx] *= seen
            out = gain.sum(-1)
        if self.noise > 0:
            out = out + self.noise * self._rng().standard_normal(out.shape)
        return np.clip(out, 0.0, 1.0).astype(np.float32)


@njit(cache=True, error_model="numpy")
def light_gains(points, headings, angles, sources, intensity, carrier, height, light_range, out):
    """``out[b, r, k, q]``: what source ``q`` adds to sensor ``k`` of robot ``r`` in episode ``b`` before
    occlusion, ``intensity * max(0, cos phi) * clip(1 - d / range, 0, 1)^2`` (the module's model), 0 for
    the robot's own bulb (``carrier[q] == r``). ``points[B, R, K, 2]`` the sensors (m), ``headings[B, R]``
    the robots' (rad), ``angles[K]`` the sensors' relative to them, ``sources[B, Q, 3]`` (x, y, height)."""
    B, R, K, Q = out.shape
    for b in range(B):
        for r in range(R):
            for k in range(K):
                heading = np.float64(headings[b, r]) + angles[k]
                c, s = np.cos(heading), np.sin(heading)
                for q in range(Q):
                    if carrier[q] == r:
                        out[b, r, k, q] = 0.0
                        continue
                    rx = sources[b, q, 0] - points[b, r, k, 0]
                    ry = sources[b, q, 1] - points[b, r, k, 1]
                    dz = sources[b, q, 2] - height
                    dist = np.sqrt((rx * rx + ry * ry) + dz * dz)
                    cos_phi = (rx * c + ry * s) / max(np.hypot(rx, ry), 1e-9)
                    fall = min(max(1.0 - dist / light_range, 0.0), 1.0)
                    out[b, r, k, q] = intensity[q] * max(cos_phi, 0.0) * (fall * fall)
