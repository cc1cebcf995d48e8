"""An Elman network controller (thesis 1.1.2), batched over policies, with a copy layer per row.

One step, as the thesis orders it: the hidden activations ``h = sigma(W_in x + W_ctx c + b_h)`` from
the inputs and the copy layer ``c``; the outputs ``2 * sigma(W_out h + b_out) - 1`` in [-1, 1]; then
``c <- h``. ``sigma`` is eq. 1.2's logistic sigmoid of steepness ``t`` (``steepness``). The copy layer
starts at zeros (the thesis does not say; ours) after ``load`` and for the rows ``reset(mask)`` clears.

Parameter vector of one policy (``layout``), for ``n`` inputs, ``h`` hidden units and ``m`` outputs:
``W_in[h, n]`` row-major, ``W_ctx[h, h]`` row-major, ``b_h[h]``, ``W_out[m, h]`` row-major, ``b_out[m]``.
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
    forward,
    sigmoid_of,
    torch_module,
)


@dataclass
class ElmanConfig:
    hidden: int = bounded(5, ge=1)  # hidden units (and copy-layer units)
    steepness: float = bounded(1.0, gt=0)  # t of eq. 1.2
    input_scale: float = bounded(1.0, gt=0)  # inputs are divided by this (raw E-puck IR: 4095)


class Elman(Controller, Compiled):
    """Elman recurrent network (thesis 1.1.2): a sigmoid hidden layer fed back through a copy layer per row."""

    def __init__(self, config: ElmanConfig, *, n_inputs: int, n_outputs: int):
        """``n_inputs``, ``n_outputs``: the task's sizes (``Task.make_controller``), not configurable."""
        check_sizes("elman", int(n_inputs), int(n_outputs))
        self.n_inputs, self.n_outputs, self.hidden = int(n_inputs), int(n_outputs), int(config.hidden)
        self.steepness, self.input_scale = float(config.steepness), float(config.input_scale)
        n, h, m = self.n_inputs, self.hidden, self.n_outputs
        sizes = {"w_in": (h, n), "w_ctx": (h, h), "b_h": (h,), "w_out": (m, h), "b_out": (m,)}
        self.layout, at = {}, 0
        for name, shape in sizes.items():
            size = int(np.prod(shape))
            self.layout[name] = (slice(at, at + size), shape)
            at += size
        self._n_params = at
        self.load(np.zeros((1, self._n_params)))

    @property
    def n_params(self) -> int:
        return self._n_params

    def load(self, params: np.ndarray) -> None:
        params = check_params(params, self._n_params, "elman")
        self.params = params.copy()
        B = len(params)
        for name, (s, shape) in self.layout.items():
            setattr(self, name, params[:, s].reshape(B, *shape))
        self.context = np.zeros((B, self.hidden))

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Clear the copy layer of the rows where ``mask`` is true (all rows for None)."""
        if mask is None:
            self.context[:] = 0.0
        else:
            self.context[np.asarray(mask, dtype=bool)] = 0.0

    def act(self, obs: np.ndarray) -> np.ndarray:
        return forward(self, obs)

    def kernel(self) -> Kernel:
        """``elman_forward(params, obs, out, context, steepness, input_scale)``; the copy layer
        ``context`` is updated in place."""
        return Kernel(elman_forward, (self.context, self.steepness, self.input_scale))

    def to_torch(self, row: int = 0):
        """Policy ``row`` as a ``torch.nn.Module`` with its own copy layer (zeros, whatever row ``row``'s
        state is now): call it once per time step; ``reset_state()`` clears it."""
        row = check_row(row, len(self.params), "elman")
        return torch_module(
            "ElmanModule",
            self.w_in[row],
            self.w_ctx[row],
            self.b_h[row],
            self.w_out[row],
            self.b_out[row],
            self.steepness,
            self.input_scale,
        )


@njit(cache=True, error_model="numpy")
def elman_forward(params, obs, out, context, steepness, input_scale):
    """Every row's step: ``h = sigma(W_in x + W_ctx c + b_h)`` (sums in input, then copy-layer order),
    outputs ``2 * sigma(W_out h + b_out) - 1``, then ``c <- h``."""
    n, hidden, m = obs.shape[1], context.shape[1], out.shape[1]
    x, h, net = np.empty(n), np.empty(hidden), np.empty(max(hidden, m))
    w_ctx, b_h = hidden * n, hidden * n + hidden * hidden
    w_out = b_h + hidden
    for row in range(obs.shape[0]):
        p = params[row]
        for i in range(n):
            x[i] = obs[row, i] / input_scale
        for j in range(hidden):
            v = 0.0
            for i in range(n):
                v += p[j * n + i] * x[i]
            c = 0.0
            for k in range(hidden):
                c += p[w_ctx + j * hidden + k] * context[row, k]
            h[j] = sigmoid_of(v + c + p[b_h + j], steepness)
        dense(p, w_out, m, h, hidden, net)
        for o in range(m):
            out[row, o] = command_of(net[o], steepness)
        for j in range(hidden):
            context[row, j] = h[j]


@hookimpl
def register_components(register):
    register("controller", "elman", Elman, ElmanConfig)
