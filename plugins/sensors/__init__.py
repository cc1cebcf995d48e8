"""Sensor plugins (kind ``sensor``) and the preprocessors between sensors and controllers (kind
``preprocessor``). Each sensor takes its layout from the hardware description of the robot it is
mounted on (``Sensor.mount``), has its own noise model and reads noise only from the generator its
robot gives it at ``reset``."""

from framework.hookspecs import hookimpl
from plugins.sensors.camera import Camera, CameraConfig
from plugins.sensors.ground import Ground, GroundConfig
from plugins.sensors.ir import IRProximity, IRProximityConfig
from plugins.sensors.laser import Laser, LaserConfig
from plugins.sensors.light import PassiveLight, PassiveLightConfig
from plugins.sensors.odometry import Odometry, OdometryConfig
from plugins.sensors.preprocess import (
    MotorQuantise,
    MotorQuantiseConfig,
    Pairing,
    PairingConfig,
    Perception,
    PerceptionConfig,
    Proximity,
    ProximityConfig,
)


@hookimpl
def register_components(register):
    register("sensor", "ir_proximity", IRProximity, IRProximityConfig)
    register("sensor", "light", PassiveLight, PassiveLightConfig)
    register("sensor", "ground", Ground, GroundConfig)
    register("sensor", "camera", Camera, CameraConfig)
    register("sensor", "laser", Laser, LaserConfig)
    register("sensor", "odometry", Odometry, OdometryConfig)
    register("preprocessor", "perception", Perception, PerceptionConfig)
    register("preprocessor", "pairing", Pairing, PairingConfig)
    register("preprocessor", "motor_quantise", MotorQuantise, MotorQuantiseConfig)
    register("preprocessor", "proximity", Proximity, ProximityConfig)
