"""An oscillator controller: each wheel follows a sine whose phase and offset are evolved.

It ignores its inputs, which makes it the blind baseline of a locomotion experiment.
"""

from dataclasses import dataclass

import numpy as np

from framework.hookspecs import hookimpl
from framework.interfaces import Controller


@dataclass
class OscillatorConfig:
    amplitude: float = 0.8   # command amplitude, in the controller's output units ([-1, 1])
    frequency: float = 0.5   # Hz
    dt: float = 0.1          # seconds per act() call
    n_inputs: int = 8
    n_outputs: int = 2


class Oscillator(Controller):
    """Sine-wave wheel commands; parameters are a phase and an offset per output."""

    def __init__(self, amplitude: float, frequency: float, dt: float, n_inputs: int, n_outputs: int):
        if frequency <= 0 or dt <= 0:
            raise ValueError("frequency and dt must be positive")
        self.amplitude, self.frequency, self.dt = amplitude, frequency, dt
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
