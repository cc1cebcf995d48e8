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
from framework.interfaces import Compiled, CompiledWorld, Kernel, RobotHardware, SensorSpec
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


class PassiveLight(MountedSensor, Compiled):
    """Ambient light per IR sensor in passive mode, 0 (dark) .. 1 (a bulb at contact), occluded by walls.

    Its kernel (``light_readings``) takes the sensor points, the sources and their line of sight from
    the world: ``sensor_points``, ``light_sources`` and ``line_of_sight`` per step, a ``CompiledWorld``'s
    ``light_kernel`` in compiled blocks."""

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
        positions, intensity, carrier = world.light_sources()  # [B, Q, 3], [Q], [Q]
        positions = np.asarray(positions, np.float64)
        points = world.sensor_points(self.offsets)  # [B, R, K, 2]
        rel = positions[:, None, None, :, :2] - points[:, :, :, None, :]  # [B, R, K, Q, 2]
        visible = np.zeros(rel.shape[:-1], dtype=np.bool_)
        near = (rel**2).sum(-1) < self.range**2  # the pairs light_geometry tests too
        if near.any():
            idx = np.nonzero(near)
            visible[idx] = world.line_of_sight(points[idx[:3]], positions[idx[0], idx[3], :2])
        kernel = self.kernel()
        out = np.empty(points.shape[:3], np.float32)
        noise = kernel.draws(out.shape) if kernel.draws is not None else NO_NOISE
        arrays = (points, np.asarray(world.poses[..., 2]), positions, np.asarray(intensity, np.float64))
        kernel.function(
            *arrays, np.asarray(carrier, np.int64), visible, noise.reshape(-1), out.reshape(-1), *kernel.state
        )
        return out

    def kernel(self) -> Kernel:
        """``light_readings(points, headings, sources, intensity, carrier, visible, noise[M] (standard
        normal; empty when noiseless), out[M], *state)``, the arrays of the world's ``light_kernel``."""
        noise = self._draws() if self.noise > 0 else None
        return Kernel(
            light_readings,
            (np.asarray(self.angles, np.float64), self.height, self.range, self.noise),
            draws=noise.normal if noise is not None else None,
            source=noise,
            query=lambda world: (
                world.light_kernel(self.offsets, self.range) if isinstance(world, CompiledWorld) else None
            ),
        )


NO_NOISE = np.zeros(0)


@njit(cache=True, error_model="numpy")
def light_readings(
    points, headings, sources, intensity, carrier, visible, noise, out, angles, height, light_range, noise_sd
):
    """Each sensor's reading, the module's model: the sum over the sources ``q`` of ``intensity * max(0,
    cos phi) * clip(1 - d / range, 0, 1)^2`` where ``visible``, 0 for the robot's own bulb (``carrier[q]
    == r``), added in numpy's order for up to 9 sources, plus ``noise_sd * noise`` (when ``noise`` holds
    draws), clipped to [0, 1]. ``points[B, R, K, 2]`` the sensors (m), ``headings[B, R]`` the robots'
    (rad), ``angles[K]`` the sensors' relative to them, ``sources[B, Q, 3]`` (x, y, height);
    ``out[(b * R + r) * K + k]``."""
    B, R, K, Q = visible.shape
    for b in range(B):
        for r in range(R):
            for k in range(K):
                heading = np.float64(headings[b, r]) + angles[k]
                c, s = np.cos(heading), np.sin(heading)
                first, rest = 0.0, 0.0  # numpy's sum of a few: the first plus the others from 0
                for q in range(Q):
                    gain = 0.0
                    if carrier[q] != r:
                        rx = sources[b, q, 0] - points[b, r, k, 0]
                        ry = sources[b, q, 1] - points[b, r, k, 1]
                        dz = sources[b, q, 2] - height
                        dist = np.sqrt((rx * rx + ry * ry) + dz * dz)
                        cos_phi = (rx * c + ry * s) / max(np.hypot(rx, ry), 1e-9)
                        fall = min(max(1.0 - dist / light_range, 0.0), 1.0)
                        gain = intensity[q] * max(cos_phi, 0.0) * (fall * fall)
                        if gain > 0 and not visible[b, r, k, q]:
                            gain = 0.0
                    if q == 0:
                        first = gain
                    else:
                        rest += gain
                total = first + rest if Q > 1 else first
                i = (b * R + r) * K + k
                value = total + noise_sd * noise[i] if noise.shape[0] else total
                out[i] = np.float32(min(max(value, 0.0), 1.0))
