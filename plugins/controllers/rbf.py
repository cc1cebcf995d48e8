"""An RBF network controller (thesis 1.1.3, eq. 1.3-1.5), batched over policies.

``f_s(x) = bias_s + sum_j w_js * exp(-(||x - c_j|| / b_j)^2)``: Gaussian units (``phi(r) = exp(-r^2)``
applied to eq. 1.4's ``r = ||x - c|| / b``), linear outputs (eq. 1.5) plus an output bias (ours), and
the result clipped to [-1, 1] (clipped rather than squashed, so the outputs stay linear inside the
motor range). ``|b_j| + 1e-6`` is used as the width, so an evolved zero or negative width stays a
narrow Gaussian. Inputs are divided by ``input_scale`` first.

Parameter vector of one policy: one block per unit (eq. 1.7),
``[c_k1 .. c_kn, b_k, w_k1 .. w_km]`` for ``k = 1 .. h``, then the output biases ``[bias_1 .. bias_m]``.
``unit_blocks`` are the unit slices (what the GA's Algorithms 4-5 mutate and swap whole), ``blocks``
the unit slices followed by the bias slice (together they cover the vector exactly);
``output_indices`` are the weights and biases, the part the GA evolves after ``three_step``.

``initial_params()``: centres 0, widths 1, weights and biases 0 (every command 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from framework.hookspecs import hookimpl
from framework.interfaces import Compiled, Controller, Kernel
from framework.schema import bounded
from plugins.controllers.networks import WIDTH_EPS, check_params, check_row, check_sizes, forward, torch_module


@dataclass
class RBFConfig:
    units: int = bounded(5, ge=1)  # hidden Gaussian units (thesis 1.4.1: 5)
    input_scale: float = bounded(1.0, gt=0)  # inputs are divided by this (1: Table 1.1's perception codes as they come)


class RBF(Controller, Compiled):
    """RBF network (thesis eq. 1.3-1.5): Gaussian units, linear outputs plus bias clipped to [-1, 1]."""

    def __init__(self, config: RBFConfig, *, n_inputs: int, n_outputs: int):
        """``n_inputs``, ``n_outputs``: the task's sizes (``Task.make_controller``), not configurable."""
        check_sizes("rbf", int(n_inputs), int(n_outputs))
        self.n_inputs, self.n_outputs, self.units = int(n_inputs), int(n_outputs), int(config.units)
        self.input_scale = float(config.input_scale)
        self.block_size = self.n_inputs + 1 + self.n_outputs
        self._n_params = self.units * self.block_size + self.n_outputs
        self.load(self.initial_params()[None, :])

    @property
    def n_params(self) -> int:
        return self._n_params

    @property
    def unit_blocks(self) -> list[slice]:
        """One slice per unit: ``[centre (n_inputs), width, output weights (n_outputs)]``."""
        k = self.block_size
        return [slice(j * k, (j + 1) * k) for j in range(self.units)]

    @property
    def blocks(self) -> list[slice]:
        """``unit_blocks`` followed by the output biases' slice; they cover ``[0, n_params)`` in order."""
        return [*self.unit_blocks, slice(self.units * self.block_size, self._n_params)]

    @property
    def output_indices(self) -> np.ndarray:
        """Indices of the output weights and biases (what the GA evolves once ``three_step`` fixed the rest)."""
        n, k = self.n_inputs, self.block_size
        weights = [j * k + n + 1 + s for j in range(self.units) for s in range(self.n_outputs)]
        return np.array([*weights, *range(self.units * k, self._n_params)])

    def pack(self, centres, widths, weights=None, bias=None) -> np.ndarray:
        """One policy's ``float[n_params]`` from ``centres[h, n]``, ``widths[h]``, ``weights[h, m]`` (zeros)
        and ``bias[m]`` (zeros)."""
        h, n, m = self.units, self.n_inputs, self.n_outputs
        centres = np.asarray(centres, np.float64).reshape(h, n)
        widths = np.asarray(widths, np.float64).reshape(h, 1)
        weights = np.zeros((h, m)) if weights is None else np.asarray(weights, np.float64).reshape(h, m)
        bias = np.zeros(m) if bias is None else np.asarray(bias, np.float64).reshape(m)
        return np.concatenate([np.hstack([centres, widths, weights]).ravel(), bias])

    def initial_params(self) -> np.ndarray:
        return self.pack(np.zeros((self.units, self.n_inputs)), np.ones(self.units))

    def load(self, params: np.ndarray) -> None:
        params = check_params(params, self._n_params, "rbf")
        self.params = params.copy()
        B, n = len(params), self.n_inputs
        units = params[:, : self.units * self.block_size].reshape(B, self.units, self.block_size)
        self.centres = units[:, :, :n]  # [B, h, n]
        self.widths = units[:, :, n]  # [B, h]
        self.weights = units[:, :, n + 1 :]  # [B, h, m]
        self.bias = params[:, self.units * self.block_size :]  # [B, m]

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Stateless: nothing to clear."""

    def hidden(self, obs: np.ndarray) -> np.ndarray:
        """The units' activations ``[B, h]`` (eq. 1.4 with a Gaussian)."""
        x = np.asarray(obs, dtype=np.float64) / self.input_scale
        d2 = ((x[:, None, :] - self.centres) ** 2).sum(-1)
        return np.exp(-d2 / (np.abs(self.widths) + WIDTH_EPS) ** 2)

    def act(self, obs: np.ndarray) -> np.ndarray:
        return forward(self, obs)

    def kernel(self) -> Kernel:
        """``rbf_forward(params, obs, out, units, input_scale)``."""
        return Kernel(rbf_forward, (self.units, self.input_scale))

    def to_torch(self, row: int = 0):
        """Policy ``row`` as a ``torch.nn.Module`` (``x[..., n_inputs] -> [..., n_outputs]``), same outputs."""
        row = check_row(row, len(self.params), "rbf")
        return torch_module(
            "RBFModule", self.centres[row], self.widths[row], self.weights[row], self.bias[row], self.input_scale
        )


@njit(cache=True, error_model="numpy")
def rbf_forward(params, obs, out, units, input_scale):
    """Every row's outputs ``clip(bias + sum_j w_j exp(-||x - c_j||^2 / (|b_j| + eps)^2), -1, 1)``, the
    sums in unit and input order."""
    n, m = obs.shape[1], out.shape[1]
    block = n + 1 + m
    x = np.empty(n)
    acc = np.empty(m)
    for row in range(obs.shape[0]):
        for i in range(n):
            x[i] = obs[row, i] / input_scale
        acc[:] = 0.0
        for j in range(units):
            at = j * block
            d2 = 0.0
            for i in range(n):
                d = x[i] - params[row, at + i]
                d2 += d * d
            width = abs(params[row, at + n]) + WIDTH_EPS
            phi = np.exp(-d2 / (width * width))
            for s in range(m):
                acc[s] = params[row, at + n + 1 + s] * phi + acc[s]
        for s in range(m):
            out[row, s] = min(max(acc[s] + params[row, units * block + s], -1.0), 1.0)


# ------------------------------------------------------------------------------ three-step learning
def kmeans(samples: np.ndarray, k: int, rng: np.random.Generator, iters: int = 100) -> np.ndarray:
    """``centres[k, n]`` of ``samples[N, n]`` by Lloyd's k-means from a k-means++ start drawn with ``rng``;
    an emptied cluster is moved to the sample farthest from its centre."""
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim != 2 or len(x) < k or k < 1:
        raise ValueError(f"kmeans: need samples [N >= {k}, n_inputs], got {list(x.shape)}")
    centres = [x[rng.integers(len(x))]]
    for _ in range(1, k):
        d2 = ((x[:, None, :] - np.array(centres)[None]) ** 2).sum(-1).min(1)
        total = d2.sum()
        centres.append(x[rng.choice(len(x), p=d2 / total)] if total > 0 else x[rng.integers(len(x))])
    centres = np.array(centres)
    for _ in range(iters):
        d2 = ((x[:, None, :] - centres[None]) ** 2).sum(-1)
        label = d2.argmin(1)
        new = centres.copy()
        for j in range(k):
            members = x[label == j]
            if len(members):
                new[j] = members.mean(0)
            else:
                new[j] = x[d2[np.arange(len(x)), label].argmax()]
        if np.allclose(new, centres):
            break
        centres = new
    return centres


def cover_widths(centres: np.ndarray, factor: float = 1.0, samples: np.ndarray | None = None) -> np.ndarray:
    """Widths ``b_j = factor * (distance from c_j to the nearest other centre)``: neighbouring Gaussians
    overlap (a unit gives exp(-1/factor^2) at its neighbour's centre), so together they cover the input
    space between them. A single unit (or coinciding centres) takes the largest distance from the centre to a
    sample (1 without samples)."""
    c = np.asarray(centres, dtype=np.float64)
    d = np.sqrt(((c[:, None, :] - c[None]) ** 2).sum(-1))
    np.fill_diagonal(d, np.inf)
    nearest = d.min(1) if len(c) > 1 else np.full(len(c), np.inf)
    if samples is not None:
        spread = np.sqrt(((np.asarray(samples, np.float64)[:, None, :] - c[None]) ** 2).sum(-1)).max(0)
    else:
        spread = np.ones(len(c))
    fallback = np.where(spread > 0, spread, 1.0)
    return factor * np.where(np.isfinite(nearest) & (nearest > 0), nearest, fallback)


def three_step(
    controller: RBF, samples: np.ndarray, rng: np.random.Generator, width_factor: float = 1.0, iters: int = 100
) -> np.ndarray:
    """Steps 1-2 of the thesis' three-step learning (1.1.3): centres by k-means on sample inputs (raw, as
    ``act`` receives them; divided by ``input_scale`` here), widths by ``cover_widths``; returns one
    policy's parameters with zero output weights and biases. Step 3, the output weights by the GA,
    evolves ``controller.output_indices`` only."""
    x = np.asarray(samples, dtype=np.float64) / controller.input_scale
    centres = kmeans(x, controller.units, rng, iters)
    return controller.pack(centres, cover_widths(centres, width_factor, x))


@hookimpl
def register_components(register):
    register("controller", "rbf", RBF, RBFConfig)
