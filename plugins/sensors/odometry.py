"""Wheel odometry: encoder increments with a systematic and a random error, and dead reckoning.

The encoders count what the wheels turned (``world.odometer``). The robot's software assumes nominal
wheel diameters; if the real ones differ (``diameter_mismatch`` = relative difference, right bigger
than left for positive values), each measured increment is off by a fixed factor: the systematic drift
of thesis Fig. 2.2. On top, every increment gets Gaussian noise with variance ``random_error^2 * |ds|``
(m), the random error that grows with the distance. ``axle_error`` is the relative error of the
assumed axle length (the robot's body's, taken at ``mount``).

``read`` returns the motion since the previous read in the robot frame of the previous pose:
``(d_forward m, d_left m, d_theta rad)`` (what ``Localizer.predict`` takes), and ``estimate``
``[B, R, 3]`` holds the dead-reckoned pose (thesis eq. 2.1), started at the true pose of the first read.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from framework.interfaces import RobotHardware, SensorSpec
from framework.schema import bounded
from plugins.sensors.base import MountedSensor


@dataclass
class OdometryConfig:
    diameter_mismatch: float = bounded(0.0, gt=-2, lt=2)  # relative; e.g. 0.01 = right wheel 1 % bigger than left
    random_error: float = bounded(0.0, ge=0)  # sqrt(m): sigma of an increment ds is random_error * sqrt(|ds|)
    axle_error: float = bounded(0.0, gt=-1)  # relative error of the axle length used for dead reckoning


class Odometry(MountedSensor):
    """Wheel encoders: motion increments (forward, left, turn) since the last read and a dead-reckoned pose."""

    name = "odometry"

    def __init__(self, config: OdometryConfig):
        mismatch = config.diameter_mismatch
        self.scale = np.array([1.0 - mismatch / 2, 1.0 + mismatch / 2])
        self.random_error, self.axle_error = float(config.random_error), float(config.axle_error)
        self._last = None
        self.estimate = None

    def _mount(self, hardware: RobotHardware) -> None:
        self.axle = float(hardware.body.axle)  # every differential-drive body has wheel encoders
        self.spec = SensorSpec(self.name, 3, -np.inf, np.inf, "m, m, rad")

    def reset(self, rng: np.random.Generator) -> None:
        super().reset(rng)
        self._last = None
        self.estimate = None

    def read(self, world) -> np.ndarray:
        self._mounted()
        travel = world.odometer
        # (re)start: first read, a new world, or a world reset since the last read (its odometer is back
        # to exactly zero). Not "every count went down": that is also a robot driving backwards.
        if self._last is None or self._last.shape != travel.shape or (not travel.any() and self._last.any()):
            self._last = travel.copy()
            self.estimate = np.asarray(world.poses, dtype=np.float64).copy()
        ds_wheels = (travel - self._last) * self.scale
        self._last = travel.copy()
        if self.random_error > 0:
            ds_wheels = ds_wheels + self.random_error * np.sqrt(np.abs(ds_wheels)) * self._rng().standard_normal(
                ds_wheels.shape
            )
        axle = self.axle * (1.0 + self.axle_error)
        ds = 0.5 * (ds_wheels[..., 0] + ds_wheels[..., 1])
        dth = (ds_wheels[..., 1] - ds_wheels[..., 0]) / axle
        th = self.estimate[..., 2]
        self.estimate[..., 0] += ds * np.cos(th + dth / 2)
        self.estimate[..., 1] += ds * np.sin(th + dth / 2)
        self.estimate[..., 2] = (th + dth + np.pi) % (2 * np.pi) - np.pi
        return np.stack([ds * np.cos(dth / 2), ds * np.sin(dth / 2), dth], axis=-1).astype(np.float32)
