"""Preprocessing between sensors and controllers, as in thesis section 1.4.

- ``perception``: raw IR values -> the perceptions of Table 1.1 (NOWHERE .. CRASHED, as 0..6);
- ``pairing``: sensors grouped (two left, two front, two right) and reduced by max or mean;
- ``motor_quantise``: wheel commands rounded to the nearest allowed value ([-500, -100, 200, 300, 500]).

Each is a compiled kernel, ``kernel(values[N, n_in], out[N, size], *state)`` computing in float64 (the
float32 stages round their results to float32), which ``__call__`` calls and the learning loop's
compiled blocks call too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np
from numba import njit

from framework.errors import ConfigError
from framework.interfaces import Compiled, Kernel, Preprocessor
from framework.schema import bounded

# Table 1.1: 0-50 NOWHERE, 51-300 FEEL, 301-500 VERYFAR, 501-1000 FAR, 1001-2000 NEAR,
# 2001-3000 VERYNEAR, 3001-4095 CRASHED.
PERCEPTIONS = ("NOWHERE", "FEEL", "VERYFAR", "FAR", "NEAR", "VERYNEAR", "CRASHED")
TABLE_1_1_UPPER = (50, 300, 500, 1000, 2000, 3000)
REDUCTIONS = ("max", "mean")  # pairing's


@dataclass
class PerceptionConfig:
    upper: list[float] = field(default_factory=lambda: list(TABLE_1_1_UPPER))  # upper bounds of all but the last

    def __post_init__(self):
        if any(b <= a for a, b in zip(self.upper, self.upper[1:])):
            raise ConfigError(f"upper: the bounds must increase, got {list(self.upper)}")


class Perception(Preprocessor, Compiled):
    """Raw IR values -> perception index (Table 1.1): value <= upper[i] (and > upper[i-1]) gives i."""

    names = PERCEPTIONS

    def __init__(self, config: PerceptionConfig):
        self.upper = np.asarray(config.upper, dtype=np.float64)

    def size(self, n_in: int) -> int:
        return n_in

    def __call__(self, values: np.ndarray) -> np.ndarray:
        return run_kernel(self, values, np.shape(values)[-1], np.float32)

    def kernel(self) -> Kernel:
        return Kernel(perceive, (self.upper,))


@dataclass
class PairingConfig:
    # E-puck ps0..ps7 (directions -17, -46, -90, -152, 151, 90, 46, 17 deg): left = ps5+ps6,
    # front = ps7+ps0, right = ps1+ps2; the back sensors ps3, ps4 are not used (thesis 1.4).
    groups: list[list[int]] = bounded(factory=lambda: [[5, 6], [7, 0], [1, 2]], ge=0)
    reduce: str = "max"  # max or mean
    sectors: Optional[int] = bounded(None, ge=1)  # instead of groups: this many equal runs of consecutive inputs
    # (laser sectors)

    def __post_init__(self):
        if self.reduce not in REDUCTIONS:
            raise ConfigError(f"reduce: one of {', '.join(REDUCTIONS)}, got {self.reduce!r}")
        if self.sectors is None and (not self.groups or any(not g for g in self.groups)):
            raise ConfigError(f"groups: non-empty lists of sensor indices, got {list(self.groups)}")


class Pairing(Preprocessor, Compiled):
    """Groups of sensors reduced to one value each (max or mean), in the order of ``groups``; or, with
    ``sectors``, the inputs split into that many equal runs (e.g. a laser scan into sectors)."""

    def __init__(self, config: PairingConfig):
        self.sectors = config.sectors
        self.groups = [list(g) for g in config.groups]
        self.reduce = config.reduce

    def size(self, n_in: int) -> int:
        if self.sectors is not None:
            if self.sectors > n_in:
                raise ConfigError(f"preprocessor 'pairing': {self.sectors} sectors of only {n_in} inputs")
            self.groups = [list(map(int, g)) for g in np.array_split(np.arange(n_in), self.sectors)]
        bad = [i for g in self.groups for i in g if not 0 <= i < n_in]
        if bad:
            raise ConfigError(f"preprocessor 'pairing': group index {bad[0]} out of range for {n_in} inputs")
        return len(self.groups)

    def __call__(self, values: np.ndarray) -> np.ndarray:
        return run_kernel(self, values, len(self.groups), np.float32)

    def kernel(self) -> Kernel:
        members = np.full((len(self.groups), max(len(g) for g in self.groups)), -1, dtype=np.int64)
        for i, group in enumerate(self.groups):
            members[i, : len(group)] = group
        return Kernel(pair, (members, self.reduce == "mean"))


@dataclass
class MotorQuantiseConfig:
    levels: list[float] = field(default_factory=lambda: [-500.0, -100.0, 200.0, 300.0, 500.0])  # thesis 1.4

    def __post_init__(self):
        if not self.levels:
            raise ConfigError("levels: at least one level")


class MotorQuantise(Preprocessor, Compiled):
    """Wheel commands (motor units) -> the nearest allowed level (thesis 1.4: -500, -100, 200, 300, 500)."""

    def __init__(self, config: MotorQuantiseConfig):
        self.levels = np.sort(np.asarray(config.levels, dtype=np.float64))

    def size(self, n_in: int) -> int:
        return n_in

    def __call__(self, values: np.ndarray) -> np.ndarray:
        return run_kernel(self, values, np.shape(values)[-1], np.float64)

    def kernel(self) -> Kernel:
        return Kernel(quantise, (self.levels,))


def run_kernel(stage: Compiled, values: np.ndarray, width: int, dtype) -> np.ndarray:
    """``stage``'s kernel on ``values[..., n_in]``: ``[..., width]`` of ``dtype``."""
    values = np.asarray(values)
    rows = np.ascontiguousarray(values.reshape(-1, values.shape[-1]), dtype=np.float64)
    out = np.empty((len(rows), width))
    kernel = stage.kernel()
    kernel.function(rows, out, *kernel.state)
    return out.reshape(*values.shape[:-1], width).astype(dtype, copy=False)


@njit(cache=True, error_model="numpy")
def perceive(values, out, upper):
    """Table 1.1's index of each value: how many upper bounds lie below it (integer readings: 50 is
    NOWHERE, 51 is FEEL, so the bounds are right-closed)."""
    for row in range(values.shape[0]):
        for c in range(values.shape[1]):
            level = 0
            for u in range(upper.shape[0]):
                level += upper[u] < values[row, c]
            out[row, c] = level


@njit(cache=True, error_model="numpy")
def pair(values, out, members, mean):
    """Each group's max (or mean, rounded to float32) of its members (``members[g]``, -1 pads)."""
    for row in range(values.shape[0]):
        for g in range(members.shape[0]):
            v = values[row, members[g, 0]]
            size = 1
            for m in range(1, members.shape[1]):
                c = members[g, m]
                if c < 0:
                    break
                if mean:
                    v += values[row, c]
                elif not v >= values[row, c]:  # NaN wins, as numpy's max
                    v = values[row, c]
                size += 1
            out[row, g] = np.float32(v / size) if mean else v


@njit(cache=True, error_model="numpy")
def quantise(values, out, levels):
    """The nearest of the sorted ``levels`` (the lower one on a tie)."""
    n = levels.shape[0]
    for row in range(values.shape[0]):
        for c in range(values.shape[1]):
            v = values[row, c]
            if n == 1:
                out[row, c] = levels[0]
                continue
            i = 0
            for k in range(n):  # how many levels lie below v
                i += levels[k] < v
            i = min(max(i, 1), n - 1)
            lo, hi = levels[i - 1], levels[i]
            out[row, c] = lo if abs(v - lo) <= abs(hi - v) else hi


@dataclass
class ProximityConfig:
    range: float = bounded(1.0, gt=0)  # m; a range of 0 gives 1, ``range`` or more gives 0


class Proximity(Preprocessor):
    """Ranges (m, e.g. laser beams) -> closeness ``max(0, 1 - d / range)`` in [0, 1], so that range
    finders can drive controllers made for proximity sensors."""

    def __init__(self, config: ProximityConfig):
        self.range = float(config.range)

    def size(self, n_in: int) -> int:
        return n_in

    def __call__(self, values: np.ndarray) -> np.ndarray:
        return np.clip(1.0 - np.asarray(values, dtype=np.float64) / self.range, 0.0, 1.0).astype(np.float32)
