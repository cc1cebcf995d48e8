"""Shared helpers of the sensor plugins: presets by robot, generators, bounds."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from framework.errors import ConfigError


def preset(table: Mapping[str, Any], name: str, sensor: str) -> Any:
    """The robot-specific numbers ``table[name]`` of a sensor, or a clear error listing the robots."""
    if name not in table:
        raise ConfigError(
            f"sensor '{sensor}': no preset '{name or '(none)'}'; presets: {', '.join(sorted(table))} "
            "(a robot fills this in; give positions/angles explicitly otherwise)"
        )
    return table[name]


def pose_arrays(positions: Any, angles_deg: Any, sensor: str) -> tuple[np.ndarray, np.ndarray]:
    """``(offsets [K, 2] m, angles [K] rad)`` from config lists, checked for matching lengths."""
    if angles_deg is None:
        raise ConfigError(f"sensor '{sensor}': positions given without angles_deg (one direction per position)")
    offsets = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
    angles = np.deg2rad(np.asarray(angles_deg, dtype=np.float64).reshape(-1))
    if len(offsets) != len(angles):
        raise ConfigError(f"sensor '{sensor}': {len(offsets)} positions but {len(angles)} angles")
    return offsets, angles


class NoisySensor:
    """Holds the generator given to ``reset``; sensors read noise only from it."""

    rng: np.random.Generator | None = None

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def _rng(self) -> np.random.Generator:
        if self.rng is None:  # reading before reset: a fixed stream, still deterministic
            self.rng = np.random.default_rng(0)
        return self.rng
