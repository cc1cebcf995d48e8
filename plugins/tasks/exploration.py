"""Task ``exploration``: the Khepera maze of thesis section 1.4.4 (Table 1.4, Fig. 1.9-1.11).

A zone the robot cannot sense is placed at random in every trial; the robot starts from each of the
arena's four start poses in turn and should cover as much ground as it can without hitting anything.
The thesis: "The fractional part of the fitness value reflected the speed of the agent and its ability
to avoid obstacles, while the integer part expressed the number of randomly distributed zones
reached", best values 4 to 5 with four trials. So the fitness of a policy is
``sum_j Delta_j + mean_j S_j``: ``Delta_j`` (0 or 1) whether trial j's zone was reached, ``S_j`` the
mean over the steps of 1.4.1's ``T = V (1 - sqrt(dV)) (1 - i)``. As a per-step reward:
``T / (steps * trials)`` plus 1 when the zone is entered for the first time.

"The special processing of sensors and effectors was not involved": the raw IR readings, divided by
their maximum (``normalise``), go straight to the network and its outputs drive the wheels unquantised
(so V is measured against the robot's maximum: ``full_speed`` None).
The thesis refers to its [71] for the number of steps; ours is a schema field. Batch layout, noise and
dependencies: ``plugins.tasks.base``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from framework.schema import bounded
from plugins.tasks.base import SpeedScoredConfig, SpeedScoredTask, ZoneVisits


@dataclass
class ExplorationConfig(SpeedScoredConfig):
    trials: int = bounded(4, ge=1)  # "finding a random zone from four starting positions"
    steps: int = bounded(500, ge=1)  # not in the thesis: 16 s of 32 ms steps, time to cross the 60 x 30 cm maze
    # twice
    normalise: bool = True  # raw IR / 1023 into [0, 1]: no perception table, no motor quantisation


class Exploration(SpeedScoredTask):
    """Thesis 1.4.4: a random zone per trial from four starts; zones reached + mean V(1-sqrt dV)(1-i)."""

    name = "exploration"

    def begin(self, world, rng, policies):
        super().begin(world, rng, policies)
        return {"zones": ZoneVisits(world), "score": np.zeros(world.n_envs)}

    def reward_kernel(self, world, episode):
        """``step_score(speeds, i) / (steps * trials)`` plus the zone entered."""
        return self.speed_zone_kernel(world, episode, self.steps * self.trials)

    def summarise(self, world, episode):
        visited = episode["zones"].visited
        return {"visited": visited, "zones": visited.sum(axis=1)}

    def success(self, result):
        """The zone found in every trial (the thesis' "able to find the zone from each trial")."""
        return (result["zones"] == result["visited"].shape[-1]).all(axis=1)
