"""Task ``obstacle_avoidance``: the E-puck maze experiment of thesis section 1.4.1.

Per step k of trial j, from the wheel commands actually sent (after ``postprocess``, e.g. motor
quantisation) as fractions ``l, r`` of ``full_speed`` (500 steps/s, the top motor level of thesis 1.4,
so that the fastest allowed command is V = 1 and T spans the thesis' [0, 1]) and the ``proximity``
sensor's most active channel ``i`` in [0, 1]: ``T = V (1 - sqrt(dV)) (1 - i)``
(``plugins.tasks.base.step_score``). ``S_j`` is the
mean of ``T`` over the ``steps`` steps, ``Delta_j`` the number of the arena's (hidden) zones the
robot's centre entered during the trial, and the fitness of a policy is ``sum_j (S_j + Delta_j)``:
summed over trials as the thesis does (range 0 .. trials * (1 + zones), 0..8 for 2 trials and 3
zones), so that our numbers compare with its Fig. 1.6 (which shows 100 x fitness). As a per-step
reward: ``T / steps`` plus 1 for every zone entered for the first time.

Trial j starts at the arena's start pose j (the two ends of the training maze). Batch layout, noise
and dependencies: ``plugins.tasks.base``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from framework.build import component_field
from framework.schema import bounded
from plugins.tasks.base import SpeedScoredConfig, SpeedScoredTask, ZoneVisits


@dataclass
class ObstacleAvoidanceConfig(SpeedScoredConfig):
    trials: int = bounded(2, ge=1)  # N_T = 2: the two start poses at opposite ends of the maze
    steps: int = bounded(800, ge=1)  # N_S = 800 steps (of the world's dt, 32 ms)
    preprocess: list[Any] = component_field(  # Table 1.1 perceptions, then pairs (left, front, right): 3 inputs
        "preprocessor", default_factory=lambda: [{"plugin": "perception"}, {"plugin": "pairing"}]
    )
    postprocess: list[Any] = component_field(  # wheel commands rounded to the 5 valid values
        "preprocessor", default_factory=lambda: [{"plugin": "motor_quantise"}]
    )
    full_speed: Optional[float] = bounded(500.0, gt=0)  # the top motor level of thesis 1.4 is V = 1


class ObstacleAvoidance(SpeedScoredTask):
    """Thesis 1.4.1: E-puck maze, fitness sum over trials of mean V(1-sqrt dV)(1-i) + zones visited."""

    name = "obstacle_avoidance"

    def begin(self, world, rng, policies):
        super().begin(world, rng, policies)
        return {"zones": ZoneVisits(world), "score": np.zeros(world.n_envs)}

    def reward_kernel(self, world, episode):
        """``step_score(speeds, i) / steps``, summed into ``score``, plus the zones entered."""
        return self.speed_zone_kernel(world, episode, self.steps)

    def summarise(self, world, episode):
        visited = episode["zones"].visited
        return {"score": episode["score"], "visited": visited, "zones": visited.sum(axis=1)}

    def success(self, result):
        """Every zone in every trial and not one crash step (the thesis' "explore the whole maze without crashing")."""
        n_zones = result["visited"].shape[-1]
        return (result["zones"] == n_zones).all(axis=1) & (result["crash_steps"] == 0).all(axis=1)
