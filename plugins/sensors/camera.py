"""The E-puck camera as a landmark detector: for each colour, whether a landmark of it is seen and at
what bearing. No distance (thesis section 2.5: it "turned out not to be reliable").

Geometry (the robot's 'camera' mount; the E-puck's from thesis Attachment 1): ``width_px`` columns
over a horizontal field of view of ``2 * half_fov``. A landmark is seen when its centre is inside the
field of view, nothing static is between the camera and it, it is within ``max_range`` and it spans at
least ``min_pixels`` columns (a 5 cm landmark spans 2 px up to about 1.4 m). Its bearing is the centre of the pixel column it falls in,
plus Gaussian ``bearing_noise`` (rad); a seen landmark is missed with ``miss_probability``.

Channels: ``[seen_red, seen_green, seen_blue, bearing_red, bearing_green, bearing_blue]`` (for the
configured ``colours``); bearing in rad, counter-clockwise positive, 0 where nothing is seen. Of several
landmarks of one colour, the nearest seen one counts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import RobotHardware, SensorSpec
from framework.schema import bounded
from plugins.sensors.base import MountedSensor

EXPLICIT = "position=[x, y] (m), half_fov (rad) and width_px"


@dataclass
class CameraConfig:
    colours: list[str] = field(default_factory=lambda: ["red", "green", "blue"])
    bearing_noise: float = bounded(0.02, ge=0)  # rad
    miss_probability: float = bounded(0.0, ge=0, le=1)
    max_range: float = bounded(1.5, gt=0)  # m
    min_pixels: float = bounded(2.0, ge=0)
    position: Optional[list[float]] = None  # [x, y] m in the robot frame; None: the robot's 'camera' mount
    half_fov: Optional[float] = bounded(None, gt=0, lt=math.pi)  # rad; None: the mount's (E-puck: 0.47)
    width_px: Optional[int] = bounded(None, ge=1)  # columns; None: the mount's (E-puck: 52)

    def __post_init__(self):
        if not self.colours:
            raise ConfigError("colours: name at least one landmark colour")
        if self.position is not None and len(self.position) != 2:
            raise ConfigError(f"position: [x, y] (m), got {self.position!r}")


class Camera(MountedSensor):
    """Landmark detector on the robot's camera: per colour, seen (0/1) and bearing (rad)."""

    name = "camera"

    def __init__(self, config: CameraConfig):
        self.colours = list(config.colours)
        self.bearing_noise, self.miss = float(config.bearing_noise), float(config.miss_probability)
        self.max_range, self.min_pixels = float(config.max_range), float(config.min_pixels)
        self.given = {"position": config.position, "half_fov": config.half_fov, "width_px": config.width_px}

    def _mount(self, hardware: RobotHardware) -> None:
        given = self.given
        if any(v is None for v in given.values()):
            mount = hardware.require("camera", self.name, EXPLICIT)
            given = {
                "position": mount.positions[0].tolist(),
                "half_fov": mount.properties.get("half_fov"),
                "width_px": mount.properties.get("width_px"),
                **{k: v for k, v in given.items() if v is not None},
            }
            missing = [k for k, v in given.items() if v is None]
            if missing:
                raise ConfigError(
                    f"sensor 'camera': robot '{hardware.name}' has a 'camera' mount without "
                    f"{', '.join(missing)}; give the sensor {EXPLICIT}"
                )
        self.offset = np.asarray(given["position"], dtype=np.float64).reshape(1, 2)
        self.half_fov, self.width_px = float(given["half_fov"]), int(given["width_px"])
        if not 0 < self.half_fov < np.pi or self.width_px < 1:  # the mount's numbers (the config's are checked)
            raise ConfigError(
                f"sensor 'camera': robot '{hardware.name}' has a 'camera' mount with half_fov "
                f"{self.half_fov} rad and width_px {self.width_px}; need (0, pi) and at least 1"
            )
        self.pixel = 2 * self.half_fov / self.width_px
        self.spec = SensorSpec(
            self.name, 2 * len(self.colours), -self.half_fov, 1.0, "seen 0/1 per colour, then bearing rad"
        )

    def detect(self, world) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(seen bool[B, R, L], bearing [B, R, L] rad, distance [B, R, L] m)`` per landmark, noiseless."""
        landmarks = world.arena.landmarks  # [L, 3]
        cam = world.sensor_points(self.offset)[:, :, 0, :]  # [B, R, 2]
        rel = landmarks[None, None, :, :2] - cam[:, :, None, :]
        dist = np.hypot(rel[..., 0], rel[..., 1])
        bearing = np.arctan2(rel[..., 1], rel[..., 0]) - world.poses[..., 2][..., None]
        bearing = (bearing + np.pi) % (2 * np.pi) - np.pi
        span = 2 * np.arctan2(landmarks[:, 2] / 2, np.maximum(dist, 1e-9)) / self.pixel
        seen = (np.abs(bearing) <= self.half_fov) & (dist <= self.max_range) & (span >= self.min_pixels)
        if seen.any():
            idx = np.nonzero(seen)
            target = landmarks[idx[2], :2] - 0.01 * rel[idx] / dist[idx][:, None]  # stop 1 cm short
            seen[idx] = world.line_of_sight(cam[idx[0], idx[1]], target)
        column = np.clip(np.floor((bearing + self.half_fov) / self.pixel), 0, self.width_px - 1)
        return seen, (column + 0.5) * self.pixel - self.half_fov, dist

    def read(self, world) -> np.ndarray:
        self._mounted()
        seen, bearing, dist = self.detect(world)
        if self.bearing_noise > 0:
            bearing = bearing + self.bearing_noise * self._rng().standard_normal(bearing.shape)
        if self.miss > 0:
            seen &= self._rng().random(seen.shape) >= self.miss
        B, R = world.n_envs, world.n_robots
        n = len(self.colours)
        out = np.zeros((B, R, 2 * n), dtype=np.float32)
        colours = np.array(world.arena.landmark_colours)
        for c, colour in enumerate(self.colours):
            mine = colours == colour
            if not mine.any():
                continue
            d = np.where(seen[..., mine], dist[..., mine], np.inf)
            nearest = np.argmin(d, axis=-1)
            any_seen = np.isfinite(np.take_along_axis(d, nearest[..., None], -1))[..., 0]
            b = np.take_along_axis(bearing[..., mine], nearest[..., None], -1)[..., 0]
            out[..., c] = any_seen
            out[..., n + c] = np.where(any_seen, np.clip(b, -self.half_fov, self.half_fov), 0.0)
        return out
