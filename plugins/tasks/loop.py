"""The sensorimotor loop that every chapter-1 task, the Gymnasium environments and the ``simulate``
runner share: sensors -> ``preprocess`` -> controller -> motor units -> ``postprocess`` -> wheel speeds
-> one world step, for ``B`` episodes of ``R`` robots in one batch.

Rows: the controller sees one row per robot, row ``b * R + r`` (episode-major), and returns wheel
commands in [-1, 1] (fractions of the motors' maximum). With ``normalise`` each input sensor's readings
are divided by its spec's maximum first (thesis 1.5: "17 values from the interval [0, 1]"). Optional ``extra_inputs`` columns (e.g. the
collective task's "I lead" bit) are appended after the preprocessing.

``SensorimotorLoop.step`` is the per-step path: any sensor, preprocessor and controller a plugin
registers goes through it (the built-in ones call their compiled kernels). ``plugins.tasks.blocks``
composes the same kernels into compiled blocks of many steps, with the same numbers. The first step of an episode (``check=True``) checks
every sensor's readings against its spec, every preprocessor's output against its size and the
controller's commands: a component that breaks its contract is a ``ComponentError`` naming it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from framework.errors import ComponentError, ConfigError
from framework.interfaces import Controller, Preprocessor, Robot, World


@dataclass
class Step:
    """What one step did: ``commands[B, R, 2]`` sent (after ``postprocess``) as fractions of the maximum
    wheel speed in [-1, 1]; ``proximity[B, R]`` the proximity sensor's most active channel over its
    maximum, in [0, 1], read before the move (None without a proximity sensor); ``crashed[B, R]``;
    ``observations[B * R, n_inputs]`` what the controller saw (None in a ``Step`` built without them,
    as the Gymnasium environments build theirs)."""

    commands: np.ndarray
    proximity: np.ndarray | None
    crashed: np.ndarray
    observations: np.ndarray | None = None


def checked(value: Any, shape: tuple[int, ...], who: str, what: str) -> np.ndarray:
    """``value`` as a float array if it has ``shape`` and is finite, else a ``ComponentError`` naming ``who``."""
    value = np.asarray(value)
    if value.shape != shape:
        raise ComponentError(f"{who} returned {what} of shape {list(value.shape)}, expected {list(shape)}")
    if not np.issubdtype(value.dtype, np.number) or not np.isfinite(value).all():
        raise ComponentError(f"{who} returned NaN, infinite or non-numeric {what}")
    return value


class SensorimotorLoop:
    """One robot model's sensors, preprocessing and motor stages around a controller; ``where`` is the
    config path of the owner (``task``, ``runner``) for messages."""

    def __init__(
        self,
        robot: Robot,
        inputs: Sequence[str] | None,
        preprocess: Sequence[Preprocessor],
        postprocess: Sequence[Preprocessor],
        proximity: str | None = None,
        extra_inputs: int = 0,
        normalise: bool = False,
        where: str = "task",
    ):
        self.robot, self.where = robot, where
        self.inputs = list(inputs) if inputs is not None else list(robot.sensors)
        self.proximity = proximity
        missing = [n for n in [*self.inputs, *([proximity] if proximity else [])] if n not in robot.sensors]
        if missing:
            raise ConfigError(
                f"{where}.inputs/proximity: the robot has no sensor {missing}; it has {list(robot.sensors)}"
            )
        if not self.inputs:
            raise ConfigError(
                f"{where}.inputs: the controller sees no sensor; name at least one of the robot's "
                f"sensors {list(robot.sensors)}"
            )
        self.preprocess, self.postprocess = list(preprocess), list(postprocess)
        for label, stages in (("preprocess", self.preprocess), ("postprocess", self.postprocess)):
            for i, stage in enumerate(stages):
                if not isinstance(stage, Preprocessor):
                    raise ComponentError(
                        f"{where}.{label}[{i}]: expected a Preprocessor, got {type(stage).__name__} "
                        "(framework.build builds the nodes of a component field)"
                    )
        self.sizes = [robot.channels(self.inputs)]
        for stage in self.preprocess:
            self.sizes.append(stage.size(self.sizes[-1]))
        self.extra_inputs = int(extra_inputs)
        self.n_inputs = self.sizes[-1] + self.extra_inputs
        self.limit = float(robot.body.max_wheel_speed)
        self._check_postprocess()
        self.names = list(dict.fromkeys([*self.inputs, *([proximity] if proximity else [])]))
        widths = [robot.sensors[n].spec.channels for n in self.names]
        start = np.cumsum([0, *widths])
        self.columns = {n: slice(int(a), int(b)) for n, a, b in zip(self.names, start[:-1], start[1:])}
        self.proximity_high = float(robot.sensors[proximity].spec.high) if proximity else 1.0
        self.normalise = bool(normalise)
        self.input_scale = (
            np.concatenate(
                [np.full(robot.sensors[n].spec.channels, 1.0 / robot.sensors[n].spec.high) for n in self.inputs]
            )
            if normalise
            else None
        )

    def _check_postprocess(self) -> None:
        """Configured motor stages must keep commands within the motors' range (a config mistake otherwise)."""
        probe = np.repeat(np.linspace(-self.limit, self.limit, 101)[:, None], 2, axis=1)
        for i, stage in enumerate(self.postprocess):
            if stage.size(2) != 2:
                raise ConfigError(f"{self.where}.postprocess[{i}]: turns 2 wheel commands into {stage.size(2)} values")
            probe = np.asarray(stage(probe), dtype=np.float64)
            if not np.isfinite(probe).all() or (np.abs(probe) > self.limit * (1 + 1e-9)).any():
                raise ConfigError(
                    f"{self.where}.postprocess[{i}]: gives commands up to {np.abs(probe).max():g}, outside "
                    f"the robot's [-{self.limit:g}, {self.limit:g}] {self.robot.body.motor_units}"
                )

    # -------------------------------------------------------------------------------- the two halves
    def observe(
        self, world: World, extra: np.ndarray | None = None, check: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """``(observations[B * R, n_inputs], proximity[B, R] or None)`` of the world as it is now."""
        B, R = world.n_envs, world.n_robots
        raw = self.robot.observe(world, self.names, check=check).reshape(B * R, -1)
        obs = raw if self.names == self.inputs else np.concatenate([raw[:, self.columns[n]] for n in self.inputs], -1)
        if self.normalise:
            obs = obs * self.input_scale
        for i, stage in enumerate(self.preprocess):
            obs = stage(obs)
            if check:
                obs = checked(
                    obs, (B * R, self.sizes[i + 1]), f"preprocessor {self.where}.preprocess[{i}]", "observations"
                )
        if self.extra_inputs:
            obs = np.concatenate([np.asarray(obs, np.float64), np.asarray(extra, np.float64).reshape(B * R, -1)], -1)
        proximity = None
        if self.proximity:
            closest = raw[:, self.columns[self.proximity]].max(axis=1).reshape(B, R)
            proximity = np.clip(closest / self.proximity_high, 0.0, 1.0)
        return obs, proximity

    def drive(
        self, world: World, out: np.ndarray, moving: np.ndarray | None = None, who: str = "controller"
    ) -> tuple[np.ndarray, np.ndarray]:
        """Controller outputs ``[B * R, 2]`` in [-1, 1] -> one world step; ``(commands[B, R, 2] in [-1, 1]
        as sent, crashed[B, R])``. Episodes with ``moving[b]`` False stand still."""
        B, R = world.n_envs, world.n_robots
        out = np.asarray(out, dtype=np.float64)
        if out.shape != (B * R, 2) or not np.isfinite(out).all():
            checked(out, (B * R, 2), who, "wheel commands")
        commands = out * self.limit
        for stage in self.postprocess:
            commands = stage(commands)
        commands = np.asarray(commands, dtype=np.float64).reshape(B, R, 2)
        speeds = self.robot.wheel_speeds(commands, source=who)
        if moving is not None:
            speeds = speeds * moving[:, None, None]
        crashed = np.asarray(world.step(speeds), dtype=bool)
        return np.clip(commands / self.limit, -1.0, 1.0), crashed

    # ---------------------------------------------------------------------------------------- a step
    def step(
        self,
        world: World,
        controller: Controller,
        moving: np.ndarray | None = None,
        extra: np.ndarray | None = None,
        check: bool = False,
    ) -> Step:
        """Observe, act, move: one step of every episode (the generic path)."""
        obs, proximity = self.observe(world, extra, check)
        who = f"controller {type(controller).__name__}"
        commands, crashed = self.drive(world, controller.act(obs), moving, who)
        return Step(commands, proximity, crashed, obs)
