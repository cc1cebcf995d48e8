"""Differential-drive robots: a body, mounted sensors built from config nodes, motor conversion."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from framework.errors import UserError
from framework.interfaces import Robot, RobotBody
from framework.registry import suggest


class WheelCommandError(UserError, ValueError):
    """A wheel command that is NaN or outside the motors' range."""


class DifferentialRobot(Robot):
    """A robot model (``model``) with ``sensors`` built by name from config nodes.

    ``sensors`` maps a name to a node ``{plugin: <sensor>, ...}`` (a null node is left out); the robot
    fills in ``preset: <model>`` so each sensor takes this robot's layout. A sensor the model does not
    carry is an error. ``motor_noise`` is Enki's uniform multiplicative motor noise (+-fraction); it
    needs ``reset(rng)``.
    """

    model = "robot"
    supported: tuple[str, ...] = ()

    def __init__(self, radius: float, axle: float, wheel_radius: float, max_wheel_speed: float,
                 metres_per_unit: float, motor_units: str, sensors: Mapping[str, Any] | None = None,
                 motor_noise: float = 0.0, mass: float = 0.1, light_bulb: list[int] | None = None,
                 build: Callable[..., Any] | None = None):
        if radius <= 0 or axle <= 0 or max_wheel_speed <= 0 or metres_per_unit <= 0:
            raise UserError(f"robot '{self.model}': radius, axle, max_wheel_speed and metres_per_unit must be positive")
        self.body = RobotBody(radius=float(radius), axle=float(axle), wheel_radius=float(wheel_radius),
                              max_wheel_speed=float(max_wheel_speed), metres_per_unit=float(metres_per_unit),
                              motor_units=motor_units, mass=float(mass))
        self.motor_noise = float(motor_noise)
        self.mounted_lights = [int(i) for i in (light_bulb or [])]
        if build is None:
            from framework.build import build
        self.sensors = {}
        for name, node in (sensors or {}).items():
            if node is None:
                continue
            node = dict(node)
            plugin = node.get("plugin")
            if plugin not in self.supported:
                raise UserError(
                    f"robot '{self.model}': no sensor '{plugin}' (robot.sensors.{name}); this robot carries: "
                    f"{', '.join(self.supported)}.{suggest(str(plugin), self.supported)}"
                )
            node.setdefault("preset", self.model)
            self.sensors[name] = build("sensor", node, where=f"robot.sensors.{name}")
        self._rng = None

    def reset(self, rng: np.random.Generator) -> None:
        motor, sensors = rng.spawn(2)
        self._rng = motor
        super().reset(sensors)

    def observe_some(self, world, names) -> np.ndarray:
        """Readings of the named sensors only, side by side ``float32[B, R, C]``."""
        return np.concatenate([self.sensors[n].read(world) for n in names], axis=-1)

    def channels(self, names=None) -> int:
        return sum(self.sensors[n].spec.channels for n in (self.sensors if names is None else names))

    def wheel_speeds(self, commands: np.ndarray, source: str | None = None) -> np.ndarray:
        commands = np.asarray(commands, dtype=np.float64)
        who = f" from {source}" if source else ""
        if commands.shape[-1:] != (2,):
            raise WheelCommandError(f"robot '{self.model}': wheel commands{who} need a last axis of 2 "
                                    f"(left, right), got shape {commands.shape}")
        if not np.isfinite(commands).all():
            raise WheelCommandError(f"robot '{self.model}': wheel command{who} is NaN or infinite")
        limit = self.body.max_wheel_speed
        if (np.abs(commands) > limit * (1 + 1e-9)).any():
            worst = commands.flat[np.argmax(np.abs(commands))]
            raise WheelCommandError(f"robot '{self.model}': wheel command {worst:g}{who} is outside "
                                    f"[-{limit:g}, {limit:g}] {self.body.motor_units}")
        speeds = commands * self.body.metres_per_unit
        if self.motor_noise > 0:
            if self._rng is None:
                self._rng = np.random.default_rng(0)
            speeds = speeds * (1.0 + self._rng.uniform(-self.motor_noise, self.motor_noise, speeds.shape))
        return speeds
