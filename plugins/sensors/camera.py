"""The E-puck camera as a landmark detector: for each colour, whether a landmark of it is seen and at
what bearing. No distance (thesis section 2.5: it "turned out not to be reliable").

Geometry (thesis Attachment 1): ``width_px`` columns over a horizontal field of view of
``2 * half_fov``. A landmark is seen when its centre is inside the field of view, nothing static is
between the camera and it, it is within ``max_range`` and it spans at least ``min_pixels`` columns (a
5 cm landmark spans 2 px up to about 1.4 m). Its bearing is the centre of the pixel column it falls in,
plus Gaussian ``bearing_noise`` (rad); a seen landmark is missed with ``miss_probability``.

Channels: ``[seen_red, seen_green, seen_blue, bearing_red, bearing_green, bearing_blue]`` (for the
configured ``colours``); bearing in rad, counter-clockwise positive, 0 where nothing is seen. Of several
landmarks of one colour, the nearest seen one counts.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import Sensor, SensorSpec
from plugins.robots import hardware as hw
from plugins.sensors.base import NoisySensor

LAYOUTS = {"epuck": (hw.EPUCK_CAMERA_OFFSET, hw.EPUCK_CAMERA_HALF_FOV, hw.EPUCK_CAMERA_WIDTH_PX)}


@dataclass
class CameraConfig:
    preset: str = ""
    colours: list[str] = field(default_factory=lambda: ["red", "green", "blue"])
    bearing_noise: float = 0.02   # rad
    miss_probability: float = 0.0
    max_range: float = 1.5        # m
    min_pixels: float = 2.0


class Camera(NoisySensor, Sensor):
    """Landmark detector on the E-puck camera: per colour, seen (0/1) and bearing (rad)."""

    def __init__(self, preset: str = "epuck", colours=("red", "green", "blue"), bearing_noise: float = 0.02,
                 miss_probability: float = 0.0, max_range: float = 1.5, min_pixels: float = 2.0):
        if preset not in LAYOUTS:
            raise ConfigError(f"sensor 'camera': no preset '{preset}'; presets: {', '.join(LAYOUTS)}")
        offset, self.half_fov, self.width_px = LAYOUTS[preset]
        self.offset = np.asarray([offset], dtype=np.float64)
        self.colours = list(colours)
        self.bearing_noise, self.miss = float(bearing_noise), float(miss_probability)
        self.max_range, self.min_pixels = float(max_range), float(min_pixels)
        self.pixel = 2 * self.half_fov / self.width_px
        n = len(self.colours)
        self.spec = SensorSpec("camera", 2 * n, -self.half_fov, 1.0, "seen 0/1 per colour, then bearing rad")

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
        seen, bearing, dist = self.detect(world)
        rng = self._rng()
        if self.bearing_noise > 0:
            bearing = bearing + self.bearing_noise * rng.standard_normal(bearing.shape)
        if self.miss > 0:
            seen &= rng.random(seen.shape) >= self.miss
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
