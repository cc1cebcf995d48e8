"""The fastest exact planner: the subset DP where it fits in memory and time, else the CP-SAT circuit.

The DP proves small instances in milliseconds (14 wastes, cap 3: about 25 ms); beyond its memory
(``2^K K cap`` states) the circuit model takes over, anytime from the greedy plan.
"""

from __future__ import annotations

from dataclasses import dataclass

from framework.routing import AnytimeRecorder, RoutingInstance
from plugins.task_planners.common import AnytimePlanner
from plugins.task_planners.cpsat_circuit import CircuitPlanner
from plugins.task_planners.dp import dp_route

#: Seconds per DP transition (state x next waste), measured with the numba kernel; used only to choose.
DP_SECONDS_PER_TRANSITION = 3e-9


@dataclass
class HybridConfig:
    max_states: float = 2e7      # the DP's memory bound (2e7 float64 states = 160 MB)
    num_workers: int = 1         # CP-SAT workers of the circuit model
    seed: int = 0
    resolution: float = 100000.0


class HybridPlanner(AnytimePlanner):
    """Subset DP when it fits (and finishes within half the limit), else the CP-SAT circuit model."""

    def __init__(self, max_states: float = 2e7, num_workers: int = 1, seed: int = 0, resolution: float = 100000.0):
        self.max_states = max_states
        self.circuit = CircuitPlanner(num_workers=num_workers, seed=seed, resolution=resolution)

    def use_dp(self, instance: RoutingInstance, time_limit: float) -> bool:
        k, cap = instance.n_wastes, min(instance.cap, instance.n_wastes)
        states = (1 << k) * k * cap
        return states <= self.max_states and states * k * DP_SECONDS_PER_TRANSITION <= 0.5 * time_limit

    def improve(self, instance: RoutingInstance, recorder: AnytimeRecorder, time_limit: float) -> bool:
        if self.use_dp(instance, time_limit):
            recorder.offer(dp_route(instance, self.max_states))
            return True
        return self.circuit.improve(instance, recorder, time_limit)
