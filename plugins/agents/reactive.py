"""The reactive layer of the hybrid agent (thesis Fig. 2.1): obstacle avoidance that takes over from the
layers below while an obstacle is near.

Any controller serves, an evolved one from chapter 1 included (``params``: its saved parameters, as
``runner.evaluate`` and ``simulate`` read them). It sees one robot sensor's reading, through the same
optional ``normalise`` and ``preprocess`` stages as in a task, and takes over while the largest of
those inputs is at least ``threshold`` (in the units the controller sees: raw IR values, or the
closeness the ``proximity`` preprocessor makes of laser ranges).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from framework.build import component_field
from framework.errors import ConfigError
from framework.interfaces import Layer, Preprocessor, Robot
from plugins.controllers.params import load_params
from plugins.tasks.loop import checked


@dataclass
class AvoidObstaclesConfig:
    sensor: str = "ir"  # the robot sensor it watches and its controller sees
    threshold: float = 300.0  # takes over at this input (E-puck IR: ~2.5 cm from a wall, Appendix 1)
    controller: Any = component_field(
        "controller",
        built=False,  # any controller node (built for the sensor)
        default_factory=lambda: {"plugin": "braitenberg"},
    )
    params: Optional[str] = None  # .npy/.json of the controller's parameters (None: its initial_params)
    normalise: bool = False  # divide the reading by the sensor's maximum first
    preprocess: list[Any] = component_field("preprocessor", default_factory=list)


class AvoidObstacles(Layer):
    """Obstacle avoidance by a controller on one proximity sensor, while an input is at ``threshold`` or more."""

    def __init__(
        self,
        config: AvoidObstaclesConfig,
        *,
        preprocess: list[Preprocessor],
        robot: Robot,
        build: Callable[..., Any],
        config_path: str = "layer",
    ):
        # robot, build, config_path: the robot it drives, the run's build function (ctx.build) and its node's path
        where, c = config_path, config
        self.config = config
        sensor, threshold, controller, params, normalise = c.sensor, c.threshold, c.controller, c.params, c.normalise
        if sensor not in robot.sensors:
            raise ConfigError(f"{where}.sensor: the robot has no sensor '{sensor}'; it has {list(robot.sensors)}")
        self.sensor, self.threshold, self.where = sensor, float(threshold), where
        spec = robot.sensors[sensor].spec
        self.scale = 1.0 / spec.high if normalise else 1.0
        self.preprocess = list(preprocess)
        size = spec.channels
        for stage in self.preprocess:
            size = stage.size(size)
        self.controller = build("controller", controller, where=f"{where}.controller", n_inputs=size, n_outputs=2)
        n = int(self.controller.n_params)
        rows = (
            load_params(params, n, where=f"{where}.params")[:1]
            if params is not None
            else np.asarray(self.controller.initial_params(), dtype=np.float64).reshape(1, n)
        )
        self.controller.load(rows)
        self.controller.reset()
        self.n_inputs = size

    def inputs(self, reading: np.ndarray) -> np.ndarray:
        """What the controller sees of one reading: ``[1, n_inputs]``."""
        values = np.asarray(reading, dtype=np.float64).reshape(1, -1) * self.scale
        for stage in self.preprocess:
            values = stage(values)
        return checked(values, (1, self.n_inputs), f"{self.where}.preprocess", "observations")

    def propose(self, observation: Mapping[str, Any]) -> np.ndarray | None:
        inputs = self.inputs(observation[self.sensor])
        if inputs.max() < self.threshold:
            return None
        command = checked(self.controller.act(inputs), (1, 2), f"{self.where}.controller", "wheel commands")
        return np.clip(command[0], -1.0, 1.0)
