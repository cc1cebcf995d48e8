"""Recovery of the navigation stack: backing off from what is about to be hit."""

from __future__ import annotations

import numpy as np


class BackOff:
    """The stuck detector: when the laser sees something where the body is about to go (within
    ``distance`` m ahead of the bumper and across the body's width) or touching its side, the robot
    reverses for ``steps`` steps, turning its front towards the side with more room, whatever the
    layers propose. A robot pushing against a wall is the worst case for MCL: the wheels turn, the
    odometry reports motion that did not happen."""

    REVERSE, TURN = 0.2, 0.15  # fractions of the maximum wheel speed

    def __init__(self, laser, radius: float, distance: float, steps: int):
        angles = np.asarray(laser.angles, dtype=np.float64)
        self.cos, self.sin, self.left = np.cos(angles), np.sin(angles), angles > 0
        self.radius, self.distance, self.steps = float(radius), float(distance), int(steps)
        self.remaining, self.turn, self.count = 0, 0.0, 0

    def blocked(self, ranges: np.ndarray) -> bool:
        forward, lateral = ranges * self.cos, np.abs(ranges * self.sin)
        ahead = (forward > 0) & (forward < self.radius + self.distance) & (lateral < self.radius + 0.02)
        return bool(ahead.any() or ranges.min() < self.radius + 0.02)

    def command(self, ranges: np.ndarray, proposed: np.ndarray) -> np.ndarray:
        ranges = np.asarray(ranges, dtype=np.float64)
        if self.remaining == 0 and self.steps > 0 and self.blocked(ranges):
            self.remaining, self.count = self.steps, self.count + 1
            room_left = ranges[self.left].mean() > ranges[~self.left].mean()
            self.turn = self.TURN if room_left else -self.TURN  # right wheel faster reversing: the front turns left
        if self.remaining == 0:
            return proposed
        self.remaining -= 1
        return np.array([-self.REVERSE - self.turn, -self.REVERSE + self.turn])


def back_off_for(robot, world, distance: float, steps: int) -> BackOff | None:
    """The robot's ``BackOff`` on its laser; None without a laser or with ``steps`` 0."""
    laser = robot.sensors.get("laser")
    return BackOff(laser, world.robot_radius, distance, steps) if laser is not None and steps > 0 else None
