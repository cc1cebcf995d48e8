"""Shared helpers of the sensor plugins: the mounted-sensor base class, generators, pose arrays."""

from __future__ import annotations

from typing import Any

import numpy as np

from framework.errors import ComponentError, ConfigError
from framework.interfaces import RobotHardware, Sensor, SensorSpec
from plugins.noise import Draws


def check_poses(positions: Any, angles_deg: Any) -> None:
    """For a sensor schema's ``__post_init__``: ``positions`` ``[[x, y], ...]`` (m) with one direction in
    ``angles_deg`` each, or both None (the robot's mount); ``ConfigError("<field>: ...")`` otherwise."""
    if positions is None:
        return
    if any(len(p) != 2 for p in positions):
        raise ConfigError(f"positions: [[x, y], ...] (m), got {positions!r}")
    if angles_deg is None:
        raise ConfigError("angles_deg: positions given without angles_deg (one direction per position)")
    if len(angles_deg) != len(positions):
        raise ConfigError(f"angles_deg: {len(angles_deg)} angles for {len(positions)} positions")


def pose_arrays(positions: Any, angles_deg: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(offsets [K, 2] m, angles [K] rad)`` from config lists that ``check_poses`` accepted."""
    return (
        np.asarray(positions, dtype=np.float64).reshape(-1, 2),
        np.deg2rad(np.asarray(angles_deg, dtype=np.float64).reshape(-1)),
    )


class MountedSensor(Sensor):
    """A sensor that takes its layout from the robot's hardware in ``mount`` and its noise from the
    generator given to ``reset``.

    Subclasses set ``name`` (their registry name, for messages), implement ``_mount(hardware)`` (which
    sets ``spec`` and the layout) and call ``self._rng()`` for noise, or ``self._draws()`` for a kernel's
    noise (``plugins.noise``): both raise before ``reset``.
    """

    name = "sensor"
    rng: np.random.Generator | None = None
    _noise: Draws | None = None
    hardware: RobotHardware | None = None
    _spec: SensorSpec | None = None

    @property
    def spec(self) -> SensorSpec:
        if self._spec is None:
            raise ComponentError(
                f"sensor '{self.name}' is not mounted: its spec and layout are known only after "
                "mount(hardware) (a robot mounts every sensor it carries when it is built)"
            )
        return self._spec

    @spec.setter
    def spec(self, value: SensorSpec) -> None:
        self._spec = value

    def mount(self, hardware: RobotHardware) -> None:
        self._mount(hardware)
        self.hardware = hardware

    def _mount(self, hardware: RobotHardware) -> None:
        raise NotImplementedError

    def _mounted(self) -> None:
        if self.hardware is None:
            raise ComponentError(f"sensor '{self.name}' read before mount(hardware): mount it on a robot first")

    def reset(self, rng: np.random.Generator) -> None:
        self.rng, self._noise = rng, None

    def _rng(self) -> np.random.Generator:
        if self.rng is None:
            raise ComponentError(
                f"sensor '{self.name}' drew noise before reset(rng): reset it (a robot's reset "
                "gives each sensor its own generator) before reading"
            )
        return self.rng

    def _draws(self) -> Draws:
        """The kernel's noise: the generator of ``reset`` as a compiled stream (made at the first draw).
        The generator itself does not advance, so a sensor that uses this draws nothing from ``_rng()``
        (it would draw the same numbers again)."""
        if self._noise is None:
            self._noise = Draws(self._rng())
        return self._noise
