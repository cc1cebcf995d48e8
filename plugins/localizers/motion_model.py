"""The odometry motion model of Thrun, Burgard and Fox (Probabilistic Robotics, Table 5.6), with the
reversing fix.

An odometry increment ``(d_forward, d_left, d_theta)`` (robot frame of the previous pose, what
``plugins/sensors/odometry.py`` reads) is decomposed into a first rotation, a translation and a
second rotation; each gets Gaussian noise whose variance grows with the motion:

    var(rot1)  = alpha1 rot1^2 + alpha2 trans^2
    var(trans) = alpha3 trans^2 + alpha4 (rot1^2 + rot2^2)
    var(rot2)  = alpha1 rot2^2 + alpha2 trans^2

Reversing: the textbook takes ``rot1 = atan2(d_left, d_forward)``, which is about pi for a robot
backing up, so alpha1 smears every backwards step over a half circle. Here a backwards step is a
negative translation along the heading (``rot1`` small again), so reversing has the noise of the same
motion forwards; without that, bumper-only MCL was measured at four times the dead-reckoning error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from framework.errors import ConfigError


def wrap(angle):
    """Angles in [-pi, pi)."""
    return (angle + np.pi) % (2 * np.pi) - np.pi


@dataclass(frozen=True)
class Motion:
    """One odometry increment as ``rot1, trans, rot2`` (rad, m signed, rad) and their noise sigmas."""

    rot1: float
    trans: float
    rot2: float
    sigmas: tuple[float, float, float]


ALPHAS = ("alpha1", "alpha2", "alpha3", "alpha4")


def check_alphas(config) -> None:
    """For a localizer schema's ``__post_init__``: its ``alpha1..alpha4`` finite and non-negative,
    ``ConfigError("alpha<i>: ...")`` naming the first that is not."""
    for name in ALPHAS:
        value = getattr(config, name)
        if not (value >= 0 and math.isfinite(value)):
            raise ConfigError(f"{name}: must be finite and >= 0, got {value}")


class OdometryMotionModel:
    """``alphas`` = (alpha1, alpha2, alpha3, alpha4) as in Probabilistic Robotics (rad^2/rad^2, rad^2/m^2,
    m^2/m^2, m^2/rad^2). A localizer's schema checks them (``check_alphas``); the check here is for a model
    built from other numbers."""

    def __init__(self, alpha1: float, alpha2: float, alpha3: float, alpha4: float, where: str = "localizer"):
        self.alphas = (float(alpha1), float(alpha2), float(alpha3), float(alpha4))
        if any(not (a >= 0 and math.isfinite(a)) for a in self.alphas):
            raise ConfigError(f"{where}: alpha1..alpha4 must be finite and non-negative, got {list(self.alphas)}")

    def decompose(self, odometry: np.ndarray) -> Motion:
        d_forward, d_left, d_theta = (float(v) for v in np.asarray(odometry, dtype=np.float64).reshape(3))
        trans = math.hypot(d_forward, d_left)
        if trans < 1e-12:
            rot1, trans = 0.0, 0.0
        elif d_forward < 0:  # backing up: a negative translation, not a half turn
            rot1, trans = math.atan2(-d_left, -d_forward), -trans
        else:
            rot1 = math.atan2(d_left, d_forward)
        rot2 = float(wrap(d_theta - rot1))
        a1, a2, a3, a4 = self.alphas
        sigmas = (
            math.sqrt(a1 * rot1**2 + a2 * trans**2),
            math.sqrt(a3 * trans**2 + a4 * (rot1**2 + rot2**2)),
            math.sqrt(a1 * rot2**2 + a2 * trans**2),
        )
        return Motion(rot1, trans, rot2, sigmas)

    @staticmethod
    def sample(particles: np.ndarray, motion: Motion, noise: np.ndarray) -> None:
        """Move ``particles[M, 3]`` in place by ``motion`` with standard-normal ``noise[M, 3]``."""
        rot1 = motion.rot1 + motion.sigmas[0] * noise[:, 0]
        trans = motion.trans + motion.sigmas[1] * noise[:, 1]
        rot2 = motion.rot2 + motion.sigmas[2] * noise[:, 2]
        heading = particles[:, 2] + rot1
        particles[:, 0] += trans * np.cos(heading)
        particles[:, 1] += trans * np.sin(heading)
        particles[:, 2] = wrap(heading + rot2)
