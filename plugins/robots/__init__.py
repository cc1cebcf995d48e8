"""Robot plugins: the E-puck, the Khepera and the Pioneer-2 with their real dimensions.

Numbers and their sources are in ``plugins.robots.hardware``, the mounts (where each kind of sensor
sits, with its robot-specific numbers) included; each robot's default sensors are in its schema.
Any registered sensor can be added by config alone (``+robot.sensors.compass={plugin: compass}``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

from framework.build import component_field
from framework.hookspecs import hookimpl
from framework.interfaces import RobotHardware
from framework.schema import bounded
from plugins.robots import hardware as hw
from plugins.robots.robot import DifferentialRobot


class EPuck(DifferentialRobot):
    """E-puck: 70 mm, 53 mm axle, wheels in steps/s (+-1000, 1000 per turn), 8 IR, camera, ground."""

    model = "epuck"
    mounts = hw.EPUCK_MOUNTS


class Khepera(DifferentialRobot):
    """Khepera: 70 mm, 8 IR (active and passive light), ground sensor, optional light bulb on a robot."""

    model = "khepera"
    mounts = hw.KHEPERA_MOUNTS


class Pioneer2(DifferentialRobot):
    """Pioneer-2: 0.44 m body, wheel encoders, SICK LMS laser (180 deg, 80 m)."""

    model = "pioneer2"
    mounts = hw.PIONEER_MOUNTS


def _sensors(*names: tuple[str, str]):
    return component_field("sensor", default_factory=lambda: {name: {"plugin": plugin} for name, plugin in names})


# Every robot's body: radius, axle, wheel radius, speed limit, motor unit and mass positive, the
# motor noise a fraction below 1, the bulb on robots 0, 1, ... (the world checks them against its robots).


@dataclass
class EPuckConfig:
    radius: float = bounded(hw.EPUCK_RADIUS, gt=0)
    axle: float = bounded(hw.EPUCK_AXLE, gt=0)
    wheel_radius: float = bounded(hw.EPUCK_WHEEL_RADIUS, gt=0)
    max_wheel_speed: float = bounded(hw.EPUCK_MAX_STEPS, gt=0)
    metres_per_unit: float = bounded(hw.EPUCK_METRES_PER_STEP, gt=0)
    motor_units: str = "steps/s"
    mass: float = bounded(hw.EPUCK_MASS, gt=0)
    motor_noise: float = bounded(0.0, ge=0, lt=1)  # Enki models +-5 % uniform motor noise; set 0.05 for it
    # 8 IR (0..4095, ~8 cm), the camera as a landmark detector, wheel encoders; the ground sensors are
    # optional: robot.sensors.ground={plugin:ground}
    sensors: dict[str, Any] = _sensors(("ir", "ir_proximity"), ("camera", "camera"), ("odometry", "odometry"))
    light_bulb: Optional[list[int]] = bounded(None, ge=0)


@dataclass
class KheperaConfig:
    radius: float = bounded(hw.KHEPERA_RADIUS, gt=0)
    axle: float = bounded(hw.KHEPERA_AXLE, gt=0)
    wheel_radius: float = bounded(hw.KHEPERA_WHEEL_RADIUS, gt=0)
    max_wheel_speed: float = bounded(hw.KHEPERA_MAX_UNITS, gt=0)
    metres_per_unit: float = bounded(hw.KHEPERA_METRES_PER_UNIT, gt=0)
    motor_units: str = "pulses/10ms"
    mass: float = bounded(hw.KHEPERA_MASS, gt=0)
    motor_noise: float = bounded(0.0, ge=0, lt=1)
    # active IR (0..1023, linear to 0 at 5 cm), the same sensors in passive mode (light from bulbs,
    # ~20 cm), the ground sensor (1 inside a floor zone, the home area)
    sensors: dict[str, Any] = _sensors(("ir", "ir_proximity"), ("light", "light"), ("ground", "ground"))
    light_bulb: Optional[list[int]] = bounded(None, ge=0)  # robot indices (in each episode) carrying the bulb
    # (thesis 1.5: [0])


@dataclass
class Pioneer2Config:
    radius: float = bounded(hw.PIONEER_RADIUS, gt=0)
    axle: float = bounded(hw.PIONEER_AXLE, gt=0)
    wheel_radius: float = bounded(hw.PIONEER_WHEEL_RADIUS, gt=0)
    max_wheel_speed: float = bounded(hw.PIONEER_MAX_UNITS, gt=0)
    metres_per_unit: float = bounded(hw.PIONEER_METRES_PER_UNIT, gt=0)
    motor_units: str = "mm/s"
    mass: float = bounded(hw.PIONEER_MASS, gt=0)
    motor_noise: float = bounded(0.0, ge=0, lt=1)
    sensors: dict[str, Any] = _sensors(("laser", "laser"), ("odometry", "odometry"))  # SICK LMS, encoders
    light_bulb: Optional[list[int]] = bounded(None, ge=0)


ROBOTS = {"epuck": (EPuck, EPuckConfig), "khepera": (Khepera, KheperaConfig), "pioneer2": (Pioneer2, Pioneer2Config)}


def default_hardware(model: str) -> RobotHardware:
    """The hardware description of a built-in robot with its schema's default body (tests, benchmarks):
    ``sensor.mount(default_hardware("epuck"))`` puts a sensor built by hand on an E-puck."""
    cls, schema = ROBOTS[model]
    return cls(schema(), sensors={}).hardware


@hookimpl
def register_components(register):
    register("robot", "epuck", EPuck, EPuckConfig)
    register("robot", "khepera", Khepera, KheperaConfig)
    register("robot", "pioneer2", Pioneer2, Pioneer2Config)
