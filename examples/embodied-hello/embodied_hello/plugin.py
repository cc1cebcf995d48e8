"""An oscillator controller: each wheel follows a sine whose phase and offset are evolved.

It ignores its inputs, which makes it the blind baseline of a locomotion experiment.
"""

from dataclasses import dataclass

import numpy as np

from framework.hookspecs import hookimpl
from framework.interfaces import Controller
from framework.schema import bounded


@dataclass
class OscillatorConfig:
    amplitude: float = bounded(0.8, ge=0.0, le=1.0)  # command amplitude, in the controller's output units ([-1, 1])
    frequency: float = bounded(0.5, gt=0.0)  # Hz
    dt: float = bounded(0.1, gt=0.0)  # seconds per act() call


class Oscillator(Controller):
    """Sine-wave wheel commands; parameters are a phase and an offset per output."""

    def __init__(self, config: OscillatorConfig, *, n_inputs: int, n_outputs: int):
        """``config``: the validated schema; ``n_inputs``, ``n_outputs``: the task's sizes, from the runner."""
        self.amplitude, self.frequency, self.dt = config.amplitude, config.frequency, config.dt
        self.n_inputs, self.n_outputs = n_inputs, n_outputs
        self.load(np.zeros((1, self.n_params)))

    @property
    def n_params(self) -> int:
        return 2 * self.n_outputs

    def load(self, params):
        params = np.asarray(params, dtype=float).reshape(-1, 2, self.n_outputs)
        self.phase, self.offset = params[:, 0], np.tanh(params[:, 1])
        self.time = np.zeros(len(params))

    def reset(self, mask=None):
        if mask is None:
            self.time[:] = 0.0
        else:
            self.time[np.asarray(mask, dtype=bool)] = 0.0

    def act(self, obs):
        wave = np.sin(2 * np.pi * self.frequency * self.time[:, None] + self.phase)
        self.time += self.dt
        return np.clip(self.offset + self.amplitude * wave, -1.0, 1.0)


@hookimpl
def register_components(register):
    register("controller", "oscillator", Oscillator, OscillatorConfig)
