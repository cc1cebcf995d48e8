"""Inverse sensor models: what one reading of a range sensor says about the cells along its beams.

A reading becomes beams in the world frame (``Beams``): each starts at the sensor's position on the
robot, points along its direction, and is free up to ``free_to``; where the sensor saw something within
its useful range (``hit``), the cell at ``hit_range`` is occupied. Nothing is said beyond it. A reading
at the sensor's maximum (it saw nothing) or beyond ``useful_range`` frees the cells only up to the
useful range and marks none occupied: far readings of a real sensor are the least trustworthy.

Two models, chosen by the sensor's kind (``beam_model``):

- the laser (``plugins.sensors.laser``): each value is a range in metres, one beam per value;
- the IR proximity sensors (``plugins.sensors.ir``): each value is turned back into a distance through
  the sensor's own response table (the noiseless curve, which falls monotonically with distance). A
  sensor sees a cone of ``rays_per_sensor`` rays and reports the nearest hit, so every ray of the cone
  was clear up to that distance and the obstacle lies somewhere on the arc at it: all the cone's rays
  are free up to the distance and end in an occupied cell (the arc model of sonar mapping, Elfes 1989).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from framework.errors import ConfigError


@dataclass
class Beams:
    """``N`` beams in the world frame (m): origins ``ox, oy``, unit directions ``dx, dy``, free up to
    ``free_to``; ``hit`` marks the beams whose cell at ``hit_range`` is occupied."""

    ox: np.ndarray
    oy: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    free_to: np.ndarray
    hit: np.ndarray
    hit_range: np.ndarray


class BeamModel:
    """Rays at ``offsets [K, 2]`` (robot frame, m) along ``angles [K]`` (rad), ``group`` consecutive rays
    per reading channel; readings at or beyond ``max_range`` saw nothing."""

    def __init__(self, offsets: np.ndarray, angles: np.ndarray, group: int, max_range: float, useful_range: float):
        self.offsets = np.asarray(offsets, dtype=np.float64).reshape(-1, 2)
        self.angles = np.asarray(angles, dtype=np.float64).reshape(-1)
        self.group = int(group)
        self.max_range = float(max_range)
        self.useful_range = min(float(useful_range), self.max_range)

    def distances(self, reading: np.ndarray) -> np.ndarray:
        """Reading values ``[..., C]`` -> distances (m) along each channel."""
        return np.asarray(reading, dtype=np.float64)

    def beams(self, poses: np.ndarray, reading: np.ndarray) -> Beams:
        """The beams of ``reading [B, R, C]`` taken at the true ``poses [B, R, 3]`` (mapping with known poses)."""
        d = np.repeat(self.distances(reading), self.group, axis=-1).reshape(-1, len(self.angles))  # [B*R, K]
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])
        ox = poses[:, 0:1] + self.offsets[:, 0] * c - self.offsets[:, 1] * s
        oy = poses[:, 1:2] + self.offsets[:, 0] * s + self.offsets[:, 1] * c
        heading = poses[:, 2:3] + self.angles
        saw = (d < self.max_range) & (d < self.useful_range)
        return Beams(
            ox.reshape(-1),
            oy.reshape(-1),
            np.cos(heading).reshape(-1),
            np.sin(heading).reshape(-1),
            np.minimum(d, self.useful_range).reshape(-1),
            saw.reshape(-1),
            d.reshape(-1),
        )


class IRModel(BeamModel):
    """IR values back to distances through the response table ``distances [M]`` -> ``values [M]``."""

    def __init__(self, sensor, useful_range: float):
        values, distances = np.asarray(sensor.values, np.float64), np.asarray(sensor.distances, np.float64)
        if (np.diff(values) >= 0).any():
            raise ConfigError(
                f"mapper: the IR response table of sensor '{sensor.name}' does not fall with distance "
                f"(values {values.tolist()}); its readings cannot be turned back into distances"
            )
        super().__init__(sensor.ray_offsets, sensor.ray_angles, sensor.n_rays, sensor.max_range, useful_range)
        self.table_values, self.table_distances = values[::-1], distances[::-1]

    def distances(self, reading: np.ndarray) -> np.ndarray:
        value = np.asarray(reading, dtype=np.float64)
        d = np.interp(value, self.table_values, self.table_distances)
        return np.where(value <= 0, self.max_range, d)


class LaserModel(BeamModel):
    """Laser ranges (m), one beam per value."""

    def __init__(self, sensor, useful_range: float):
        super().__init__(sensor.offsets, sensor.angles, 1, sensor.max_range, useful_range)


MODELS = {"ir_proximity": IRModel, "laser": LaserModel}


def beam_model(sensor, useful_range: float | None) -> BeamModel:
    """The inverse model of a mounted sensor; ``useful_range`` None: the sensor's own maximum range."""
    model = MODELS.get(getattr(sensor, "name", None))
    if model is None:
        raise ConfigError(
            f"mapper: sensor '{getattr(sensor, 'name', type(sensor).__name__)}' has no inverse sensor "
            f"model; mapping reads one of: {', '.join(MODELS)}"
        )
    return model(sensor, sensor.max_range if useful_range is None else useful_range)
