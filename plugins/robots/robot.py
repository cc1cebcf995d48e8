"""Differential-drive robots: a body, a hardware description handed to the mounted sensors, motor
conversion."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numba import njit

from framework.errors import ComponentError, ConfigError, UserError
from framework.interfaces import Compiled, Kernel, Mount, Robot, RobotBody, RobotHardware, Sensor, SensorSpec
from framework.seeding import child
from plugins.noise import Draws


class WheelCommandError(ComponentError, ValueError):
    """A wheel command that is NaN, wrong-shaped or outside the motors' range: whoever sent it (a
    controller) broke its contract."""


class DifferentialRobot(Robot, Compiled):
    """A robot model (``model``) whose hardware is data: ``mounts`` (sensor kind -> ``Mount``, from
    ``plugins.robots.hardware``) plus the configured body make its ``hardware``, which every sensor it
    carries gets through ``Sensor.mount``. Any sensor can be carried: one that needs a mount this robot
    lacks says so (and how to give its positions explicitly) when the robot is built.

    ``sensors`` maps a name to a built ``Sensor`` (a None entry is left out). ``motor_noise`` is Enki's
    uniform multiplicative motor noise (+-fraction); it draws from the generator ``child(rng, "motor")``
    of ``reset(rng)`` (as a ``plugins.noise.Draws``) and raises if used before it.
    """

    model = "robot"
    mounts: Mapping[str, Mount] = {}

    def __init__(self, config, *, sensors: Mapping[str, Sensor | None]):
        """``config``: the robot's validated schema (its body's numbers, ``motor_noise``, ``light_bulb``);
        ``sensors``: the built sensors of its ``sensors`` field."""
        c = config
        self.body = RobotBody(
            radius=float(c.radius),
            axle=float(c.axle),
            wheel_radius=float(c.wheel_radius),
            max_wheel_speed=float(c.max_wheel_speed),
            metres_per_unit=float(c.metres_per_unit),
            motor_units=c.motor_units,
            mass=float(c.mass),
        )
        self.hardware = RobotHardware(name=self.model, body=self.body, mounts=self.mounts)
        self.motor_noise = float(c.motor_noise)
        self.mounted_lights = [int(i) for i in (c.light_bulb or [])]
        self.sensors = {}
        for name, sensor in (sensors or {}).items():
            if sensor is not None:
                self.sensors[name] = self._mount(name, sensor)
        self._motor_noise: Draws | None = None

    def _mount(self, name: str, sensor: Sensor) -> Sensor:
        where = f"robot.sensors.{name}"
        if not isinstance(sensor, Sensor):
            raise ComponentError(
                f"{where}: robot '{self.model}' carries Sensor objects, got {type(sensor).__name__} "
                "(framework.build builds the nodes of a component field)"
            )
        try:
            sensor.mount(self.hardware)
        except UserError as error:
            raise ConfigError(f"{where}: {error}") from None
        try:
            spec = sensor.spec
        except (AttributeError, ComponentError):
            spec = None
        if not isinstance(spec, SensorSpec) or not isinstance(spec.channels, (int, np.integer)) or spec.channels < 0:
            raise ComponentError(
                f"{where}: sensor {type(sensor).__name__} has no SensorSpec after mount(hardware) "
                f"(got {spec!r}); mount must set spec"
            )
        return sensor

    def reset(self, rng: np.random.Generator) -> None:
        self._motor_noise = Draws(child(rng, "motor")) if self.motor_noise > 0 else None
        super().reset(rng)

    def wheel_speeds(self, commands: np.ndarray, source: str | None = None) -> np.ndarray:
        commands = np.asarray(commands, dtype=np.float64)
        who = f" from {source}" if source else ""
        if commands.ndim != 3 or commands.shape[-1] != 2:
            raise WheelCommandError(
                f"robot '{self.model}': wheel commands{who} must be [B, R, 2] (left, right), "
                f"got shape {list(commands.shape)}"
            )
        kernel = self.kernel()
        flat = np.ascontiguousarray(commands.reshape(-1, 2))
        noise = kernel.draws(commands.shape).reshape(-1) if kernel.draws is not None else NO_NOISE
        speeds = np.empty(flat.shape)
        status = kernel.function(flat, noise, speeds, *kernel.state)
        if status:
            self.refuse(commands, status, who)
        return speeds.reshape(commands.shape)

    def refuse(self, commands: np.ndarray, status: int, who: str) -> None:
        """The ``WheelCommandError`` for ``commands`` that the kernel refused with ``status``."""
        if status == NOT_FINITE:
            raise WheelCommandError(f"robot '{self.model}': wheel command{who} is NaN or infinite")
        limit = self.body.max_wheel_speed
        worst = commands.flat[np.argmax(np.abs(commands))]
        raise WheelCommandError(
            f"robot '{self.model}': wheel command {worst:g}{who} is outside "
            f"[-{limit:g}, {limit:g}] {self.body.motor_units}"
        )

    def kernel(self) -> Kernel:
        """``wheels(commands[N, 2], noise[2 N] (uniform in +-motor_noise; empty without), speeds[N, 2],
        limit, metres_per_unit) -> status`` (0, or ``NOT_FINITE`` / ``OUT_OF_RANGE``, nothing written)."""
        noise = None
        if self.motor_noise > 0:
            if self._motor_noise is None:
                raise ComponentError(
                    f"robot '{self.model}': motor_noise needs reset(rng) before wheel_speeds "
                    "(the motors draw their noise from the generator reset gives)"
                )
            noise = self._motor_noise
        m = self.motor_noise
        return Kernel(
            wheels,
            (self.body.max_wheel_speed, self.body.metres_per_unit),
            draws=(lambda shape: noise.uniform(-m, m, shape)) if noise is not None else None,
            source=noise,
        )


NO_NOISE = np.zeros(0)
NOT_FINITE, OUT_OF_RANGE = 1, 2


@njit(cache=True, error_model="numpy")
def wheels(commands, noise, speeds, limit, metres_per_unit):
    """Commands in motor units -> wheel speeds (m/s), times ``1 + noise`` where drawn; refused (a status,
    nothing written) when one is not finite or beyond ``limit``."""
    bound = limit * (1 + 1e-9)
    for i in range(commands.shape[0]):
        for s in range(2):
            if not np.isfinite(commands[i, s]):
                return NOT_FINITE
    for i in range(commands.shape[0]):
        for s in range(2):
            if abs(commands[i, s]) > bound:
                return OUT_OF_RANGE
    for i in range(commands.shape[0]):
        for s in range(2):
            v = commands[i, s] * metres_per_unit
            speeds[i, s] = v * (1.0 + noise[2 * i + s]) if noise.shape[0] else v
    return 0
