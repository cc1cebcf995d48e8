"""The numbers of the real robots, each with its source. Everything in SI units (m, s, rad).

Sources (see ``../shared/reference/robots.md`` in the project notes, which cites the files):
- thesis: the thesis' section 1.3 and Attachment 1 ("Miniature Robots", "Velocity parameters of E-puck");
- Webots: cyberbotics/webots robot PROTO files (E-puck.proto, E-puckDistanceSensor.proto,
  E-puckGroundSensors.proto, Khepera1/2.proto, Pioneer2.proto, SickLms291.proto);
- Enki, KiKS: enki-community/enki robot models, puffnfresh/kiks-scilab Khepera_II.sci.
Only numbers are taken; the models that use them are this project's own.

Each robot's hardware description is data: ``EPUCK_MOUNTS``, ``KHEPERA_MOUNTS`` and ``PIONEER_MOUNTS``
map a sensor kind the robot physically has to a ``framework.interfaces.Mount`` (positions, directions,
kind-specific properties). The robot hands them, with its body, to whatever sensor it carries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from framework.interfaces import Mount


@dataclass(frozen=True)
class IRLayout:
    """Sensor poses in the robot frame (x forward, y left): positions (m) and directions (rad)."""

    positions: tuple[tuple[float, float], ...]
    directions_deg: tuple[float, ...]

    @property
    def offsets(self) -> np.ndarray:
        return np.array(self.positions, dtype=np.float64)

    @property
    def angles(self) -> np.ndarray:
        return np.deg2rad(np.array(self.directions_deg, dtype=np.float64))


@dataclass(frozen=True)
class ResponseTable:
    """A distance -> value curve: ``rows`` of (distance m, value, relative noise sigma), linearly
    interpolated; beyond the last distance the sensor sees nothing (value of the last row)."""

    rows: tuple[tuple[float, float, float], ...]
    max_value: float

    @property
    def max_range(self) -> float:
        return self.rows[-1][0]


# ----------------------------------------------------------------------------------------------- E-puck
EPUCK_RADIUS = 0.035  # thesis: "a diameter of 70 mm" (Attachment 1); Webots bounding r = 0.037
EPUCK_AXLE = 0.053  # thesis: "Distance between tires 5.3 cm" (Attachment 1 table)
EPUCK_WHEEL_RADIUS = 0.0205  # Webots docs/guide/epuck.md: wheel radius 20.5 mm
EPUCK_STEPS_PER_TURN = 1000  # thesis: the stepper "can divide a full rotation into a 1000 steps"
EPUCK_MAX_STEPS = 1000.0  # thesis: effectors accept [-1000, 1000]; 1000 steps/s = 12.8 cm/s (Attachment 1)
EPUCK_METRES_PER_STEP = 2 * math.pi * EPUCK_WHEEL_RADIUS / EPUCK_STEPS_PER_TURN  # 1000 steps/s -> 0.1288 m/s
EPUCK_MASS = 0.15  # Webots E-puck.proto v1 mass 0.15 kg (thesis says 50 g; Enki 152 g)

# Webots E-puck.proto ps0..ps7, (x, y) in cm converted to m, directions decoded from the rotations.
EPUCK_IR = IRLayout(
    positions=(
        (0.030, -0.010),
        (0.022, -0.025),
        (0.0, -0.031),
        (-0.030, -0.015),
        (-0.030, 0.015),
        (0.0, 0.031),
        (0.022, 0.025),
        (0.030, 0.010),
    ),
    directions_deg=(-17.2, -45.9, -90.0, -151.5, 151.2, 90.0, 45.8, 17.1),
)
# Webots E-puckDistanceSensor.proto lookupTable (distance m, value, relative noise). The last row
# (8 cm -> 0) is ours: the thesis says the sensors see a white paper up to about 8 cm.
EPUCK_IR_TABLE = ResponseTable(
    rows=(
        (0.0, 4095.0, 0.002),
        (0.005, 2133.33, 0.003),
        (0.01, 1465.73, 0.007),
        (0.015, 601.46, 0.0406),
        (0.02, 383.84, 0.01472),
        (0.03, 234.93, 0.0241),
        (0.04, 158.03, 0.0287),
        (0.05, 120.0, 0.04225),
        (0.06, 104.09, 0.03065),
        (0.07, 67.19, 0.04897),
        (0.08, 0.0, 0.04897),
    ),
    max_value=4095.0,  # thesis: "Sensors return values from interval [0, 4095]"
)
# Camera, thesis Attachment 1: 52 x 39 px; "a = 6 cm, b = 4.5 cm, c = 5.5 cm, alpha = 0.47 rad,
# beta = 0.7 rad". We read alpha as the half horizontal field of view (2 * 0.47 = 0.94 rad, close to
# 2 * atan(3 / 5.5) = 1.0 rad from a and c, and to Webots' fieldOfView 0.84). Mounted at the front,
# Webots E-puck.proto camera translation (3.0, 0, 2.8) cm.
EPUCK_CAMERA_WIDTH_PX = 52
EPUCK_CAMERA_HEIGHT_PX = 39
EPUCK_CAMERA_HALF_FOV = 0.47
EPUCK_CAMERA_OFFSET = (0.030, 0.0)
# Ground sensors, Webots E-puckGroundSensors.proto: three IR sensors pointing down, 1 cm apart laterally,
# at the front of the body (we put them at x = 3 cm).
EPUCK_GROUND_OFFSETS = ((0.030, 0.010), (0.030, 0.0), (0.030, -0.010))
# The E-puck's IR sensors also measure ambient light (passive mode). Their range for a bulb is our
# assumption: the Khepera's 20 cm (thesis section 1.5), nothing is measured for the E-puck.
EPUCK_LIGHT_RANGE = 0.20

# ---------------------------------------------------------------------------------------------- Khepera
KHEPERA_RADIUS = 0.035  # thesis: "a diameter of 70 mm" (section 1.3); KiKS: 70 mm for the Khepera II
KHEPERA_AXLE = 0.053  # KiKS Khepera_II.sci: axle 53 mm (Webots 52 mm, Enki 5.2 cm)
KHEPERA_WHEEL_RADIUS = 0.0075  # Webots Khepera1.proto: wheel r = 7.5 mm
KHEPERA_MASS = 0.08  # thesis: "a weight of 80 g"
# Motor units: K-Team's speed unit is encoder pulses per 10 ms, one pulse = 0.08 mm of wheel travel,
# i.e. 8 mm/s per unit (K-Team Khepera user manual; not in robots.md). The limit of +-127 units
# (about 1 m/s) matches Enki's Khepera maximum of 100 cm/s.
KHEPERA_METRES_PER_UNIT = 0.008
KHEPERA_MAX_UNITS = 127.0
# Webots Khepera1/2.proto directions +-85, +-45, 0, 0 (front pair offset +-7.5 mm) and two at 180 deg:
# "six on one side and two on other side" (thesis). Order as K-Team numbers them: left to right, then
# the back pair. The back pair's lateral offsets (+-1 cm) are our assumption.
_k = KHEPERA_RADIUS
KHEPERA_IR = IRLayout(
    positions=(
        (_k * math.cos(math.radians(85)), _k * math.sin(math.radians(85))),
        (_k * math.cos(math.radians(45)), _k * math.sin(math.radians(45))),
        (math.sqrt(_k**2 - 0.0075**2), 0.0075),
        (math.sqrt(_k**2 - 0.0075**2), -0.0075),
        (_k * math.cos(math.radians(-45)), _k * math.sin(math.radians(-45))),
        (_k * math.cos(math.radians(-85)), _k * math.sin(math.radians(-85))),
        (-math.sqrt(_k**2 - 0.01**2), -0.010),
        (-math.sqrt(_k**2 - 0.01**2), 0.010),
    ),
    directions_deg=(85.0, 45.0, 0.0, 0.0, -45.0, -85.0, 180.0, 180.0),
)
# Webots Khepera1.proto lookupTable [0 1023 0, 0.05 0 0.01]: linear from 1023 at contact to 0 at 5 cm
# (thesis: "a maximum distance of approximately 5 cm").
KHEPERA_IR_TABLE = ResponseTable(rows=((0.0, 1023.0, 0.01), (0.05, 0.0, 0.01)), max_value=1023.0)
# Passive (ambient light) mode: the same eight sensors. Thesis section 1.5: the bulb on the leader is at
# 3 cm height and "meaningful values could be measured up to 20 cm".
KHEPERA_LIGHT_RANGE = 0.20
KHEPERA_LIGHT_BULB_HEIGHT = 0.03
KHEPERA_GROUND_OFFSETS = ((0.0, 0.0),)  # thesis 1.5: one ground sensor, 1 inside the home area

# ------------------------------------------------------------------------------------------- Pioneer-2
PIONEER_RADIUS = 0.219  # Webots Pioneer2.proto bounding cylinder r = 0.219 m
PIONEER_AXLE = 0.3206  # Webots Pioneer2.proto: wheels at y = +-0.1603 m
PIONEER_WHEEL_RADIUS = 0.0825  # Webots Pioneer2.proto: wheel r = 0.0825 m
PIONEER_MASS = 9.0  # our assumption (a Pioneer 2-DX weighs about 9 kg; not in robots.md)
# Motor units: mm/s of wheel-surface speed, as the robot's own command protocol uses. The limit of
# 1200 mm/s is our assumption (not in robots.md; the Pioneer 2 is specified around 1.2-1.6 m/s).
PIONEER_METRES_PER_UNIT = 0.001
PIONEER_MAX_UNITS = 1200.0
# Webots SickLms291.proto / docs/sicklms291.md: 180 deg field of view, 180 beams by default, maxRange
# 80 m (thesis: "distance measurements over a 180 degree area up to 80 meters away"). Webots' noise
# default is 0; our default sigma of 1 cm is an assumption, configurable.
LASER_FOV_DEG = 180.0
LASER_BEAMS = 180
LASER_MAX_RANGE = 80.0
LASER_NOISE = 0.01

# ----------------------------------------------------------------------------- hardware descriptions
# What each robot hands to the sensors it carries (``Sensor.mount``): kind -> Mount. A kind missing
# here means the robot has no such hardware; a sensor of that kind then needs its positions explicitly.
_DOWN = "pointing down at the floor (direction unused)"

EPUCK_MOUNTS = {
    "ir": Mount(
        EPUCK_IR.positions,
        EPUCK_IR.angles,
        {"table": EPUCK_IR_TABLE},
        source="Webots E-puck.proto ps0..ps7, E-puckDistanceSensor.proto lookupTable",
    ),
    "light": Mount(
        EPUCK_IR.positions,
        EPUCK_IR.angles,
        {"range": EPUCK_LIGHT_RANGE},
        source="the IR sensors in passive mode; range: our assumption (the Khepera's)",
    ),
    "camera": Mount(
        (EPUCK_CAMERA_OFFSET,),
        (0.0,),
        {"half_fov": EPUCK_CAMERA_HALF_FOV, "width_px": EPUCK_CAMERA_WIDTH_PX, "height_px": EPUCK_CAMERA_HEIGHT_PX},
        source="thesis Attachment 1 (52 x 39 px, alpha = 0.47 rad); Webots E-puck.proto translation",
    ),
    "ground": Mount(
        EPUCK_GROUND_OFFSETS,
        (0.0,) * len(EPUCK_GROUND_OFFSETS),
        {},
        source=f"Webots E-puckGroundSensors.proto; {_DOWN}",
    ),
}

KHEPERA_MOUNTS = {
    "ir": Mount(
        KHEPERA_IR.positions,
        KHEPERA_IR.angles,
        {"table": KHEPERA_IR_TABLE},
        source="Webots Khepera1/2.proto directions and lookupTable; back pair offsets ours",
    ),
    "light": Mount(
        KHEPERA_IR.positions,
        KHEPERA_IR.angles,
        {"range": KHEPERA_LIGHT_RANGE},
        source="thesis section 1.5: the IR sensors in passive mode, ~20 cm",
    ),
    "ground": Mount(
        KHEPERA_GROUND_OFFSETS,
        (0.0,) * len(KHEPERA_GROUND_OFFSETS),
        {},
        source=f"thesis section 1.5: one ground sensor; {_DOWN}",
    ),
}

# The laser at the centre of the body, looking forward (our assumption; the real one sits on top).
PIONEER_LASER_OFFSET = (0.0, 0.0)
PIONEER_MOUNTS = {
    "laser": Mount(
        (PIONEER_LASER_OFFSET,),
        (0.0,),
        {"beams": LASER_BEAMS, "fov_deg": LASER_FOV_DEG, "max_range": LASER_MAX_RANGE},
        source="Webots SickLms291.proto (180 deg, 180 beams, 80 m); position ours",
    ),
}
