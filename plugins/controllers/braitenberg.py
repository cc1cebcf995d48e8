"""A Braitenberg vehicle: wheel speeds as a linear function of the proximity sensors (thesis 1.4's
"well known optimal and simple solution" of obstacle avoidance).

``command = clip(bias + W @ min(obs / input_scale, 1), -1, 1)`` per row; outputs are fractions of the
motors' maximum (the runner multiplies by the robot's ``max_wheel_speed``). The parameter vector of a
row is ``[W_left (k), W_right (k), bias_left, bias_right]`` for the ``k`` weighted channels, so a learner can
also tune it; ``initial_params()`` is the configured one.

Default weights (ours) for the E-puck's ps0..ps7 (right-front .. left-front): a sensor on one side slows
the wheel on the other side and speeds up its own, so the robot turns away; the two front sensors also
turn it right, so a wall straight ahead is never a tie.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from framework.errors import ConfigError
from framework.hookspecs import hookimpl
from framework.interfaces import Controller
from framework.schema import bounded

# index:               ps0   ps1   ps2   ps3  ps4  ps5   ps6   ps7
EPUCK_LEFT = [-0.2, -0.9, -0.5, 0.0, 0.0, 0.5, 0.9, 1.3]
EPUCK_RIGHT = [0.2, 0.9, 0.5, 0.0, 0.0, -0.5, -0.9, -1.3]


@dataclass
class BraitenbergConfig:
    weights_left: list[float] = field(default_factory=lambda: list(EPUCK_LEFT))
    weights_right: list[float] = field(default_factory=lambda: list(EPUCK_RIGHT))
    bias: list[float] = field(default_factory=lambda: [0.5, 0.5])
    input_scale: float = bounded(300.0, gt=0)  # raw value that counts as fully active (E-puck: ~2.5 cm from a wall)
    channels: Optional[list[int]] = bounded(None, ge=0)  # which inputs the weights refer to (None: the first
    # len(weights))

    def __post_init__(self):
        if not self.weights_left:
            raise ConfigError("weights_left: at least one weight")
        if len(self.weights_right) != len(self.weights_left):
            raise ConfigError(
                f"weights_right: one weight per weights_left entry ({len(self.weights_left)}), got "
                f"{len(self.weights_right)}"
            )
        if len(self.bias) != 2:
            raise ConfigError(f"bias: (left, right), got {list(self.bias)}")
        if self.channels is not None and len(self.channels) != len(self.weights_left):
            raise ConfigError(f"channels: one per weight ({len(self.weights_left)}), got {list(self.channels)}")


class Braitenberg(Controller):
    """Braitenberg vehicle: linear sensor-to-wheel weights, outputs in [-1, 1] of the maximum speed."""

    def __init__(self, config: BraitenbergConfig, *, n_inputs: int | None = None, n_outputs: int = 2):
        """``n_inputs``, ``n_outputs``: not parameters but the task's sizes, given by the runner (None:
        max(channels) + 1)."""
        wl, wr = np.asarray(config.weights_left, np.float64), np.asarray(config.weights_right, np.float64)
        if n_outputs != 2:
            raise ConfigError(f"controller 'braitenberg' drives two wheels; the task asks for {n_outputs} outputs")
        channels = config.channels
        self.channels = list(range(len(wl))) if channels is None else [int(c) for c in channels]
        self.n_inputs = int(n_inputs) if n_inputs is not None else max(self.channels) + 1
        if max(self.channels) >= self.n_inputs:
            raise ConfigError(
                f"controller 'braitenberg': {len(wl)} weights but only {self.n_inputs} inputs; "
                "set channels or weights to match the sensors"
            )
        self.n_outputs = 2
        self.input_scale = float(config.input_scale)
        self._initial = np.concatenate([wl, wr, np.asarray(config.bias, np.float64)])
        self.load(self._initial[None, :])

    @property
    def n_params(self) -> int:
        return self._initial.size

    def initial_params(self) -> np.ndarray:
        """The configured ``[weights_left, weights_right, bias]``."""
        return self._initial.copy()

    def load(self, params: np.ndarray) -> None:
        params = np.asarray(params, dtype=np.float64)
        if params.ndim != 2 or params.shape[1] != self.n_params:
            raise ValueError(f"controller 'braitenberg': params must be [B, {self.n_params}], got {params.shape}")
        k = len(self.channels)
        self.w = np.stack([params[:, :k], params[:, k : 2 * k]], axis=1)  # [B, 2, k]
        self.b = params[:, 2 * k :]  # [B, 2]

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Stateless: nothing to clear."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        x = np.minimum(np.asarray(obs, dtype=np.float64)[:, self.channels] / self.input_scale, 1.0)
        out = self.b + np.einsum("bok,bk->bo", self.w, x) if len(self.w) > 1 else self.b + x @ self.w[0].T
        return np.clip(out, -1.0, 1.0)


@hookimpl
def register_components(register):
    register("controller", "braitenberg", Braitenberg, BraitenbergConfig)
