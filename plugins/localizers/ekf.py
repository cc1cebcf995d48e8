"""EKF localization with landmark bearings (Probabilistic Robotics, Table 7.2, known correspondences by
colour), on filterpy's ``ExtendedKalmanFilter``: the baseline for Monte-Carlo localization.

The state is the pose ``(x, y, theta)`` with a Gaussian belief. ``predict`` moves the mean by the
odometry and adds the motion model's noise (``motion_model``'s rot1/trans/rot2 variances, mapped
through the motion's Jacobian); ``update`` takes each seen landmark's bearing from the camera (colour
gives the correspondence; of several landmarks of one colour the one with the smallest Mahalanobis
distance) and skips a bearing whose innovation is beyond ``gate`` standard deviations.

An EKF cannot do global localization: its belief is one Gaussian, and a bearing linearised around a
wrong mean pulls it the wrong way. ``reset(pose=None)`` therefore starts at the arena's centre with a
huge covariance (the arena's width and height, pi: an "I do not know"), which is wider than any
belief at a known pose, but a run that starts there rarely converges; Table 2.1's EKF starts at the
true pose. The IR bumpers are not used: a contact is a binary, strongly non-linear reading.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from framework.errors import ComponentError, ConfigError
from framework.interfaces import Localizer
from framework.schema import bounded
from plugins.localizers.motion_model import OdometryMotionModel, check_alphas, wrap


@dataclass
class EKFConfig:
    alpha1: float = bounded(0.1, ge=0)  # the motion model's noise, as MCL's (plugins/localizers/mcl.py)
    alpha2: float = bounded(0.3, ge=0)
    alpha3: float = bounded(0.02, ge=0)
    alpha4: float = bounded(0.0001, ge=0)
    sensor: str = "camera"  # the landmark detector's name in robot.sensors
    sigma: float = bounded(0.05, gt=0)  # rad, bearing noise
    gate: float = bounded(3.0, gt=0)  # skip a bearing whose innovation exceeds this many standard deviations
    init_sigma: list[float] = bounded(factory=lambda: [0.005, 0.005, 0.02], ge=0)  # m, m, rad at a known pose

    def __post_init__(self):
        check_alphas(self)
        if len(self.init_sigma) != 3:
            raise ConfigError(f"init_sigma: three values (m, m, rad), got {list(self.init_sigma)}")


@functools.cache
def _odometry_ekf() -> type:
    """filterpy's EKF with the odometry motion as its (non-linear) state transition; defined on first use,
    since importing filterpy (scipy.stats) takes a second that every ``embodied`` start would pay."""
    from filterpy.kalman import ExtendedKalmanFilter

    class OdometryEKF(ExtendedKalmanFilter):
        def predict_x(self, u=0):
            rot1, trans, rot2 = u
            heading = self.x[2, 0] + rot1
            self.x = self.x + np.array([[trans * math.cos(heading)], [trans * math.sin(heading)], [rot1 + rot2]])
            self.x[2, 0] = wrap(self.x[2, 0])

    return OdometryEKF


def _angle_residual(a, b):
    return wrap(np.asarray(a) - np.asarray(b))


class EKFLocalizer(Localizer):
    """A Gaussian pose belief corrected by bearings to the arena's coloured landmarks."""

    def __init__(self, config: EKFConfig, *, world, robot):
        sensor = config.sensor
        if sensor not in robot.sensors:
            raise ConfigError(
                f"localizer.sensor: the robot has no sensor '{sensor}' (its sensors: {', '.join(robot.sensors)})"
            )
        camera = robot.sensors[sensor]
        if not hasattr(camera, "colours") or not hasattr(camera, "offset"):
            raise ConfigError(f"localizer.sensor: '{sensor}' is not a landmark camera (no colours and offset)")
        self.motion = OdometryMotionModel(config.alpha1, config.alpha2, config.alpha3, config.alpha4, "localizer 'ekf'")
        self.sensor, self.sigma, self.gate = sensor, float(config.sigma), float(config.gate)
        self.colours, self.offset = list(camera.colours), np.asarray(camera.offset, dtype=np.float64).reshape(2)
        arena = world.arena
        self.landmarks = {
            k: arena.landmarks[[i for i, c in enumerate(arena.landmark_colours) if c == colour], :2]
            for k, colour in enumerate(self.colours)
        }
        x0, y0, x1, y1 = arena.bounds
        self.centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2, 0.0])
        self.global_sigma = np.array([x1 - x0, y1 - y0, math.pi])
        self.init_sigma = np.asarray(config.init_sigma, dtype=np.float64)
        self.kf = _odometry_ekf()(dim_x=3, dim_z=1)
        self.kf.R = np.array([[self.sigma**2]])
        self.reset(None)

    def reset(self, rng: np.random.Generator | None, pose: np.ndarray | None = None) -> None:
        """Start at ``pose`` (``init_sigma``) or, for None, at the arena's centre with a huge covariance;
        the EKF draws no random numbers, so ``rng`` is not used."""
        mean, sigma = (
            (self.centre, self.global_sigma)
            if pose is None
            else (np.asarray(pose, dtype=np.float64).reshape(3), self.init_sigma)
        )
        self.kf.x = mean.reshape(3, 1).copy()
        self.kf.P = np.diag(sigma**2)

    def estimate(self) -> tuple[np.ndarray, np.ndarray]:
        return self.kf.x[:, 0].copy(), (self.kf.P + self.kf.P.T) / 2

    def predict(self, odometry: np.ndarray) -> None:
        m = self.motion.decompose(odometry)
        heading = self.kf.x[2, 0] + m.rot1
        c, s = math.cos(heading), math.sin(heading)
        self.kf.F = np.array([[1.0, 0.0, -m.trans * s], [0.0, 1.0, m.trans * c], [0.0, 0.0, 1.0]])
        V = np.array([[-m.trans * s, c, 0.0], [m.trans * c, s, 0.0], [1.0, 0.0, 1.0]])  # d pose / d (rot1, trans, rot2)
        self.kf.Q = V @ np.diag(np.square(m.sigmas)) @ V.T
        self.kf.predict(u=(m.rot1, m.trans, m.rot2))

    def _camera(self, x: np.ndarray) -> tuple[float, float, float, float]:
        c, s = math.cos(x[2, 0]), math.sin(x[2, 0])
        ox, oy = self.offset
        return x[0, 0] + c * ox - s * oy, x[1, 0] + s * ox + c * oy, -s * ox - c * oy, c * ox - s * oy

    def _bearing(self, x: np.ndarray, landmark: np.ndarray) -> np.ndarray:
        cx, cy, _, _ = self._camera(x)
        return np.array([[wrap(math.atan2(landmark[1] - cy, landmark[0] - cx) - x[2, 0])]])

    def _jacobian(self, x: np.ndarray, landmark: np.ndarray) -> np.ndarray:
        cx, cy, dcx, dcy = self._camera(x)  # dcx, dcy: d camera position / d theta
        dx, dy = landmark[0] - cx, landmark[1] - cy
        q = dx * dx + dy * dy
        return np.array([[dy / q, -dx / q, (dy * dcx - dx * dcy) / q - 1.0]])

    def update(self, observation: Mapping[str, Any]) -> None:
        """Correct by the bearings in ``observation[sensor]`` (skipped when the camera is not in it)."""
        if not isinstance(observation, Mapping):
            raise ComponentError(
                f"localizer 'ekf': update takes a mapping sensor name -> reading, got {type(observation).__name__}"
            )
        reading = observation.get(self.sensor)
        if reading is None:
            return
        reading = np.asarray(reading, dtype=np.float64).reshape(-1)
        n = len(self.colours)
        for k in np.flatnonzero(reading[:n] > 0.5):
            z = reading[n + k]
            best, best_distance = None, self.gate**2
            for landmark in self.landmarks[k]:
                H = self._jacobian(self.kf.x, landmark)
                innovation = float(wrap(z - self._bearing(self.kf.x, landmark)[0, 0]))
                distance = innovation**2 / float((H @ self.kf.P @ H.T + self.kf.R)[0, 0])
                if distance <= best_distance:
                    best, best_distance = landmark, distance
            if best is not None:
                self.kf.update(
                    np.array([[z]]),
                    self._jacobian,
                    self._bearing,
                    args=(best,),
                    hx_args=(best,),
                    residual=_angle_residual,
                )
                self.kf.x[2, 0] = wrap(self.kf.x[2, 0])
