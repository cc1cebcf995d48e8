"""Preprocessing between sensors and controllers, as in thesis section 1.4.

- ``perception``: raw IR values -> the perceptions of Table 1.1 (NOWHERE .. CRASHED, as 0..6);
- ``pairing``: sensors grouped (two left, two front, two right) and reduced by max or mean;
- ``motor_quantise``: wheel commands rounded to the nearest allowed value ([-500, -100, 200, 300, 500]).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from framework.errors import ConfigError
from framework.interfaces import Preprocessor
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


class Perception(Preprocessor):
    """Raw IR values -> perception index (Table 1.1): value <= upper[i] (and > upper[i-1]) gives i."""

    names = PERCEPTIONS

    def __init__(self, config: PerceptionConfig):
        self.upper = np.asarray(config.upper, dtype=np.float64)

    def size(self, n_in: int) -> int:
        return n_in

    def __call__(self, values: np.ndarray) -> np.ndarray:
        # integer readings: 50 is NOWHERE, 51 is FEEL; so compare with the upper bound, right-closed
        return np.searchsorted(self.upper, np.asarray(values), side="left").astype(np.float32)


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


class Pairing(Preprocessor):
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
        values = np.asarray(values)
        f = np.max if self.reduce == "max" else np.mean
        return np.stack([f(values[..., g], axis=-1) for g in self.groups], axis=-1).astype(np.float32)


@dataclass
class MotorQuantiseConfig:
    levels: list[float] = field(default_factory=lambda: [-500.0, -100.0, 200.0, 300.0, 500.0])  # thesis 1.4

    def __post_init__(self):
        if not self.levels:
            raise ConfigError("levels: at least one level")


class MotorQuantise(Preprocessor):
    """Wheel commands (motor units) -> the nearest allowed level (thesis 1.4: -500, -100, 200, 300, 500)."""

    def __init__(self, config: MotorQuantiseConfig):
        self.levels = np.sort(np.asarray(config.levels, dtype=np.float64))

    def size(self, n_in: int) -> int:
        return n_in

    def __call__(self, values: np.ndarray) -> np.ndarray:
        v = np.asarray(values, dtype=np.float64)
        idx = np.clip(np.searchsorted(self.levels, v), 1, len(self.levels) - 1) if len(self.levels) > 1 else None
        if idx is None:
            return np.full(v.shape, self.levels[0])
        lo, hi = self.levels[idx - 1], self.levels[idx]
        return np.where(np.abs(v - lo) <= np.abs(hi - v), lo, hi)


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
