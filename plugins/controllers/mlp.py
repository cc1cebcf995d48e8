"""A multilayer perceptron controller (thesis 1.1.1, eq. 1.1-1.2), batched over policies.

Every hidden unit computes ``sigma(sum_i w_i x_i + w_0)`` with the logistic sigmoid of steepness ``t``
(eq. 1.2, ``steepness``); the output units use the same sigmoid mapped to [-1, 1] as
``2 * sigma - 1`` (see ``plugins/controllers/networks.py``), a fraction of the maximum wheel speed.
Inputs are divided by ``input_scale`` first (1: as given, e.g. Table 1.1's perception codes).

Parameter vector of one policy (``layout``), for layer sizes ``n_inputs -> hidden... -> n_outputs``:
for each layer in order, its weights ``W[n_out, n_in]`` row-major, then its biases ``b[n_out]``.
``initial_params()`` is zeros (every command 0); a learner starts from its own random population.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from framework.hookspecs import hookimpl
from framework.interfaces import Compiled, Controller, Kernel
from framework.schema import bounded
from plugins.controllers.networks import (
    check_params,
    check_row,
    check_sizes,
    command_of,
    dense,
    dense_layout,
    forward,
    sigmoid_of,
    torch_module,
)


@dataclass
class MLPConfig:
    hidden: list[int] = bounded(factory=lambda: [5], ge=1)  # hidden layer sizes ([] : a single layer)
    steepness: float = bounded(1.0, gt=0)  # t of eq. 1.2
    input_scale: float = bounded(1.0, gt=0)  # inputs are divided by this (raw E-puck IR: 4095)


class MLP(Controller, Compiled):
    """Multilayer perceptron (thesis eq. 1.1-1.2): sigmoid hidden layers, outputs 2*sigmoid-1 in [-1, 1]."""

    def __init__(self, config: MLPConfig, *, n_inputs: int, n_outputs: int):
        """``n_inputs``, ``n_outputs``: the task's sizes (``Task.make_controller``), not configurable."""
        check_sizes("mlp", int(n_inputs), int(n_outputs))
        self.n_inputs, self.n_outputs = int(n_inputs), int(n_outputs)
        self.hidden = [int(h) for h in config.hidden]
        self.steepness, self.input_scale = float(config.steepness), float(config.input_scale)
        self.sizes = [self.n_inputs, *self.hidden, self.n_outputs]
        self.layout, self._n_params = dense_layout(self.sizes)
        self.layer_sizes = np.array(self.sizes, dtype=np.int64)
        self.load(np.zeros((1, self._n_params)))

    @property
    def n_params(self) -> int:
        return self._n_params

    def load(self, params: np.ndarray) -> None:
        params = check_params(params, self._n_params, "mlp")
        self.params = params.copy()
        self.weights = [params[:, w].reshape(len(params), *shape) for w, _, shape in self.layout]  # [B, out, in]
        self.biases = [params[:, b] for _, b, _ in self.layout]  # [B, out]

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Stateless: nothing to clear."""

    def act(self, obs: np.ndarray) -> np.ndarray:
        return forward(self, obs)

    def kernel(self) -> Kernel:
        """``mlp_forward(params, obs, out, sizes, steepness, input_scale)``."""
        return Kernel(mlp_forward, (self.layer_sizes, self.steepness, self.input_scale))

    def to_torch(self, row: int = 0):
        """Policy ``row`` as a ``torch.nn.Module`` (``x[..., n_inputs] -> [..., n_outputs]``), same outputs."""
        row = check_row(row, len(self.params), "mlp")
        return torch_module(
            "MLPModule", [w[row] for w in self.weights], [b[row] for b in self.biases], self.steepness, self.input_scale
        )


@njit(cache=True, error_model="numpy")
def mlp_forward(params, obs, out, sizes, steepness, input_scale):
    """Every row through the layers ``sizes[0] -> sizes[1] -> ...``: sigmoid hidden units, outputs
    ``2 * sigma - 1`` (``plugins.controllers.networks``)."""
    width = sizes.max()
    h, net = np.empty(width), np.empty(width)
    last = sizes.shape[0] - 2
    for row in range(obs.shape[0]):
        p = params[row]
        for i in range(sizes[0]):
            h[i] = obs[row, i] / input_scale
        at = 0
        for layer in range(last + 1):
            n_in, n_out = sizes[layer], sizes[layer + 1]
            dense(p, at, n_out, h, n_in, net)
            at += n_out * (n_in + 1)
            for o in range(n_out):
                h[o] = command_of(net[o], steepness) if layer == last else sigmoid_of(net[o], steepness)
        for o in range(out.shape[1]):
            out[row, o] = h[o]


@hookimpl
def register_components(register):
    register("controller", "mlp", MLP, MLPConfig)
