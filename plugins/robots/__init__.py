"""Robot plugins: the E-puck, the Khepera and the Pioneer-2 with their real dimensions.

Numbers and their sources are in ``plugins.robots.hardware``; each robot's default sensors are in its
``conf/robot/<name>.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

from framework.hookspecs import hookimpl
from plugins.robots import hardware as hw
from plugins.robots.robot import DifferentialRobot


class EPuck(DifferentialRobot):
    """E-puck: 70 mm, 53 mm axle, wheels in steps/s (+-1000, 1000 per turn), 8 IR, camera, ground."""

    model = "epuck"
    supported = ("ir_proximity", "light", "camera", "ground", "odometry")


class Khepera(DifferentialRobot):
    """Khepera: 70 mm, 8 IR (active and passive light), ground sensor, optional light bulb on a robot."""

    model = "khepera"
    supported = ("ir_proximity", "light", "ground", "odometry")


class Pioneer2(DifferentialRobot):
    """Pioneer-2: 0.44 m body, wheel encoders, SICK LMS laser (180 deg, 80 m)."""

    model = "pioneer2"
    supported = ("laser", "odometry")


@dataclass
class EPuckConfig:
    radius: float = hw.EPUCK_RADIUS
    axle: float = hw.EPUCK_AXLE
    wheel_radius: float = hw.EPUCK_WHEEL_RADIUS
    max_wheel_speed: float = hw.EPUCK_MAX_STEPS
    metres_per_unit: float = hw.EPUCK_METRES_PER_STEP
    motor_units: str = "steps/s"
    mass: float = hw.EPUCK_MASS
    motor_noise: float = 0.0
    sensors: dict[str, Any] = field(default_factory=lambda: {"ir": {"plugin": "ir_proximity"}})
    light_bulb: Optional[list[int]] = None


@dataclass
class KheperaConfig:
    radius: float = hw.KHEPERA_RADIUS
    axle: float = hw.KHEPERA_AXLE
    wheel_radius: float = hw.KHEPERA_WHEEL_RADIUS
    max_wheel_speed: float = hw.KHEPERA_MAX_UNITS
    metres_per_unit: float = hw.KHEPERA_METRES_PER_UNIT
    motor_units: str = "pulses/10ms"
    mass: float = hw.KHEPERA_MASS
    motor_noise: float = 0.0
    sensors: dict[str, Any] = field(default_factory=lambda: {"ir": {"plugin": "ir_proximity"}})
    light_bulb: Optional[list[int]] = None  # robot indices (in each episode) carrying the bulb (thesis 1.5: [0])


@dataclass
class Pioneer2Config:
    radius: float = hw.PIONEER_RADIUS
    axle: float = hw.PIONEER_AXLE
    wheel_radius: float = hw.PIONEER_WHEEL_RADIUS
    max_wheel_speed: float = hw.PIONEER_MAX_UNITS
    metres_per_unit: float = hw.PIONEER_METRES_PER_UNIT
    motor_units: str = "mm/s"
    mass: float = hw.PIONEER_MASS
    motor_noise: float = 0.0
    sensors: dict[str, Any] = field(default_factory=lambda: {"laser": {"plugin": "laser"}})
    light_bulb: Optional[list[int]] = None


@hookimpl
def register_components(register):
    register("robot", "epuck", EPuck, EPuckConfig)
    register("robot", "khepera", Khepera, KheperaConfig)
    register("robot", "pioneer2", Pioneer2, Pioneer2Config)
