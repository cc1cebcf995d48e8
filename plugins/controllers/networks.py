"""Shared pieces of the neural controllers (thesis 1.1): the logistic sigmoid of eq. 1.2, the flat
parameter layout of dense layers, the parameter checks, and the torch modules the controllers export.

Layout of a dense layer ``n_in -> n_out`` inside a flat parameter vector: the weight matrix
``W[n_out, n_in]`` row-major (row ``j`` holds unit ``j``'s input weights, the ``w_1..w_n`` of eq. 1.1),
followed by the biases ``b[n_out]`` (the ``w_0`` of eq. 1.1, on a constant input of 1).

Outputs of the sigmoid networks are mapped to wheel commands in [-1, 1] by ``2 * sigma(xi) - 1``:
the thesis uses the logistic sigmoid on every unit, and its (0, 1) range scaled linearly onto the
controller contract's [-1, 1] keeps the thesis' unit while letting a wheel go backwards
(``2 * sigma(xi) - 1 = tanh(t * xi / 2)``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from framework.errors import ConfigError


def forward(controller, obs: np.ndarray) -> np.ndarray:
    """``controller.act(obs)`` through its kernel (``framework.interfaces.Compiled``):
    ``function(params, obs, out, *state)`` for every loaded row."""
    obs = np.ascontiguousarray(obs, dtype=np.float64)
    params = controller.params
    if obs.shape != (len(params), controller.n_inputs):
        raise ValueError(
            f"controller {type(controller).__name__}: observations of shape {list(obs.shape)} for "
            f"{len(params)} loaded policies of {controller.n_inputs} inputs"
        )
    out = np.empty((len(params), controller.n_outputs))
    kernel = controller.kernel()
    kernel.function(params, obs, out, *kernel.state)
    return out


@njit(cache=True, error_model="numpy", inline="always")
def dense(params, at, n_out, h, n_in, out):
    """A dense layer's net inputs ``out[o] = sum_i W[o, i] h[i] + b[o]`` for one row of ``params``
    (``W`` row-major at ``at``, then ``b``), summed in input order."""
    for o in range(n_out):
        v = 0.0
        for i in range(n_in):
            v += params[at + o * n_in + i] * h[i]
        out[o] = v + params[at + n_out * n_in + o]


@njit(cache=True, error_model="numpy", inline="always")
def sigmoid_of(net, t):
    """Eq. 1.2, ``1 / (1 + exp(-x t))``, of one net input. ``exp(-x t)`` overflows to inf for large
    negative ``x t``, giving 0 as it should (the numpy error model raises nothing). Written with ``exp``
    rather than as ``(1 + tanh(x t / 2)) / 2``: libm's tanh costs about 30 ns against exp's 12, and the
    sigmoids were half of a compiled MLP step (``bench/learning.py``)."""
    return 1.0 / (1.0 + np.exp(-(net * t)))


@njit(cache=True, error_model="numpy", inline="always")
def command_of(net, t):
    """An output unit's net input -> a wheel command in [-1, 1]: ``2 * sigma(x) - 1``."""
    return 2.0 * sigmoid_of(net, t) - 1.0


def dense_layout(sizes: list[int], start: int = 0) -> tuple[list[tuple[slice, slice, tuple[int, int]]], int]:
    """``([(weight slice, bias slice, (n_out, n_in)) per layer], end)`` for layers ``sizes[0] -> sizes[1] -> ...``."""
    layers, at = [], start
    for n_in, n_out in zip(sizes[:-1], sizes[1:]):
        w = slice(at, at + n_out * n_in)
        b = slice(w.stop, w.stop + n_out)
        layers.append((w, b, (n_out, n_in)))
        at = b.stop
    return layers, at


def check_params(params: np.ndarray, n_params: int, who: str) -> np.ndarray:
    params = np.asarray(params, dtype=np.float64)
    if params.ndim != 2 or params.shape[1] != n_params:
        raise ValueError(f"controller '{who}': params must be [B, {n_params}], got {list(params.shape)}")
    return params


def check_sizes(who: str, n_inputs: int, n_outputs: int) -> None:
    """The task's sizes: a runner whose sensors give no input is a configuration the user can fix."""
    if n_inputs < 1 or n_outputs < 1:
        raise ConfigError(
            f"controller '{who}': needs at least one input and one output, got n_inputs={n_inputs}, "
            f"n_outputs={n_outputs}"
        )


def check_row(row: int, batch: int, who: str) -> int:
    if not -batch <= int(row) < batch:
        raise IndexError(f"controller '{who}': row {row} outside the {batch} loaded policies")
    return int(row) % batch


WIDTH_EPS = 1e-6  # added to |b| so that a zero or negative evolved width stays a (narrow) Gaussian


# ------------------------------------------------------------------------------------------ torch export
# The modules are defined on first use (``to_torch``, or unpickling a saved module: pickle looks the class
# up through the module's ``__getattr__``), so that loading the plugins does not import torch (~3 s).
TORCH_MODULES = ("MLPModule", "ElmanModule", "RBFModule", "QTableModule")


def __getattr__(name: str):
    if name in TORCH_MODULES:
        _define_torch_modules()
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _define_torch_modules() -> None:
    import torch
    from torch import nn

    def _tensor(a: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(np.array(a, dtype=np.float64))

    class MLPModule(nn.Module):
        """One MLP policy: ``x[..., n_in] -> [..., n_out]`` in [-1, 1] (float64 parameters, as the controller)."""

        def __init__(self, weights: list[np.ndarray], biases: list[np.ndarray], steepness: float, input_scale: float):
            super().__init__()
            self.layers = nn.ModuleList()
            for w, b in zip(weights, biases):
                layer = nn.Linear(w.shape[1], w.shape[0], dtype=torch.float64)
                with torch.no_grad():
                    layer.weight.copy_(_tensor(w))
                    layer.bias.copy_(_tensor(b))
                self.layers.append(layer)
            self.steepness, self.input_scale = float(steepness), float(input_scale)

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            h = x.to(torch.float64) / self.input_scale
            for layer in self.layers[:-1]:
                h = torch.sigmoid(self.steepness * layer(h))
            return torch.tanh(0.5 * self.steepness * self.layers[-1](h))

    class ElmanModule(nn.Module):
        """One Elman policy with its own copy layer: each ``forward(x[n_in] or x[N, n_in])`` is one time step
        (N independent sequences), ``reset_state()`` clears the copy layer (zeros, as the controller's)."""

        def __init__(self, w_in, w_ctx, b_h, w_out, b_out, steepness: float, input_scale: float):
            super().__init__()
            self.w_in, self.w_ctx = nn.Parameter(_tensor(w_in)), nn.Parameter(_tensor(w_ctx))
            self.b_h, self.w_out, self.b_out = (
                nn.Parameter(_tensor(b_h)),
                nn.Parameter(_tensor(w_out)),
                nn.Parameter(_tensor(b_out)),
            )
            self.steepness, self.input_scale = float(steepness), float(input_scale)
            self.register_buffer("context", torch.zeros(len(b_h), dtype=torch.float64))

        def reset_state(self) -> None:
            self.context = torch.zeros(self.b_h.shape[0], dtype=torch.float64)

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            x = x.to(torch.float64) / self.input_scale
            if self.context.shape[:-1] != x.shape[:-1]:
                self.context = torch.zeros(*x.shape[:-1], self.b_h.shape[0], dtype=torch.float64)
            h = torch.sigmoid(self.steepness * (x @ self.w_in.T + self.context @ self.w_ctx.T + self.b_h))
            self.context = h.detach()
            return torch.tanh(0.5 * self.steepness * (h @ self.w_out.T + self.b_out))

    class RBFModule(nn.Module):
        """One RBF policy (eq. 1.5 with Gaussian units and output biases), outputs clipped to [-1, 1]."""

        def __init__(self, centres, widths, weights, bias, input_scale: float):
            super().__init__()
            self.centres, self.widths = nn.Parameter(_tensor(centres)), nn.Parameter(_tensor(widths))
            self.weights, self.bias = nn.Parameter(_tensor(weights)), nn.Parameter(_tensor(bias))
            self.input_scale = float(input_scale)

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            x = x.to(torch.float64) / self.input_scale
            d2 = ((x[..., None, :] - self.centres) ** 2).sum(-1)  # [..., h]
            phi = torch.exp(-d2 / (self.widths.abs() + WIDTH_EPS) ** 2)
            return torch.clamp(phi @ self.weights + self.bias, -1.0, 1.0)

    class QTableModule(nn.Module):
        """One greedy Q-table policy: perception codes ``x[..., n_in]`` -> the best action's wheel commands."""

        def __init__(self, table, actions, n_levels: int, n_inputs: int):
            super().__init__()
            self.register_buffer("table", _tensor(table))  # [n_states, n_actions]
            self.register_buffer("actions", _tensor(actions))  # [n_actions, 2]
            radix = int(n_levels) ** np.arange(int(n_inputs))[::-1]
            self.register_buffer("radix", torch.as_tensor(radix.copy(), dtype=torch.int64))
            self.n_levels = int(n_levels)

        def forward(self, x: torch.Tensor) -> torch.Tensor:
            codes = torch.clamp(torch.round(x.to(torch.float64)), 0, self.n_levels - 1).to(torch.int64)
            state = (codes * self.radix).sum(-1)
            return self.actions[self.table[state].argmax(-1)]

    for cls in (MLPModule, ElmanModule, RBFModule, QTableModule):
        cls.__qualname__ = cls.__name__  # pickled by reference to this module's attribute
        cls.__module__ = __name__
        globals()[cls.__name__] = cls


def torch_module(name: str, *args, **kwargs):
    """An instance of the torch module class ``name`` (one of ``TORCH_MODULES``)."""
    return __getattr__(name)(*args, **kwargs)
