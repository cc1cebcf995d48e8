"""Default layers of the navigation stack."""

from __future__ import annotations

import numpy as np

from plugins.robots.hardware import LASER_BEAMS, LASER_FOV_DEG


def front_sectors(
    beams: int = LASER_BEAMS, fov_deg: float = LASER_FOV_DEG, half_arc_deg: float = 36.0, sectors: int = 4
) -> list:
    """Beam indices of ``sectors`` equal sectors over the front ``+-half_arc_deg`` of a right-to-left scan
    (the Pioneer's SICK laser by default)."""
    angles = np.linspace(-fov_deg / 2, fov_deg / 2, beams)
    front = np.flatnonzero(np.abs(angles) <= half_arc_deg)
    return [g.tolist() for g in np.array_split(front, sectors)]


# The Pioneer's reactive layer: a Braitenberg vehicle on the laser's front +-36 degrees only (4 sectors,
# right to left). It takes over when something is within 0.45 m of the laser there (closeness
# 1 - 0.45 / 1.0 = 0.55). Not the side beams: the planner keeps the body 0.3 m from mapped walls, so
# in a doorway the sides read ~0.3-0.4 m, and a layer that took over on them fought the plan (measured:
# in Willow it rocked the robot left and right against a wall corner, wheels turning, for 400 s). The front arc is
# what the body sweeps: a point 0.22 m (the radius) aside at 36 degrees is 0.38 m away. Low forward
# bias, so near an obstacle it mostly turns; the near-left sector turns it right harder than the
# near-right one turns it left, so a wall dead ahead is never a tie.
LASER_AVOIDANCE = {
    "plugin": "avoid_obstacles",
    "sensor": "laser",
    "threshold": 0.55,
    "controller": {
        "plugin": "braitenberg",
        "weights_left": [-0.3, -0.7, 0.6, 0.3],
        "weights_right": [0.3, 0.5, -0.7, -0.3],
        "bias": [0.15, 0.15],
        "input_scale": 1.0,
    },
    "preprocess": [
        {"plugin": "proximity", "range": 1.0},
        {"plugin": "pairing", "groups": front_sectors(), "reduce": "max"},
    ],
}
