"""Ground sensors: 1 where the floor under the sensor is painted (a zone with ``floor: true``), else 0."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
from numba import njit

from framework.errors import ConfigError
from framework.interfaces import Compiled, CompiledWorld, Kernel, RobotHardware, SensorSpec
from framework.schema import bounded
from plugins.sensors.base import MountedSensor


@dataclass
class GroundConfig:
    positions: Optional[list[list[float]]] = None  # [K, 2] m in the robot frame; None: the robot's 'ground' mount
    flip_probability: float = bounded(0.0, ge=0, le=1)  # chance that a reading is wrong

    def __post_init__(self):
        if self.positions is not None and any(len(p) != 2 for p in self.positions):
            raise ConfigError(f"positions: [[x, y], ...] (m), got {self.positions!r}")


class Ground(MountedSensor, Compiled):
    """Floor sensors pointing down: 1 inside a floor zone (the home area of section 1.5), else 0."""

    name = "ground"

    def __init__(self, config: GroundConfig):
        positions = config.positions
        self.explicit = None if positions is None else np.asarray(positions, dtype=np.float64).reshape(-1, 2)
        self.flip = float(config.flip_probability)

    def _mount(self, hardware: RobotHardware) -> None:
        if self.explicit is not None:
            self.offsets = self.explicit
        else:
            self.offsets = np.array(hardware.require("ground", self.name, "positions=[[x, y], ...] (m)").positions)
        self.spec = SensorSpec(self.name, len(self.offsets), 0.0, 1.0, "1 inside a floor zone")

    def read(self, world) -> np.ndarray:
        self._mounted()
        on = np.ascontiguousarray(world.on_floor(self.offsets), dtype=np.bool_)
        kernel = self.kernel()
        noise = kernel.draws(on.shape) if kernel.draws is not None else NO_NOISE
        out = np.empty(on.shape, np.float32)
        kernel.function(on, noise.reshape(-1), out.reshape(-1), *kernel.state)
        return out

    def kernel(self) -> Kernel:
        """``ground_readings(on_floor[B, R, K], noise[M] (uniform; empty without flips), out[M], flip)``,
        ``on_floor`` from the world's ``floor_kernel``."""
        noise = self._draws() if self.flip > 0 else None
        return Kernel(
            ground_readings,
            (self.flip,),
            draws=noise.unit if noise is not None else None,
            source=noise,
            query=lambda world: world.floor_kernel(self.offsets) if isinstance(world, CompiledWorld) else None,
        )


NO_NOISE = np.zeros(0)


@njit(cache=True, error_model="numpy")
def ground_readings(on_floor, noise, out, flip):
    """Each point's reading, 1 on the floor and 0 off it, flipped where its uniform draw is below ``flip``
    (when ``noise`` holds draws)."""
    flat = on_floor.reshape(-1)
    for i in range(flat.shape[0]):
        value = flat[i]
        if noise.shape[0]:
            value = value ^ (noise[i] < flip)
        out[i] = np.float32(value)
