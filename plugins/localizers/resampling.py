"""Resampling of a particle set: low-variance (systematic) resampling and the KLD-adaptive sample size.

``low_variance`` is Probabilistic Robotics' Table 4.4: one uniform draw ``u``, then ``n`` equally spaced
pointers ``(u + j) / n`` into the cumulative weights. It is written here instead of taken from
filterpy 2.0.0, whose resamplers we checked (tests/motion/test_resampling.py shows each finding):
``systematic_resample`` and ``stratified_resample`` index past the end (IndexError) when the weights'
cumulative sum falls short of 1, as float32 weights do; ``residual_resample`` subtracts the integer
copies from the weights instead of from ``N * weights``, so its residual draw is biased; and all of
them draw from numpy's global random state, which a seeded run must not touch. Here the pointer is
clamped to the last particle, the weights are float64, and ``u`` comes from the caller's generator.

``kld_size`` is Fox's bound (Adapting the sample size in particle filters through KLD-sampling, IJRR
22(12), 2003, eq. 12): the number of particles that keeps the K-L divergence between the sample-based
and the true posterior below ``epsilon`` with probability ``1 - delta``, given ``k`` occupied bins.
"""

from __future__ import annotations

from statistics import NormalDist

import numpy as np


def low_variance(weights: np.ndarray, u: float, n: int | None = None) -> np.ndarray:
    """``n`` (default ``len(weights)``) indices drawn in proportion to normalised ``weights``; ``u`` in [0, 1)."""
    weights = np.asarray(weights, dtype=np.float64)
    n = len(weights) if n is None else int(n)
    positions = (u + np.arange(n)) / n
    return np.minimum(np.searchsorted(np.cumsum(weights), positions), len(weights) - 1)


def kld_size(k: np.ndarray, epsilon: float, delta: float) -> np.ndarray:
    """Fox's KLD bound for ``k`` occupied bins (``k`` <= 1 needs one particle)."""
    z = NormalDist().inv_cdf(1.0 - delta)
    k = np.maximum(np.asarray(k, dtype=np.float64) - 1.0, 1e-12)
    a = 2.0 / (9.0 * k)
    return np.where(k >= 1.0, k / (2.0 * epsilon) * (1.0 - a + np.sqrt(a) * z) ** 3, 1.0)


def kld_count(samples: np.ndarray, bins: np.ndarray, epsilon: float, delta: float, minimum: int) -> int:
    """How many of ``samples[N, 3]`` (in random order) KLD-sampling keeps: the first ``n`` for which ``n``
    reaches the bound of the bins (``bins`` = bin sizes in x, y, theta) the first ``n`` occupy."""
    cells = np.floor(samples / bins).astype(np.int64)
    cells -= cells.min(axis=0)
    span = cells.max(axis=0) + 1
    keys = (cells[:, 0] * span[1] + cells[:, 1]) * span[2] + cells[:, 2]  # one integer per bin
    _, first = np.unique(keys, return_index=True)
    new_bin = np.zeros(len(samples), dtype=np.int64)
    new_bin[first] = 1
    occupied = np.cumsum(new_bin)
    n = np.arange(1, len(samples) + 1)
    enough = (n >= kld_size(occupied, epsilon, delta)) & (n >= minimum)
    return int(np.argmax(enough)) + 1 if enough.any() else len(samples)


def effective_size(weights: np.ndarray) -> float:
    """``1 / sum(w^2)`` of normalised weights: how many equally weighted particles they are worth."""
    return 1.0 / float(np.sum(np.square(weights)))
